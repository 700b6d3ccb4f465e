"""Delay embedding and its parameters: delay (autocorrelation, mutual information), dimension
(Cao's method), and the nearest-neighbour search with exact temporal exclusion that both Cao's
method and Rosenstein's estimator use.

All neighbour searches use :class:`scipy.spatial.cKDTree`; memory is O(N) (no N x N matrix).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ._util import AnalysisInputError, as_array, jsonable

#: entries (rows x k) per KD-tree query call; bounds the temporary memory of a search
_QUERY_BLOCK = 1_000_000


def delay_embed(x, dim: int, delay: int) -> np.ndarray:
    """Delay vectors ``Y_j = [x_j, x_{j+tau}, ..., x_{j+(m-1)tau}]``.

    A 2-D input ``(N, c)`` gives the multichannel embedding: the ``m`` delays of every channel
    side by side, ``Y_j = [x1_j .. x1_{j+(m-1)tau}, x2_j .. x2_{j+(m-1)tau}, ...]`` (``c*m``
    columns). Returns an array of shape ``(N - (m-1) tau, m)`` (or ``c*m`` columns)."""
    arr = np.asarray(x, dtype=float)
    dim, delay = int(dim), int(delay)
    if dim < 1 or delay < 1:
        raise AnalysisInputError(f"embedding needs dim >= 1 and delay >= 1, got dim={dim}, delay={delay}")
    arr = arr[:, None] if arr.ndim == 1 else arr
    m_pts = arr.shape[0] - (dim - 1) * delay
    if m_pts < 1:
        raise AnalysisInputError(
            f"series of {arr.shape[0]} points is too short for dim={dim}, delay={delay} "
            f"(needs more than {(dim - 1) * delay})")
    cols = [arr[k * delay:k * delay + m_pts, c] for c in range(arr.shape[1]) for k in range(dim)]
    return np.ascontiguousarray(np.column_stack(cols))


def autocorrelation(x, max_lag: int | None = None) -> np.ndarray:
    """Normalised autocorrelation (biased estimator, via FFT) for lags ``0..max_lag``."""
    arr = as_array(x)
    arr = arr[:, None] if arr.ndim == 1 else arr
    arr = arr - arr.mean(axis=0)
    n = arr.shape[0]
    max_lag = n - 1 if max_lag is None else min(int(max_lag), n - 1)
    nfft = 1 << int(np.ceil(np.log2(2 * n)))
    f = np.fft.rfft(arr, nfft, axis=0)
    acf = np.fft.irfft(np.abs(f) ** 2, nfft, axis=0)[:max_lag + 1].sum(axis=1)
    if not acf[0] > 0:
        raise AnalysisInputError("the series is constant: no autocorrelation")
    return acf / acf[0]


def delay_autocorr(x, threshold: float = 1.0 - 1.0 / np.e, max_lag: int | None = None) -> int:
    """Delay at which the autocorrelation has dropped by ``threshold`` (default ``1 - 1/e``).

    This is Rosenstein et al.'s (1993) choice: the first lag where ACF < 1 - threshold = 1/e.
    For a 2-D input the channels' autocovariances are summed (on standardised channels the
    result is the mean ACF). Falls back to ``max_lag`` (N/4) if never reached."""
    arr = as_array(x)
    if arr.ndim == 2:
        arr = (arr - arr.mean(axis=0)) / np.where(arr.std(axis=0) > 0, arr.std(axis=0), 1.0)
    n = arr.shape[0]
    max_lag = max(1, n // 4) if max_lag is None else int(max_lag)
    acf = autocorrelation(arr, max_lag)
    below = np.nonzero(acf < 1.0 - threshold)[0]
    return int(below[0]) if below.size else int(max_lag)


def mutual_information(x, max_lag: int, bins: int | None = None, start: int = 0) -> np.ndarray:
    """Histogram estimate of the mutual information I(x_t; x_{t+lag}) [nats], lags start..max_lag.

    ``bins`` equal-width bins (default sqrt(N/5), between 8 and 64)."""
    arr = as_array(x)
    if arr.ndim != 1:
        raise AnalysisInputError("mutual_information takes a 1-D series")
    n = arr.size
    bins = int(bins or max(8, min(64, int(np.sqrt(n / 5)))))
    edges = np.linspace(arr.min(), arr.max(), bins + 1)
    codes = np.clip(np.searchsorted(edges, arr, side="right") - 1, 0, bins - 1)
    out = np.empty(int(max_lag) + 1 - start)
    for lag in range(start, int(max_lag) + 1):
        a, b = codes[:n - lag], codes[lag:]
        joint = np.bincount(a * bins + b, minlength=bins * bins).reshape(bins, bins) / a.size
        pa, pb = joint.sum(axis=1), joint.sum(axis=0)
        nz = joint > 0
        out[lag - start] = float((joint[nz] * np.log(joint[nz] / np.outer(pa, pb)[nz])).sum())
    return out


def delay_mutual_information(x, max_lag: int | None = None, bins: int | None = None,
                             max_fraction: float = 0.5) -> int | None:
    """First local minimum of the mutual information (Fraser & Swinney 1986); None if none.

    Only minima where the MI has fallen to ``max_fraction`` of MI(0) or below count: the histogram
    estimate ripples at small lags for smooth signals (a pure sine has no real minimum at all).
    For a 2-D input the first channel is used."""
    arr = as_array(x)
    arr = arr if arr.ndim == 1 else arr[:, 0]
    max_lag = max(3, arr.size // 10) if max_lag is None else int(max_lag)
    lag0, chunk = 0, 16
    mi = np.empty(0)
    while lag0 <= max_lag:       # in chunks, stopping at the first minimum
        hi = min(max_lag, lag0 + chunk)
        mi = np.concatenate([mi, mutual_information(arr, hi, bins, start=lag0)])
        for lag in range(1, mi.size - 1):
            if mi[lag] < mi[lag - 1] and mi[lag] <= mi[lag + 1] and mi[lag] <= max_fraction * mi[0]:
                return lag
        lag0, chunk = hi + 1, 2 * chunk
    return None


def nearest_neighbours(points: np.ndarray, theiler: int, *, p: float = 2.0, k0: int = 8,
                       workers: int = 1, tree: cKDTree | None = None):
    """Nearest neighbour of every point with exact temporal exclusion ``|j - j*| > theiler``.

    Queries ``k`` neighbours and, for the points whose ``k`` neighbours all fall inside the
    exclusion window, repeats with ``4k``, ... up to ``2*theiler + 2`` (which is always enough).
    Memory is O(N): queries go in blocks of at most ``_QUERY_BLOCK`` entries.

    Returns
    -------
    index : ndarray of int
        Neighbour index, -1 where no admissible neighbour exists (only for very short series).
    distance : ndarray
        Distance to it (``inf`` where none), in the Minkowski ``p``-norm.
    """
    points = np.asarray(points, dtype=float)
    n = points.shape[0]
    theiler = max(0, int(theiler))
    tree = cKDTree(points) if tree is None else tree
    index = np.full(n, -1, dtype=np.int64)
    dist = np.full(n, np.inf)
    todo = np.arange(n)
    k_cap = min(n, 2 * theiler + 2)
    k = min(max(2, k0), k_cap)
    while todo.size:
        still = []
        block = max(1, _QUERY_BLOCK // k)
        for s in range(0, todo.size, block):
            rows = todo[s:s + block]
            d, i = tree.query(points[rows], k=k, p=p, workers=workers)
            d, i = d.reshape(rows.size, k), i.reshape(rows.size, k)
            ok = (i < n) & (np.abs(i - rows[:, None]) > theiler)
            has = ok.any(axis=1)
            first = ok.argmax(axis=1)
            sel = np.nonzero(has)[0]
            index[rows[sel]] = i[sel, first[sel]]
            dist[rows[sel]] = d[sel, first[sel]]
            still.append(rows[~has])
        todo = np.concatenate(still)
        if k >= k_cap:
            break
        k = min(4 * k, k_cap)
    return index, dist


@dataclass(frozen=True)
class CaoResult:
    """Cao's (1997) E1(d), E2(d) and the chosen embedding dimension.

    ``E1[d-1]`` compares dimension d+1 with d; it saturates near 1 once d is large enough.
    ``E2`` stays near 1 for all d for random data and departs from 1 for deterministic data."""

    dims: np.ndarray
    E1: np.ndarray
    E2: np.ndarray
    dimension: int
    delay: int
    threshold: float

    def to_dict(self) -> dict:
        return jsonable(self.__dict__)


def cao_dimension(x, delay: int, *, max_dim: int = 10, threshold: float = 0.9,
                  theiler: int = 0, workers: int = 1, full: bool = False) -> CaoResult:
    """Minimum embedding dimension by Cao's method (max-norm neighbours, temporal exclusion).

    The dimension is the first d with ``E1(d) >= threshold`` (E1 has stopped growing), at
    least 1. For a 2-D input d counts delays per channel. Unless ``full``, the computation
    stops two dimensions after the threshold is reached."""
    arr = as_array(x)
    e_vals, es_vals = [], []
    for d in range(1, max_dim + 2):
        if arr.shape[0] - d * delay < 10:
            break
        y_d1 = delay_embed(arr, d + 1, delay)           # (M_{d+1}, ...)
        y_d = delay_embed(arr, d, delay)[:y_d1.shape[0]]
        idx, dist = nearest_neighbours(y_d, theiler, p=np.inf, workers=workers)
        ok = (idx >= 0) & (dist > 0)
        if not (idx >= 0).any():
            raise AnalysisInputError(
                f"no delay vector of the {arr.shape[0]}-point series has a neighbour outside the temporal "
                f"exclusion of {theiler} samples (dimension {d}, delay {delay}): the record is too short "
                "for its mean period; a longer record is needed")
        if not ok.any():
            # every point coincides with its nearest neighbour (a series of few distinct values:
            # a two-level or coarsely quantised signal): E(d) is undefined at this d (it was a
            # mean of nothing, NaN with a RuntimeWarning); the ratios through it are skipped
            e_vals.append(np.nan)
            es_vals.append(np.nan)
            continue
        j, jn = np.nonzero(ok)[0], idx[ok]
        d1 = np.max(np.abs(y_d1[j] - y_d1[jn]), axis=1)
        e_vals.append(np.mean(d1 / dist[ok]))
        # E*: distance of the extra coordinate(s) only
        arr2 = arr[:, None] if arr.ndim == 1 else arr
        extra = arr2[d * delay:d * delay + y_d1.shape[0]]
        es_vals.append(np.mean(np.max(np.abs(extra[j] - extra[jn]), axis=1)))
        if not full and len(e_vals) >= 3:
            e1_now = np.array(e_vals[1:]) / np.array(e_vals[:-1])
            hit = np.nonzero(e1_now >= threshold)[0]
            if hit.size and e1_now.size >= hit[0] + 2:
                break
    e_vals, es_vals = np.array(e_vals), np.array(es_vals)
    if e_vals.size < 2:
        raise AnalysisInputError(f"series of {arr.shape[0]} points is too short for Cao's method with delay {delay}")
    e1 = e_vals[1:] / e_vals[:-1]
    e2 = es_vals[1:] / es_vals[:-1]
    dims = np.arange(1, e1.size + 1)
    if not np.isfinite(e1).any():
        raise AnalysisInputError(
            f"Cao's method found no pair of distinct neighbouring delay vectors in dimensions 1-{e_vals.size} "
            f"(delay {delay}): the series repeats a few values exactly (a two-level or coarsely quantised "
            "signal); give the embedding dimension")
    above = np.nonzero(e1 >= threshold)[0]          # NaN ratios (an undefined E) are never above
    dimension = int(dims[above[0]]) if above.size else int(dims[-1])
    return CaoResult(dims, e1, e2, dimension, int(delay), float(threshold))
