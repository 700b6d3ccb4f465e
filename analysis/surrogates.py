"""Surrogate-data tests with a nonlinear-prediction-error statistic.

Null hypotheses:

``"iaaft"``
    a stationary linear Gaussian process, observed through a static monotone function
    (iteratively refined amplitude-adjusted Fourier-transform surrogates, Schreiber & Schmitz
    1996): same amplitude distribution, (nearly) the same power spectrum. For oscillatory data
    the series is first trimmed so that its ends match (value and slope), which removes the
    spurious high-frequency power a periodic continuation would otherwise add.
``"pps"``
    a noise-driven periodic orbit (pseudo-periodic surrogates, Small, Yu & Harrison 2001): the
    surrogate follows the reconstructed attractor and jumps between neighbouring points with
    probability exp(-d / rho). It keeps the cycle-scale shape and destroys the fine structure
    between cycles; rejecting it points to deterministic dynamics within the cycles.

The statistic is the normalised error of the zeroth-order (nearest-analogue) predictor ``h``
steps ahead; nonlinear determinism makes the original more predictable than its surrogates.
With ``n`` surrogates the one-sided rank p-value is ``(1 + #{surrogate <= original}) / (n + 1)``.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass, field

import numpy as np
from scipy.spatial import cKDTree

from ._util import AnalysisInputError, as_array, jsonable
from .embedding import delay_autocorr, delay_embed, delay_mutual_information, nearest_neighbours


def iaaft(x, rng: np.random.Generator, *, max_iter: int = 200, tol: float = 1e-8) -> np.ndarray:
    """One IAAFT surrogate of ``x`` (exactly the same values, spectrum matched iteratively)."""
    x = np.asarray(x, dtype=float)
    target_amp = np.abs(np.fft.rfft(x))
    sorted_x = np.sort(x)
    s = rng.permutation(x)
    prev = None
    for _ in range(max_iter):
        f = np.fft.rfft(s)
        phases = np.angle(f)
        s = np.fft.irfft(target_amp * np.exp(1j * phases), x.size)
        ranks = np.argsort(np.argsort(s))
        s = sorted_x[ranks]
        if prev is not None and np.array_equal(ranks, prev):
            break
        prev = ranks
    return s


#: normalised prediction errors below this are rounding: an exactly repeating record (fe's periodic
#: clearance control repeats to 6e-17 m of a 5e-5 m signal, its error 2.7e-14 against its
#: surrogates' 1e-13; the reference's repeats to 2e-13 m, 5.5e-10 against 4.7e-10..5.2e-10). Any
#: record with dynamics between its cycles has errors of 1e-3 and more.
PREDICTION_FLOOR = 1e-9


def pseudo_periodic(x, rng: np.random.Generator, *, dim: int, delay: int, rho: float | None = None,
                    k: int = 10) -> np.ndarray:
    """One pseudo-periodic surrogate (Small et al. 2001) of ``x`` with the given embedding.

    ``rho`` is the noise radius; default: the median distance to the k-th nearest neighbour
    divided by 4 (so the surrogate mostly follows the data and jumps between nearby orbits).

    The jumps go to points that have a successor; the last embedded point (which has none) is
    left by a jump to one of its neighbours, so the surrogate never stalls at the end of the
    data (it used to repeat the last value there, which made an exactly periodic record's
    surrogates less predictable than the record itself)."""
    full = delay_embed(x, dim, delay)
    y = full[:-1]                                # points with a successor: the jump targets
    tree = cKDTree(y)
    d, idx = tree.query(full, k=k + 1)           # the last point's neighbours too (itself not among them)
    if rho is None:
        rho = float(np.median(d[:-1, -1])) / 4.0 or 1e-12
    out = np.empty(len(x))
    cur = int(rng.integers(len(y)))
    for t in range(len(x)):
        out[t] = full[cur, 0]
        w = np.exp(-(d[cur] - d[cur, 0]) / rho)  # relative to the nearest (itself, except at the end)
        nxt = idx[cur][rng.choice(k + 1, p=w / w.sum())]
        cur = nxt + 1
    return out


def trim_to_matching_ends(x, max_trim: float = 0.1) -> np.ndarray:
    """The longest-kept sub-series (dropping at most ``max_trim`` of it at each end) whose first
    and last values and slopes match best — for Fourier-based surrogates."""
    x = np.asarray(x, float)
    n = x.size
    cut = max(1, int(max_trim * n))
    if n < 8:
        return x
    sd = x.std() or 1.0
    heads = np.arange(0, cut)
    tails = np.arange(n - cut, n - 1)
    dx = np.diff(x)
    cost = ((x[heads][:, None] - x[tails][None, :]) ** 2 + (dx[heads][:, None] - dx[tails - 1][None, :]) ** 2) / sd ** 2
    a, b = np.unravel_index(np.argmin(cost), cost.shape)
    return x[heads[a]:tails[b] + 1]


def prediction_error(x, *, dim: int, delay: int, horizon: int = 1, theiler: int = 0) -> float:
    """Normalised error of the nearest-analogue predictor ``horizon`` steps ahead.

    For each delay vector, the value ``horizon`` steps after its nearest neighbour (outside the
    temporal window) predicts its own future; RMS error divided by the series' std."""
    x = np.asarray(x, float)
    y = delay_embed(x, dim, delay)
    span = (dim - 1) * delay
    m = y.shape[0] - horizon
    idx, _ = nearest_neighbours(y[:m], theiler)
    ok = idx >= 0
    future = x[span + horizon: span + horizon + m]
    err = future[ok] - future[idx[ok]]
    return float(np.sqrt(np.mean(err ** 2)) / x.std())


