"""The 0-1 test for chaos (Gottwald & Melbourne 2004, 2009), correlation method.

For a scalar series phi(j), j = 1..N, and a frequency c, the translation variables
p_c(n) = sum_{j<=n} phi(j) cos(jc), q_c(n) = sum_{j<=n} phi(j) sin(jc) are bounded for regular
dynamics and behave like a Brownian motion for chaotic dynamics. K_c is the correlation of the
(oscillation-corrected) mean-square displacement D_c(n) with n, n = 1..N/10; K is the median of
K_c over random c in (pi/5, 4 pi/5). K ~ 0: regular; K ~ 1: chaotic.

Subsampling advice for flows: the test assumes samples that are not strongly correlated; a flow
sampled finely (many samples per oscillation) gives K near 0 whatever the dynamics, because over
N/10 samples nothing has diverged yet. Subsample to about one sample per first minimum of the
mutual information (``subsample="auto"``, the default), or per a fraction of the mean period, and
keep at least a few thousand samples after subsampling.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from ._util import AnalysisInputError, as_array, jsonable
from .embedding import delay_autocorr, delay_mutual_information

MIN_POINTS = 100


@dataclass(frozen=True)
class ZeroOneResult:
    """Result of :func:`zero_one_test`.

    ``K`` is the median of ``K_c`` over the random ``c`` values; ``subsample`` the step used;
    ``dt`` the sampling interval of the subsampled series (if the input dt was given)."""

    K: float
    K_c: np.ndarray = field(repr=False)
    c: np.ndarray = field(repr=False)
    subsample: int = 1
    n_points: int = 0
    n_used: int = 0
    n_cut: int = 0
    dt: float | None = None
    seed: int | None = None
    notes: tuple[str, ...] = ()

    @property
    def chaotic(self) -> bool:
        """K > 0.5 (the usual reading; values near 0 or 1 are the clear cases)."""
        return bool(self.K > 0.5)

    def to_dict(self) -> dict:
        d = jsonable(asdict(self))
        d["chaotic"] = self.chaotic
        return d


def suggest_subsampling(x) -> int:
    """Subsampling step for the 0-1 test: the embedding delay rule of Rosenstein's estimator,
    min(autocorrelation 1-1/e lag, first mutual-information minimum); 1 for maps and other
    uncorrelated data."""
    arr = as_array(x)
    lag = delay_autocorr(arr)
    mi = delay_mutual_information(arr)
    return int(max(1, lag if mi is None else min(lag, mi)))


def zero_one_test(series, *, dt: float | None = None, channel: str | None = None,
                  subsample: int | str | None = "auto", n_c: int = 100, n_cut: int | None = None,
                  c_range=(np.pi / 5, 4 * np.pi / 5), seed: int | None = 0) -> ZeroOneResult:
    """Gottwald–Melbourne 0-1 test (correlation method, median over random c).

    Parameters
    ----------
    series : array_like (N,) or xarray.Dataset (with ``channel``)
    dt : float, optional
        Sampling interval; only reported (as the subsampled interval).
    subsample : int, "auto" or None
        Keep every k-th sample; "auto" uses :func:`suggest_subsampling`; None or 1 keeps all.
    n_c : int
        Number of random frequencies c.
    n_cut : int, optional
        Largest displacement lag; default N/10 (of the subsampled series).
    seed : int, optional
        Seed for the c values (the result is deterministic for a given seed).
    """
    x = as_array(series, channel)
    if x.ndim != 1:
        raise AnalysisInputError("zero_one_test takes one channel (a 1-D series)")
    n = x.size
    if n < MIN_POINTS:
        raise AnalysisInputError(f"series has {n} points; the 0-1 test needs at least {MIN_POINTS}")
    if np.ptp(x) == 0:
        raise AnalysisInputError("the series is constant")
    notes = []
    if subsample == "auto":
        step = suggest_subsampling(x)
    else:
        step = int(subsample or 1)
    if step < 1:
        raise AnalysisInputError(f"subsample must be >= 1, got {subsample}")
    phi = x[::step]
    if phi.size < MIN_POINTS:
        raise AnalysisInputError(
            f"after subsampling by {step} only {phi.size} of {n} points remain; the 0-1 test needs "
            f"at least {MIN_POINTS} (give a longer series or a smaller subsample)")
    if phi.size < 1000:
        notes.append(f"only {phi.size} points after subsampling by {step}; K is uncertain below ~1000")
    if step == 1 and subsample != "auto":
        lag = delay_autocorr(x)
        if lag > 5:
            notes.append(f"the series looks oversampled (autocorrelation lag {lag} samples); "
                         "K may be near 0 whatever the dynamics: use subsample='auto'")
    big_n = phi.size
    n_cut = int(n_cut or max(2, big_n // 10))
    rng = np.random.default_rng(seed)
    cs = rng.uniform(c_range[0], c_range[1], n_c)
    kc = np.array([_k_of_c(phi, c, n_cut) for c in cs])
    return ZeroOneResult(K=float(np.median(kc)), K_c=kc, c=cs, subsample=step, n_points=n,
                         n_used=big_n, n_cut=n_cut, dt=None if dt is None else float(dt) * step,
                         seed=seed, notes=tuple(notes))


def _k_of_c(phi: np.ndarray, c: float, n_cut: int) -> float:
    """K_c by the correlation method; the mean-square displacement computed via FFT."""
    big_n = phi.size
    j = np.arange(1, big_n + 1)
    z = np.cumsum(phi * np.exp(1j * c * j))          # p_c + i q_c
    a2 = np.abs(z) ** 2
    csum = np.concatenate([[0.0], np.cumsum(a2)])
    nfft = 1 << int(np.ceil(np.log2(2 * big_n)))
    f = np.fft.fft(z, nfft)
    cross = np.fft.ifft(f * np.conj(f))[:n_cut + 1].real    # sum_j z_{j+n} conj(z_j), real part
    ns = np.arange(1, n_cut + 1)
    # sum_{j=0}^{N-n-1} |z_{j+n}|^2 + |z_j|^2 - 2 Re z_{j+n} conj(z_j)
    s = (csum[big_n] - csum[ns]) + csum[big_n - ns] - 2.0 * cross[1:]
    msd = s / (big_n - ns)
    d = msd - phi.mean() ** 2 * (1.0 - np.cos(ns * c)) / (1.0 - np.cos(c))
    if np.std(d) == 0:
        return 0.0
    return float(np.corrcoef(ns, d)[0, 1])
