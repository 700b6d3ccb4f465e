"""The 0-1 test for chaos (Gottwald & Melbourne 2004, 2009), correlation method.

For a scalar series phi(j), j = 1..N, and a frequency c, the translation variables
p_c(n) = sum_{j<=n} phi(j) cos(jc), q_c(n) = sum_{j<=n} phi(j) sin(jc) are bounded for regular
dynamics and behave like a Brownian motion for chaotic dynamics. K_c is the correlation of the
(oscillation-corrected) mean-square displacement D_c(n) with n, n = 1..N/10; K is the median of
K_c over random c in (pi/5, 4 pi/5). K ~ 0: regular; K ~ 1: chaotic.

Implementation as Gottwald & Melbourne (2009, "On the implementation of the 0-1 test for
chaos", SIAM J. Appl. Dyn. Syst. 8) recommend: the modified mean-square displacement
D_c(n) = M_c(n) - (E phi)^2 (1 - cos nc) / (1 - cos c), the correlation method, the median over
100 random c in (pi/5, 4 pi/5), n_cut = N/10, and a suitably sampled series of at least 1000
points:

* Sampling. The test assumes samples that are not strongly correlated; a flow sampled finely
  gives K near 0 whatever the dynamics (over N/10 samples nothing has diverged yet). Default
  (``subsample="auto"``): one sample per embedding delay, min(autocorrelation 1 - 1/e lag, first
  mutual-information minimum). For a periodically forced system sample once per forcing period
  (``subsample="period"`` with ``period`` and ``dt``), the stroboscopic map.
* Length. Fewer than ``MIN_VERDICT_POINTS`` (1000) points after subsampling give no verdict: K
  is NaN and the result says how long a record is needed.
* Repetition. Samples that repeat to rounding (a stroboscopic series of a periodic orbit, spread
  below 1e-8 of its size) are periodic at that sampling: verdict "regular (repeats)", K NaN (the
  test would read rounding noise).

Verdict: "chaotic" if K >= 0.8, "regular" if K <= 0.2, "undecided" between (weak chaos, a
transient, or too little data), "too short" or "repeats" as above.

The test assumes deterministic data: noise gives K near 1 as chaos does (white noise: K = 0.998),
so "chaotic" means irregular, and the result's notes say so; the surrogate test
(:mod:`flexchaos.analysis.surrogates`) or a model-based exponent is what excludes noise.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np

from ._util import AnalysisInputError, as_array, jsonable, time_step_of
from .embedding import delay_autocorr, delay_mutual_information

MIN_POINTS = 100
#: points after subsampling below which the test gives no verdict (Gottwald & Melbourne 2009)
MIN_VERDICT_POINTS = 1000
#: K at or above: chaotic; at or below K_REGULAR: regular; between: undecided
K_CHAOTIC, K_REGULAR = 0.8, 0.2
#: samples whose spread is below this fraction of their size repeat to rounding
REPEAT_TOL = 1e-8


@dataclass(frozen=True)
class ZeroOneResult:
    """Result of :func:`zero_one_test`.

    ``K`` is the median of ``K_c`` over the random ``c`` values (NaN when there is no verdict:
    too short, or the samples repeat); ``verdict`` one of "chaotic", "regular", "undecided",
    "too short", "regular (repeats)"; ``sampling`` says how the series was subsampled;
    ``subsample`` the step used; ``dt`` the sampling interval of the subsampled series (if the
    input dt was given)."""

    K: float
    verdict: str
    K_c: np.ndarray = field(repr=False)
    c: np.ndarray = field(repr=False)
    subsample: int = 1
    n_points: int = 0
    n_used: int = 0
    n_cut: int = 0
    dt: float | None = None
    seed: int | None = None
    sampling: str = ""
    notes: tuple[str, ...] = ()

    @property
    def chaotic(self) -> bool | None:
        """True for the verdict "chaotic", False for "regular" (either kind), None otherwise."""
        if self.verdict == "chaotic":
            return True
        return False if self.verdict.startswith("regular") else None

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
                  subsample: int | str | None = "auto", period: float | None = None, n_c: int = 100,
                  n_cut: int | None = None, c_range=(np.pi / 5, 4 * np.pi / 5),
                  seed: int | None = 0, min_points: int = MIN_VERDICT_POINTS) -> ZeroOneResult:
    """Gottwald–Melbourne 0-1 test (modified MSD, correlation method, median over random c).

    Parameters
    ----------
    series : array_like (N,) or xarray.Dataset (with ``channel``)
    dt : float, optional
        Sampling interval [s] (needed with ``subsample="period"``; otherwise only reported).
    subsample : int, "auto", "period" or None
        Keep every k-th sample; "auto" one per embedding delay (:func:`suggest_subsampling`);
        "period" one per forcing ``period`` (a whole number of samples); None or 1 keeps all.
    period : float, optional
        Forcing period [s] for ``subsample="period"``.
    n_c : int
        Number of random frequencies c.
    n_cut : int, optional
        Largest displacement lag; default N/10 (of the subsampled series).
    seed : int, optional
        Seed for the c values (the result is deterministic for a given seed).
    min_points : int
        Points after subsampling needed for a verdict (default 1000).
    """
    x = as_array(series, channel)
    if x.ndim != 1:
        raise AnalysisInputError("zero_one_test takes one channel (a 1-D series)")
    if dt is None and hasattr(series, "coords"):
        dt = time_step_of(series, None)
    n = x.size
    if n < MIN_POINTS:
        raise AnalysisInputError(f"series has {n} points; the 0-1 test needs at least {MIN_POINTS}")
    if np.ptp(x) == 0:
        raise AnalysisInputError("the series is constant")
    notes = []
    if subsample == "auto":
        step = suggest_subsampling(x)
        how = f"one sample per embedding delay ({step} samples)"
    elif subsample == "period":
        if period is None or dt is None or not period > 0 or not dt > 0:
            raise AnalysisInputError(f"subsample='period' needs period > 0 and dt > 0 (got period={period}, dt={dt})")
        k = period / dt
        step = int(round(k))
        if step < 1 or abs(k - step) > 1e-6 * k:
            raise AnalysisInputError(f"the forcing period {period} s is not a whole number of samples "
                                     f"(dt = {dt} s gives {k:.6g}); resample or choose dt = period / k")
        how = f"once per forcing period ({period:g} s = {step} samples)"
    else:
        if isinstance(subsample, str):
            raise AnalysisInputError(f"subsample must be 'auto', 'period' or an integer >= 1, got {subsample!r}")
        step = int(subsample or 1)
        how = "every sample" if step == 1 else f"every {step}th sample"
    if step < 1:
        raise AnalysisInputError(f"subsample must be >= 1, got {subsample}")
    phi = x[::step]
    big_n = phi.size
    out_dt = None if dt is None else float(dt) * step
    common = dict(subsample=step, n_points=n, n_used=big_n, dt=out_dt, seed=seed, sampling=how)
    empty = np.zeros(0)
    if big_n < min_points:
        need = min_points * step * (dt or 1.0)
        unit = " s" if dt else " samples"
        notes.append(f"too short for a verdict: {big_n} points after sampling {how}; the 0-1 test "
                     f"needs at least {min_points} (a record of at least {need:g}{unit})")
        return ZeroOneResult(K=float("nan"), verdict="too short", K_c=empty, c=empty, n_cut=0,
                             notes=tuple(notes), **common)
    size = float(np.max(np.abs(phi)))
    spread = float(np.ptp(phi))
    if spread <= REPEAT_TOL * size:
        notes.append(f"the samples repeat to {spread / size:.1e} of their size (periodic at this "
                     "sampling, e.g. a stroboscopic series of a periodic orbit): no K from rounding noise")
        return ZeroOneResult(K=float("nan"), verdict="regular (repeats)", K_c=empty, c=empty, n_cut=0,
                             notes=tuple(notes), **common)
    oversampled = False
    if step == 1 and subsample != "auto":
        lag = delay_autocorr(x)
        if lag > 5:
            oversampled = True
            notes.append(f"the series looks oversampled (autocorrelation lag {lag} samples); "
                         "K may be near 0 whatever the dynamics: use subsample='auto'")
    n_cut = int(n_cut or max(2, big_n // 10))
    rng = np.random.default_rng(seed)
    cs = rng.uniform(c_range[0], c_range[1], n_c)
    kc = np.array([_k_of_c(phi, c, n_cut) for c in cs])
    k_med = float(np.median(kc))
    if oversampled:
        verdict = "undecided"
    elif k_med >= K_CHAOTIC:
        verdict = "chaotic"
        notes.append("K near 1 says the series is irregular at this sampling; the test assumes deterministic "
                     "data, and noise gives K near 1 too (white noise: 0.998): a surrogate test or a "
                     "model-based exponent is what excludes noise")
    elif k_med <= K_REGULAR:
        verdict = "regular"
    else:
        verdict = "undecided"
    return ZeroOneResult(K=k_med, verdict=verdict, K_c=kc, c=cs, n_cut=n_cut, notes=tuple(notes), **common)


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