@dataclass(frozen=True)
class SurrogateResult:
    """Surrogate test result: statistic of the data and of every surrogate, rank and p-value."""

    null: str
    statistic: float
    surrogate_statistics: np.ndarray = field(repr=False)
    rank: int = 0
    p_value: float = 1.0
    rejected: bool = False
    alpha: float = 0.05
    dim: int = 0
    delay: int = 0
    horizon: int = 1
    n_surrogates: int = 0
    seed: int | None = None

    def to_dict(self) -> dict:
        return jsonable(asdict(self))


def surrogate_test(series, *, null: str = "iaaft", n_surrogates: int = 39, dim: int = 3,
                   delay: int | None = None, horizon: int = 1, alpha: float = 0.05,
                   seed: int | None = 0, channel: str | None = None,
                   max_points: int | None = 4000) -> SurrogateResult:
    """Rank test of the nonlinear prediction error of ``series`` against surrogates.

    ``rank`` is the number of surrogates whose error is <= the data's (0: the data are the most
    predictable), errors below PREDICTION_FLOOR counting as 0 (a record that repeats to rounding
    is the null's periodic orbit: its surrogates' rounding-level errors are not "less
    predictable"); ``p_value = (1 + rank) / (n_surrogates + 1)``; ``rejected`` if p <= alpha.
    The delay defaults to the Rosenstein rule (min of ACF 1-1/e lag and first MI minimum); long
    series are cut to their first ``max_points`` samples (the test's cost is n_surrogates
    neighbour searches)."""
    x = as_array(series, channel)
    if x.ndim != 1:
        raise AnalysisInputError("surrogate_test takes one channel (a 1-D series)")
    if max_points and x.size > max_points:
        x = x[:max_points]
    if x.size < 100:
        raise AnalysisInputError(f"series has {x.size} points; the surrogate test needs at least 100")
    if delay is None:
        a, mi = delay_autocorr(x), delay_mutual_information(x)
        delay = a if mi is None else min(a, mi)
    rng = np.random.default_rng(seed)
    if null == "iaaft":
        x = trim_to_matching_ends(x)
        make = lambda: iaaft(x, rng)            # noqa: E731
    elif null == "pps":
        make = lambda: pseudo_periodic(x, rng, dim=dim, delay=delay)   # noqa: E731
    else:
        raise AnalysisInputError(f"unknown null {null!r}; use 'iaaft' or 'pps'")
    theiler = delay * dim
    stat = prediction_error(x, dim=dim, delay=delay, horizon=horizon, theiler=theiler)
    surr = np.array([prediction_error(make(), dim=dim, delay=delay, horizon=horizon, theiler=theiler)
                     for _ in range(n_surrogates)])
    # a record predicted to rounding is an exact cycle (the null itself): its error and its
    # surrogates' are rounding noise, not compared (ties, so never a rejection)
    floor = lambda e: np.where(e < PREDICTION_FLOOR, 0.0, e)           # noqa: E731
    rank = int(np.sum(floor(surr) <= floor(stat)))
    p = (1 + rank) / (n_surrogates + 1)
    return SurrogateResult(null=null, statistic=stat, surrogate_statistics=surr, rank=rank, p_value=p,
                           rejected=bool(p <= alpha), alpha=alpha, dim=dim, delay=int(delay),
                           horizon=horizon, n_surrogates=n_surrogates, seed=seed)
