"""Largest Lyapunov exponent from a time series: Rosenstein, Collins & De Luca (1993).

The recipe the paper uses (its section 5): mean period P from the spectrum; delay tau and
embedding dimension m; for every delay vector Y_j its nearest neighbour Y_j* with |j - j*| > P;
the mean log distance y(i) = <ln ||Y_{j+i} - Y_{j*+i}||> of the pairs i steps later; the slope of
a straight line fitted to the linear part of y(i), divided by dt, is the exponent [1/s].

What this implementation adds (see docs/analysis.md):

* tau = the smaller of the autocorrelation 1 - 1/e lag and the first mutual-information minimum;
  m from Cao's method; P from the power-weighted mean frequency. All overridable.
* KD-tree neighbour search with exact temporal exclusion; memory O(N).
* The linear region is found automatically (between 20 % and 70 % of the rise of y(i) to its
  plateau), and its R^2 is reported. For a sampled flow (mean period >= 4 samples) y(i) is first
  averaged over one mean period and the window spans at least one: on spiral-type attractors
  y(i) oscillates at the mean period, and a window found on, and a line fitted to, the raw
  curve depend on the oscillation's phase (up to 10 % on a curve oscillating by half an e-fold;
  tests/test_analysis_rosenstein.py).
* The fit model (``fit``). On a sampled flow the separations keep a component that does not grow:
  along the flow (a flow's exponent along itself is zero). The mean log distance is then
  ln(A e^(lambda t) + B), which bends upward and whose local slope approaches lambda only after
  the growing part dominates; on slowly diverging spiral-type attractors that happens near the
  plateau, and a straight line through the window underestimates lambda by a fifth to a half.
  ``fit="auto"`` (the default) fits that model (B >= 0; the straight line is its B = 0 case)
  when the window's curve bends upward on a sampled flow and the straight line otherwise (maps,
  and curves bending downward, such as Lorenz's, keep Rosenstein's line to the bit);
  ``mle_line`` keeps the line's slope. The verdict judges the model fitted: its rise across the
  window and its R^2 (docs/analysis.md).
* ``distance="transverse"`` (an option; Rosenstein's full distance is the default) removes the
  component of each separation along the local flow direction, which a flow does not stretch
  exponentially (docs/analysis.md has the measured effect).
* A verdict, ``exponential_divergence``: True only if the fitted line rises by at least
  ``min_rise`` (one e-fold) across the window with R^2 >= ``min_r2`` (judged on y(i) up to its
  plateau: where the default horizon ends before y(i) saturates, on the curve extended until it
  does, while the exponent stays the fit on the first horizon), the separations grow to
  at least ``MIN_PLATEAU_FRACTION`` of the attractor's size, and the record spans at least
  ``MIN_RECORD_PERIODS`` mean periods and is stationary (its halves' mean frequencies within
  ``MAX_FREQUENCY_DRIFT`` spectral widths: a chirp's neighbours separate linearly). Regular signals give a flat or oscillating y(i) whose rise
  is far below one e-fold; an orbit repeating to rounding or to a solver's tolerance gives a
  divergence that stops at the noise level; a record of a few mean periods of slowly correlated
  noise can rise as chaos does. Exponential divergence is not chaos by itself: linear stochastic
  dynamics is excluded by a surrogate test (:mod:`flexchaos.analysis.surrogates`), not here.
* ``prefilter`` (an option, off by default): a centred Savitzky-Golay smoothing filter (order 2,
  a FIR filter) applied before embedding, against observational noise. A FIR filter is a fixed
  linear map of a longer delay vector, so it leaves the exponents unchanged (Broomhead, Huke &
  Muldoon 1992); it only narrows the noise floor under y(i). ``"auto"`` uses one fifth of the mean
  period on a sampled flow and nothing on a map (docs/analysis.md has the measured effect).
* A 2-D input (N, channels) is the multichannel "combined direction" embedding: every channel
  is standardised (zero mean, unit variance) and its m delays are put side by side.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

from scipy.spatial import cKDTree

from ._util import AnalysisInputError, as_array, jsonable, time_step_of
from .embedding import cao_dimension, delay_autocorr, delay_embed, delay_mutual_information, nearest_neighbours
from .noise import noise_level, simple_noise_reduction
from .spectrum import frequency_drift, mean_period as _mean_period

#: default fractions of the rise of y(i) (from y(0) to its plateau) that bound the fit window
FIT_FRACTIONS = (0.2, 0.7)
#: the verdict: minimum rise of the fitted line across the window [e-folds] and minimum R^2
MIN_RISE = 1.0
MIN_R2 = 0.9
#: at least this many reference points must have a neighbour usable over the whole horizon
MIN_REFERENCES = 50
#: the divergence curve is smoothed over one mean period (and the fit spans at least one) when
#: the mean period spans at least this many samples (a sampled flow); maps are left as they are
MIN_FLOW_SAMPLES = 4.0
#: prefilter="auto": Savitzky-Golay window = mean period / this (odd, >= 3 samples), applied only
#: when the mean period spans at least PREFILTER_MIN_SAMPLES samples
PREFILTER_FRACTION = 5.0
PREFILTER_MIN_SAMPLES = 15.0
#: denoise: Schreiber's simple nonlinear noise reduction with eps = DENOISE_EPS noise levels, in
#: windows of DENOISE_HALF_WIDTH samples either side, DENOISE_PASSES times; "auto" applies it
#: (with the noise level estimated from the data) where the prefilter does not: a mean period
#: below PREFILTER_MIN_SAMPLES samples (maps)
DENOISE_EPS = 4.0
DENOISE_HALF_WIDTH = 1
DENOISE_PASSES = 2
#: jacobian=True: local linear maps over JACOBIAN_STEP_FRACTION of the mean period (at least one
#: sample), fitted by least squares to JACOBIAN_NEIGHBOURS x (number of coordinates) neighbours,
#: directions whose singular value is below JACOBIAN_RCOND of the largest left out
JACOBIAN_STEP_FRACTION = 0.1
JACOBIAN_NEIGHBOURS = 5
JACOBIAN_RCOND = 0.02
#: distance="transverse": the local flow direction is Y(i+q) - Y(i-q), q = mean period / this
TANGENT_SAMPLES = 20.0
#: the verdict: the separations must saturate at no less than this fraction of the attractor's
#: size (the RMS distance of the delay vectors from their mean). A chaotic attractor's separations
#: grow to its size (0.11-1.1 of it on the accuracy table's clean records); on an orbit that repeats to
#: rounding or to a solver's tolerance the nearest neighbours are the same point a period later,
#: and their "divergence" stops at that noise level (5e-8 of the size on exudyn's periodic clearance
#: control, 3e-10 on the reference's, docs/bench.md)
MIN_PLATEAU_FRACTION = 1e-3
#: the verdict: the record must span at least this many mean periods. The neighbours are at least a
#: mean period apart in time; in a record of a few mean periods they come from a handful of passes,
#: and a slow drift separates them as divergence would: 4 of 20 draws of red noise with phi = 0.999
#: (6-9 mean periods in 5000 samples) and 3 of 20 random walks (5-14) were "divergent" without this
#: rule (benchmarks/accuracy_lyapunov.py, 2026-12-17). The chaotic records of the accuracy table
#: span 34-445 mean periods, the robot's and the clearance controls' hundreds.
MIN_RECORD_PERIODS = 20.0
#: the verdict: the record must be stationary, its halves' mean frequencies no more than this many
#: spectral widths apart (:func:`flexchaos.analysis.spectrum.frequency_drift`). A sine whose
#: frequency drifts (a chirp) is deterministic and regular, but its nearest neighbours come from
#: times of slightly different frequency and separate linearly, and y(i) rose by 1.5 e-folds with
#: R^2 0.96 on a sine swept from 1 to 1.3 Hz over 5000 samples: "divergent" without this rule. The
#: drift was at most 0.29 widths on every record of the accuracy benchmark (chaotic, noisy,
#: stochastic) and on the clearance records, 1.05 on a sweep of 5 %, 2.0 on 10 %, 4.7 on 30 %
#: (2026-12-17)
MAX_FREQUENCY_DRIFT = 1.0
#: fit="auto": the models the window's curve is fitted with (see :func:`offset_fit`)
FIT_MODELS = ("auto", "line", "offset")
#: fit="auto" keeps the line unless the growing part of the offset model is at least this many
#: times the non-growing part at the window's end: only then does the window show growth (on the
#: flows of the accuracy table, clean and noisy, with and without the prefilter, it was 3 or more in
#: all 71 fits, 2026-12-17; on a periodic curve flat to rounding, 1e-4)
OFFSET_MIN_END_RATIO = 1.0


@dataclass(frozen=True)
class LyapunovResult:
    """Everything Rosenstein's estimator computed; never just a number.

    Attributes
    ----------
    mle : float
        Slope of the fitted line divided by dt [1/s] (the paper's number). NaN if no usable
        neighbour pairs exist.
    exponential_divergence : bool
        The verdict, judged on y(i) up to its plateau (where the default horizon ends before it, on
        the curve extended until it saturates, ``parameters["verdict_curve"]``, ``verdict_rise``):
        the fitted model rises by >= ``min_rise`` e-folds with R^2 >= ``min_r2``, the
        separations saturate at >= ``MIN_PLATEAU_FRACTION`` of the attractor's size, the
        record spans >= ``MIN_RECORD_PERIODS`` mean periods, and its halves' mean frequencies are
        within ``MAX_FREQUENCY_DRIFT`` spectral widths (module docstring).
    divergence_rise : float
        Rise of the fitted line across the window, ``slope * (i1 - i0)`` [e-folds].
    r2 : float
        Coefficient of determination of the fit.
    fit_range : (float, float)
        Fit window [s]; ``fit_steps`` the same in steps.
    delay, embedding_dimension : int
        Embedding delay [samples] and dimension (delays per channel).
    mean_period : float
        Mean period [s] (``mean_period_steps`` in samples; the temporal exclusion uses it).
    n_points : int
        Length of the input series.
    times, divergence, pair_counts : ndarray
        The divergence curve: i*dt, y(i) = mean ln d_j(i), and the number of pairs averaged.
    divergence_smoothed : ndarray
        y(i) averaged over one mean period (sampled flows; y itself for maps): the curve the
        window is found on and the line is fitted to.
    mle_jacobian : float
        With ``jacobian=True``: the largest exponent from local linear maps fitted on the same
        embedding (Sano & Sawada 1985), a cross-check [1/s]; NaN otherwise.
    mle_line : float
        The slope of the straight line fitted to the window [1/s] (Rosenstein's number); equal to
        ``mle`` unless the fit model is "line + offset" (``parameters["fit_model"]``).
    """

    mle: float
    exponential_divergence: bool
    divergence_rise: float
    r2: float
    fit_range: tuple[float, float]
    fit_steps: tuple[int, int]
    delay: int
    embedding_dimension: int
    mean_period: float
    mean_period_steps: float
    theiler_window: int
    n_points: int
    n_channels: int
    dt: float
    max_steps: int
    n_references: int
    plateau: float
    saturated: bool
    times: np.ndarray = field(repr=False)
    divergence: np.ndarray = field(repr=False)
    pair_counts: np.ndarray = field(repr=False)
    divergence_smoothed: np.ndarray | None = field(default=None, repr=False)
    mle_jacobian: float = float("nan")
    mle_line: float = float("nan")
    parameters: dict = field(default_factory=dict)
    notes: tuple[str, ...] = ()

    @property
    def verdict_rise(self) -> float:
        """The rise the verdict judged [e-folds]: ``divergence_rise``, or, where y(i) had not
        reached its plateau within the default horizon, the rise on the curve extended until it
        does (``parameters["verdict_curve"]``)."""
        v = self.parameters.get("verdict_curve")
        return float(v["rise"]) if v else self.divergence_rise

    @property
    def verdict_r2(self) -> float:
        """The R^2 the verdict judged: ``r2``, or that on the extended curve (as ``verdict_rise``)."""
        v = self.parameters.get("verdict_curve")
        return float(v["r2"]) if v else self.r2

    def to_dict(self) -> dict:
        """JSON-serialisable dict (arrays as lists, NaN as None)."""
        return jsonable(asdict(self))


def lyapunov_rosenstein(series, dt: float | None = None, *, channels=None, delay: int | None = None,
                        dim: int | None = None, mean_period: float | None = None,
                        max_steps: int | None = None, fit_range: tuple[float, float] | None = None,
                        fit_fractions: tuple[float, float] = FIT_FRACTIONS, min_rise: float = MIN_RISE,
                        min_r2: float = MIN_R2, max_dim: int = 10, distance: str = "full",
                        tangent_half_width: int | None = None, prefilter: int | str | None = None,
                        denoise: float | str | None = None, jacobian: bool = False, fit: str = "auto",
                        workers: int = 1, cache: dict | None = None) -> LyapunovResult:
    """Largest Lyapunov exponent by Rosenstein's method, with a divergence verdict.

    Parameters
    ----------
    series : array_like, shape (N,) or (N, channels), or xarray.Dataset
        The series. A 2-D array (or a list of Dataset channels) gives the multichannel
        "combined direction" embedding (channels standardised, m delays of each side by side).
    dt : float
        Sampling interval [s]; from the Dataset's ``time`` coordinate if omitted.
    channels : str or list of str
        Dataset variable(s), e.g. ``"x"`` or ``["x", "y", "rz"]``.
    delay, dim : int, optional
        Embedding delay [samples] and dimension; default: min(ACF 1-1/e lag, first MI minimum)
        and Cao's method.
    mean_period : float, optional
        Mean period [s] for the temporal exclusion; default 1 / power-weighted mean frequency.
    max_steps : int, optional
        Horizon of the divergence curve [steps]; default min(max(30, 10 P), M // 3).
    fit_range : (float, float), optional
        Fit window [s], overriding the automatic detection.
    fit_fractions : (float, float)
        The automatic window spans from y(0) + f0*R to y(0) + f1*R, R = plateau - y(0).
    min_rise, min_r2 : float
        Verdict thresholds.
    prefilter : int, "auto" or None
        Width [samples, odd >= 3] of a centred order-2 Savitzky-Golay filter applied to every
        channel before embedding (the record loses width - 1 samples); ``"auto"``: mean period / 5
        on a sampled flow with a mean period of at least 15 samples, none otherwise. Off by
        default.
    denoise : float, "auto" or None
        Schreiber's (1993) simple nonlinear noise reduction of every channel before embedding:
        each sample becomes the mean middle sample of the 3-sample windows within
        ``DENOISE_EPS`` (4) noise levels of its own (maximum norm), twice. A number is the noise
        level as a fraction of the channel's standard deviation; ``"auto"`` estimates it from
        the data (:func:`flexchaos.analysis.noise.noise_level`) and applies the reduction only
        where ``prefilter="auto"`` does not (a mean period below 15 samples: maps). The delay
        and the dimension, unless given, are chosen on the record before the reduction (whose
        exact duplicates Cao's method drops). Off by default.
    jacobian : bool
        Also estimate the exponent from local linear maps (:func:`local_jacobian_lle`, Sano &
        Sawada 1985) on the same embedding: ``mle_jacobian``. Off by default.
    fit : "auto", "line" or "offset"
        The model fitted to the window: "line" (Rosenstein's straight line), "offset"
        (ln(A e^(lambda t) + B), B >= 0: a growing and a non-growing part, :func:`offset_fit`), or
        "auto" (default): "offset" on a sampled flow (mean period >= 4 samples) whose curve bends
        upward in the window, "line" otherwise.
    workers : int
        Threads for the KD-tree queries (-1: all cores).
    cache : dict, optional
        A dict the caller keeps across calls: the embedding, the neighbours and the divergence
        curve of an input are computed once and reused by a later call with the same series
        (the same values, compared as bytes), ``dt`` and embedding settings, whatever its fit
        settings (``fit_range``, ``fit_fractions``, ``min_rise``, ``min_r2``, ``jacobian``). The
        result is the same as without the cache, to the bit.

    Returns
    -------
    LyapunovResult
    """
    x = as_array(series, channels)
    dt = time_step_of(series, dt)
    if dt is None:
        raise AnalysisInputError("lyapunov_rosenstein needs dt (the sampling interval)")
    setting = dict(delay=delay, dim=dim, mean_period=mean_period, max_steps=max_steps, max_dim=max_dim,
                   distance=distance, tangent_half_width=tangent_half_width, prefilter=prefilter, denoise=denoise)
    key = prep = None
    if cache is not None:
        import hashlib
        xc = np.ascontiguousarray(x)
        key = (hashlib.sha256(xc.tobytes()).hexdigest(), xc.shape, xc.dtype.str, float(dt), repr(sorted(setting.items())))
        prep = cache.get(key)
    if prep is None:
        prep = _divergence(x, dt, workers=workers, **setting)
        if key is not None:
            cache[key] = prep
    if fit not in FIT_MODELS:
        raise AnalysisInputError(f"fit must be one of {', '.join(FIT_MODELS)}, got {fit!r}")
    return _fitted(prep, fit_range=fit_range, fit_fractions=fit_fractions, min_rise=min_rise, min_r2=min_r2,
                   jacobian=jacobian, fit=fit)


def _divergence(x, dt, *, delay, dim, mean_period, max_steps, max_dim, distance, tangent_half_width, prefilter,
                denoise, workers) -> dict:
    """Rosenstein's estimator up to the divergence curve (everything but the fit): the
    embedding, the neighbours, y(i), and what the result reports about them."""
    n = x.shape[0]
    n_ch = 1 if x.ndim == 1 else x.shape[1]
    if n < 20:
        raise AnalysisInputError(f"series has {n} points; Rosenstein's method needs at least a few hundred")
    if x.ndim == 2:
        sd = x.std(axis=0)
        if np.any(sd == 0):
            raise AnalysisInputError(f"channel(s) {list(np.nonzero(sd == 0)[0])} are constant")
        x = (x - x.mean(axis=0)) / sd
    elif np.ptp(x) == 0:
        raise AnalysisInputError("the series is constant")
    notes = []

    p_steps = float(mean_period) / dt if mean_period is not None else _mean_period(x, 1.0)
    drift = frequency_drift(x, dt)
    width = _prefilter_width(prefilter, p_steps, n)
    if width:
        x = savgol_smooth(x, width)
        n = x.shape[0]
        notes.append(f"prefiltered: Savitzky-Golay, order 2, {width} samples ({width * dt:g} s); "
                     f"the record is {width - 1} samples shorter")
    levels = _denoise_levels(denoise, x, p_steps)
    x_choice = x           # the series the delay and the dimension are chosen on
    if levels is not None:
        x = _denoised(x, levels)
        notes.append("denoised: Schreiber's simple nonlinear noise reduction, noise level "
                     + ", ".join(f"{v:.3g}" for v in levels) + " of the standard deviation"
                     + (" (estimated)" if isinstance(denoise, str) else "")
                     + f", eps = {DENOISE_EPS:g} noise levels, {DENOISE_PASSES} passes")
    theiler = int(math.ceil(p_steps))
    delay_acf = delay_mi = None
    if levels is not None and (delay is None or dim is None):
        # Schreiber's reduction maps neighbourhoods with the same members to the same mean, so
        # 45-50 % of a noisy map record's samples become exact duplicates, which Cao's method
        # drops (as coincident neighbours): on the reduced record it picked m from 2 to 8 and a
        # logistic record at 1 % noise lost its verdict; on the record as given m is 4-5 and every
        # record of the accuracy table's maps keeps its verdict (docs/analysis.md)
        notes.append("the delay and the embedding dimension were chosen on the record before the noise reduction")
    if delay is None:
        cols = [x_choice] if x_choice.ndim == 1 else [x_choice[:, c] for c in range(n_ch)]
        cands = []
        for c in cols:
            a = delay_autocorr(c)
            mi = delay_mutual_information(c)
            cands.append(min(a, mi) if mi is not None else a)
            delay_acf = a if delay_acf is None else min(delay_acf, a)
            delay_mi = mi if delay_mi is None or (mi is not None and mi < delay_mi) else delay_mi
        delay = max(1, min(cands))
    delay = int(delay)
    cao = None
    if dim is None:
        cao = cao_dimension(x_choice, delay, max_dim=max_dim, theiler=theiler, workers=workers)
        dim = cao.dimension
    dim = int(dim)

    m_pts = n - (dim - 1) * delay
    horizon_default = max_steps is None
    if horizon_default:
        max_steps = min(max(30, int(math.ceil(10 * p_steps))), max(1, m_pts // 3))
    max_steps = int(max_steps)
    n_required = (dim - 1) * delay + max_steps + 2 * theiler + 2 + MIN_REFERENCES
    if horizon_default and max_steps < min(30, 2 * theiler):
        n_required = max(n_required, 3 * (min(30, 2 * theiler)) + (dim - 1) * delay)
    if n < n_required:
        raise AnalysisInputError(
            f"series has {n} points; with delay {delay}, dimension {dim}, mean period "
            f"{p_steps:.1f} samples and a horizon of {max_steps} steps the estimator needs at "
            f"least {n_required} points")

    y_emb = delay_embed(x, dim, delay)
    idx, d0 = nearest_neighbours(y_emb, theiler, workers=workers)
    scale = math.sqrt(np.mean(np.sum((y_emb - y_emb.mean(axis=0)) ** 2, axis=1)))
    floor = 1e-10 * scale
    if distance not in ("full", "transverse"):
        raise AnalysisInputError(f"distance must be 'full' or 'transverse', got {distance!r}")
    q = 0
    if distance == "transverse":
        q = int(tangent_half_width) if tangent_half_width is not None else \
            max(1, int(round(p_steps / TANGENT_SAMPLES)))
        if q < 1:
            raise AnalysisInputError(f"tangent_half_width must be >= 1, got {tangent_half_width}")
    j = np.nonzero((idx >= 0) & (d0 > floor) & (np.arange(idx.size) >= q))[0]
    jn = idx[j]
    n_repeat = int(np.sum((idx >= 0) & (d0 <= floor)))
    if n_repeat:
        notes.append(f"{n_repeat} reference points whose nearest neighbour coincides to rounding "
                     "(exact repetition) were left out")
    n_full = int(np.sum(np.maximum(j, jn) + max_steps + q < m_pts))

    curve, counts = divergence_curve(x, dim, delay, j, jn, max_steps, tangent_half_width=q)

    return {"x": x, "dt": dt, "n": n, "n_ch": n_ch, "notes": tuple(notes), "p_steps": p_steps, "width": width,
            "pairs": (j, jn), "horizon_default": horizon_default, "horizon_cap": max(1, m_pts // 3), "extended": None,
            "levels": levels, "theiler": theiler, "delay_acf": delay_acf, "delay_mi": delay_mi, "delay": delay,
            "cao": cao, "dim": dim, "max_steps": max_steps, "max_dim": max_dim, "floor": floor, "scale": scale, "q": q,
            "n_full": n_full, "curve": curve, "counts": counts, "prefilter": prefilter, "denoise": denoise,
            "drift": drift}


def _fitted(prep: dict, *, fit_range, fit_fractions, min_rise, min_r2, jacobian, fit="auto") -> LyapunovResult:
    """The fit of a divergence curve from :func:`_divergence`, and the result."""
    x, dt, n, n_ch, p_steps, width, levels = (prep[k] for k in ("x", "dt", "n", "n_ch", "p_steps", "width", "levels"))
    theiler, delay_acf, delay_mi, delay, cao, dim = (prep[k] for k in ("theiler", "delay_acf", "delay_mi", "delay",
                                                                         "cao", "dim"))
    max_steps, max_dim, floor, q, n_full = (prep[k] for k in ("max_steps", "max_dim", "floor", "q", "n_full"))
    prefilter, denoise = prep["prefilter"], prep["denoise"]
    curve, counts = prep["curve"].copy(), prep["counts"].copy()
    notes = list(prep["notes"])
    times = np.arange(max_steps + 1) * dt

    params = {"fit_fractions": list(fit_fractions), "min_rise": min_rise, "min_r2": min_r2,
              "max_dim": max_dim, "delay_acf": delay_acf, "delay_mi": delay_mi,
              "cao_E1": None if cao is None else cao.E1.tolist(),
              "cao_E2": None if cao is None else cao.E2.tolist(),
              "fit_range_given": None if fit_range is None else list(fit_range),
              "distance_floor": floor, "distance": "transverse" if q else "full",
              "tangent_half_width": q, "smoothing_steps": None,
              "prefilter": prefilter, "prefilter_width": width, "denoise": denoise,
              "noise_level": None if levels is None else [float(v) for v in levels],
              "fit_model": None, "plateau_fraction": None, "record_periods": None,   # None: no curve to fit
              "frequency_drift": prep["drift"]["drift"],
              "mean_frequency_halves": [prep["drift"]["mean_frequency_first_half"],
                                        prep["drift"]["mean_frequency_second_half"]]}
    common = dict(delay=delay, embedding_dimension=dim, mean_period=p_steps * dt,
                  mean_period_steps=p_steps, theiler_window=theiler, n_points=n, n_channels=n_ch,
                  dt=dt, max_steps=max_steps, n_references=n_full, times=times,
                  divergence=curve, pair_counts=counts, parameters=params)

    if n_full < 1 or not np.isfinite(curve[0]):
        notes.append("no usable neighbour pairs (the series repeats itself exactly, i.e. it is "
                     "periodic to rounding): no divergence to measure")
        return LyapunovResult(mle=float("nan"), exponential_divergence=False, divergence_rise=0.0,
                              r2=float("nan"), fit_range=(0.0, 0.0), fit_steps=(0, 0), plateau=float("nan"),
                              saturated=False, notes=tuple(notes), **common)
    if n_full < MIN_REFERENCES:
        notes.append(f"only {n_full} reference pairs span the whole horizon: the curve is noisy")

    f = _fit_curve(curve, p_steps, dt, max_steps, fit_range, fit_fractions, fit)
    ys, plateau, i0, i1, slope, rate, rise, r2, saturated = (f[k] for k in (
        "ys", "plateau", "i0", "i1", "slope", "rate", "rise", "r2", "saturated"))
    params["smoothing_steps"], params["fit_model"] = f["w"], f["model"]
    if f["offset_share"] is not None:
        params["offset_share"] = f["offset_share"]
    notes += f["notes"]
    # the verdict judges the curve up to its plateau: where y(i) has not reached it within the
    # default horizon, the curve is extended (doubling, up to a third of the record) until it has
    # (docs/analysis.md); the exponent stays the fit on the first horizon
    judged, horizon = f, max_steps
    if not saturated and prep["horizon_default"] and fit_range is None and max_steps < prep["horizon_cap"]:
        longest = _extended_curve(prep)
        while not judged["saturated"] and horizon < prep["horizon_cap"]:
            horizon = min(prep["horizon_cap"], 2 * horizon)
            judged = _fit_curve(longest[:horizon + 1], p_steps, dt, horizon, None, fit_fractions, fit)
        params["verdict_curve"] = {"max_steps": horizon, "fit_steps": [judged["i0"], judged["i1"]],
                                   "fit_range": [judged["i0"] * dt, judged["i1"] * dt], "rise": judged["rise"],
                                   "r2": judged["r2"], "fit_model": judged["model"], "plateau": judged["plateau"],
                                   "saturated": judged["saturated"]}
        notes.append(f"y(i) has not reached a plateau within the horizon of {max_steps} steps "
                     f"({max_steps / p_steps:.1f} mean periods): the verdict is judged on the curve extended to "
                     f"{horizon} steps" + (", where it saturates" if judged["saturated"] else
                                            ", a third of the record, where it still has not (a longer record "
                                            "would show more)")
                     + f": rise {judged['rise']:.2f} e-folds, R^2 {judged['r2']:.3f} over "
                     f"{judged['i0'] * dt:.4g}-{judged['i1'] * dt:.4g} s; the exponent is fitted on the first "
                     "horizon, where the separations grow at the exponent (on a phase-coherent attractor they "
                     "grow more slowly once they reach the band's width)")
    elif not saturated and rise >= min_rise:
        notes.append("y(i) has not reached a plateau within the horizon; consider a larger max_steps")
    v_rise, v_r2, v_slope, v_plateau = judged["rise"], judged["r2"], judged["slope"], judged["plateau"]
    plateau_fraction = float(np.exp(v_plateau) / prep["scale"]) if prep["scale"] > 0 else float("nan")
    params["plateau_fraction"] = plateau_fraction
    periods = n / p_steps if p_steps > 0 else float("inf")
    params["record_periods"] = float(periods)
    drift = prep["drift"]
    stationary = drift["drift"] <= MAX_FREQUENCY_DRIFT
    verdict = bool(v_rise >= min_rise and v_r2 >= min_r2 and v_slope > 0 and plateau_fraction >= MIN_PLATEAU_FRACTION
                   and periods >= MIN_RECORD_PERIODS and stationary)
    if not verdict:
        why = []
        if v_rise < min_rise:
            why.append(f"the fitted rise is {v_rise:.2f} e-folds (< {min_rise})")
        if v_r2 < min_r2:
            why.append(f"R^2 = {v_r2:.2f} (< {min_r2}): no linear region")
        if not plateau_fraction >= MIN_PLATEAU_FRACTION:
            why.append(f"the separations stop growing at {plateau_fraction:.1e} of the attractor's size "
                       f"(< {MIN_PLATEAU_FRACTION:g}): the divergence of rounding or solver noise on an orbit "
                       "that repeats, not of a chaotic attractor, whose separations grow to its size")
        if not periods >= MIN_RECORD_PERIODS:
            why.append(f"the record spans {periods:.1f} mean periods (< {MIN_RECORD_PERIODS:g}): its neighbours come "
                       "from a few passes, and a slow drift (correlated noise, a random walk) would separate them "
                       "as divergence does; a longer record is needed for a verdict")
        if not stationary:
            why.append(f"the record is not stationary: its mean frequency moves from "
                       f"{drift['mean_frequency_first_half']:.4g} to {drift['mean_frequency_second_half']:.4g} Hz "
                       f"between its halves, {drift['drift']:.2f} spectral widths (> {MAX_FREQUENCY_DRIFT:g}); a "
                       "drifting frequency (a chirp, a transient, a changing parameter) separates neighbours "
                       "linearly, as divergence would: analyse a stretch where it is steady")
        notes.append("no exponential divergence: " + "; ".join(why))
    mle_jac = float("nan")
    if jacobian:
        step = max(1, int(round(JACOBIAN_STEP_FRACTION * p_steps)))
        mle_jac = local_jacobian_lle(delay_embed(x, dim, delay), theiler, step) / dt
        params["jacobian_step"] = step
    return LyapunovResult(mle=float(rate / dt), exponential_divergence=verdict, divergence_rise=rise,
                          r2=r2, fit_range=(i0 * dt, i1 * dt), fit_steps=(int(i0), int(i1)),
                          plateau=plateau, saturated=saturated, notes=tuple(notes),
                          divergence_smoothed=ys, mle_jacobian=mle_jac, mle_line=float(slope / dt), **common)


def _fit_curve(curve, p_steps, dt, max_steps, fit_range, fit_fractions, fit) -> dict:
    """The fit of one divergence curve y(0..max_steps): the period-averaged curve ``ys``, its
    ``plateau``, the window ``i0``-``i1``, the line's ``slope`` and the model's ``rate`` [per step],
    the model's ``rise`` [e-folds] and ``r2`` across the window, the ``model``, whether the curve
    ``saturated`` within the horizon, and ``notes``."""
    notes, share = [], None
    w = int(round(p_steps)) if p_steps >= MIN_FLOW_SAMPLES else 1
    w = max(1, min(w, max_steps // 3))
    ys = smooth_over_period(curve, w)
    good = np.isfinite(ys)
    tail = ys[(2 * max_steps) // 3:]
    plateau = float(np.nanmedian(tail)) if np.isfinite(tail).any() else float(ys[good][-1])
    if fit_range is not None:
        i0 = max(0, int(round(fit_range[0] / dt)))
        i1 = min(max_steps, int(round(fit_range[1] / dt)))
        if i1 - i0 < 2:
            raise AnalysisInputError(f"fit_range {fit_range} s spans fewer than 3 steps of the curve (dt = {dt})")
    else:
        i0, i1 = _auto_window(ys, plateau, fit_fractions)
        if w > 1 and i1 - i0 < w:          # an oscillation at the mean period needs a whole period
            i1 = min(max_steps, i0 + w)
            i0 = max(0, i1 - w)
    ii = np.arange(i0, i1 + 1)
    ii = ii[np.isfinite(ys[ii])]
    slope, intercept = np.polyfit(ii, ys[ii], 1)
    resid = ys[ii] - (slope * ii + intercept)
    var = ys[ii].var()
    r2 = float(1.0 - resid.var() / var) if var > 0 else 0.0
    rise = float(slope * (i1 - i0))
    # the fit model: a non-growing component bends the curve upward (docstring, offset_fit)
    rate, model = float(slope), "line"
    bends_up = ii.size >= 4 and np.polyfit(ii - ii.mean(), ys[ii], 2)[0] > 0
    if fit == "offset" or (fit == "auto" and w > 1 and bends_up):
        off = offset_fit(ii, ys[ii], slope)
        if off["end_ratio"] >= OFFSET_MIN_END_RATIO or fit == "offset":
            rate, model = off["rate"], "line + offset"
            share = off["share"]
            # the verdict judges the model fitted: its rise across the window and its R^2
            rise = float(off["fitted"][-1] - off["fitted"][0])
            r2 = float(1.0 - (ys[ii] - off["fitted"]).var() / var) if var > 0 else 0.0
            if rate > slope:
                notes.append(f"the divergence curve bends upward in the window (a separation component that "
                             f"does not grow, e.g. along the flow): the exponent is the growth rate of "
                             f"ln(A e^(lambda t) + B), {rate / dt:.4g} 1/s; the straight line's slope is "
                             f"{slope / dt:.4g} 1/s")
        else:
            notes.append(f"the divergence curve bends upward in the window, but a growing part would not "
                         f"outweigh the non-growing one by the window's end (ratio {off['end_ratio']:.2g}): "
                         "no growth to fit, the straight line is kept")
    tail_slope = np.polyfit(np.arange(tail.size)[np.isfinite(tail)], tail[np.isfinite(tail)], 1)[0] \
        if np.isfinite(tail).sum() >= 2 else np.nan
    saturated = bool(np.isfinite(tail_slope) and abs(tail_slope) * tail.size < 0.25 * max(abs(rise), 1e-12) + 0.1)
    return {"ys": ys, "plateau": plateau, "i0": int(i0), "i1": int(i1), "slope": float(slope), "rate": rate,
            "rise": rise, "r2": r2, "model": model, "saturated": saturated, "w": w, "offset_share": share,
            "notes": notes}


def _extended_curve(prep: dict) -> np.ndarray:
    """The divergence curve of ``prep``'s pairs to its longest horizon, a third of the record
    (computed once and kept in ``prep``). Its first K + 1 values are the curve to K steps, to the
    bit: y(i) averages the pairs still inside the data at step i, whatever the horizon."""
    if prep["extended"] is None:
        j, jn = prep["pairs"]
        prep["extended"] = divergence_curve(prep["x"], prep["dim"], prep["delay"], j, jn, prep["horizon_cap"],
                                            tangent_half_width=prep["q"])[0]
    return prep["extended"]


def offset_fit(i: np.ndarray, y: np.ndarray, slope: float) -> dict:
    """The model y(i) = ln(A e^(lambda i) + B), A > 0, B >= 0, fitted by least squares to the
    window's curve (``i`` steps, ``y`` the mean log distance): ``rate`` lambda [per step],
    ``share`` the non-growing part's share B / (A e^(lambda i0) + B) at the window's start,
    ``end_ratio`` the growing part over the non-growing one at the window's end,
    A e^(lambda i1) / B (the curve shows growth only where it is large; on a flat curve that bends
    up by rounding the fit puts almost everything in B and the ratio is tiny), and ``fitted``
    the model's curve at ``i``.

    The model is the mean log separation of pairs whose separation has a part growing at lambda
    and a part that does not grow (along a flow); B = 0 is the straight line of slope ``slope``
    (the start of one search). ln(A e^(lambda i) + B) is convex in i, so a fit with B > 0 only
    raises the rate above the line's: lambda >= ``slope`` up to the optimiser's tolerance."""
    from scipy.optimize import least_squares
    i = np.asarray(i, float) - float(i[0])
    y0 = float(y[0])
    y = np.asarray(y, float) - y0
    slope = max(float(slope), 1e-12)

    def resid(p):          # p = (ln A, lambda, ln B)
        return np.logaddexp(p[0] + p[1] * i, p[2]) - y
    best = None
    for b0 in (-30.0, -5.0, -1.0, 0.0, 0.5):
        a0 = 0.0 if b0 < -4 else math.log(max(1.0 - math.exp(min(b0, -1e-3)), 1e-3))
        r = least_squares(resid, [a0, slope, b0], bounds=([-np.inf, 0.0, -60.0], [np.inf, np.inf, np.inf]))
        if best is None or r.cost < best.cost:
            best = r
    ln_a, lam, ln_b = best.x
    share = float(1.0 / (1.0 + math.exp(ln_a - ln_b))) if ln_a - ln_b < 700 else 0.0
    end = ln_a + lam * i[-1] - ln_b
    return {"rate": float(max(lam, slope)), "share": share, "end_ratio": math.exp(min(end, 700.0)),
            "fitted": y0 + np.logaddexp(ln_a + lam * i, ln_b)}


def local_jacobian_lle(y_emb: np.ndarray, theiler: int, step: int, *, neighbours: int | None = None,
                       rcond: float = JACOBIAN_RCOND) -> float:
    """Largest Lyapunov exponent [per sample] from local linear maps of the delay vectors
    (Sano & Sawada 1985, Phys. Rev. Lett. 55, 1082; Eckmann, Kamphorst, Ruelle & Ciliberto
    1986, Phys. Rev. A 34, 4971).

    Every ``step`` samples along the record, the map of the separations from the reference
    point to its ``neighbours`` nearest admissible neighbours (|j - j'| > ``theiler``), ``step``
    samples later, is fitted by least squares, ``dY(+step) = dY J``; a tangent vector is carried
    through the product of these maps and renormalised each time, and the exponent is the mean
    log stretch per sample. Directions in which the neighbours spread by less than ``rcond`` of
    the widest (the singular values of the separations) are not resolved by the neighbourhood
    and are left out of the fit (minimum-norm least squares): in an over-embedded space they
    would give spurious exponents. Unlike Rosenstein's curve it needs no separation to stay
    small for several e-folds: each map covers ``step`` samples only."""
    n = y_emb.shape[0] - step
    k = int(neighbours) if neighbours is not None else JACOBIAN_NEIGHBOURS * y_emb.shape[1]
    refs = np.arange(0, n, step)
    if n <= k + 2 * theiler + 1 or refs.size < 10:
        raise AnalysisInputError(f"series too short for local linear maps: {n} delay vectors, "
                                 f"{k} neighbours, temporal exclusion {theiler}")
    tree = cKDTree(y_emb[:n])
    q = min(n, k + 2 * theiler + 1)
    _, idx = tree.query(y_emb[refs], k=q)
    ok = np.abs(idx - refs[:, None]) > theiler
    order = np.argsort(~ok, axis=1, kind="stable")[:, :k]
    nb = np.take_along_axis(idx, order, axis=1)
    v = np.full(y_emb.shape[1], 1.0 / math.sqrt(y_emb.shape[1]))
    total = 0.0
    for r, j in enumerate(refs):
        jac = np.linalg.lstsq(y_emb[nb[r]] - y_emb[j], y_emb[nb[r] + step] - y_emb[j + step], rcond=rcond)[0]
        w = v @ jac
        norm = float(np.linalg.norm(w))
        if not norm > 0:
            return float("nan")
        total += math.log(norm)
        v = w / norm
    return total / (refs.size * step)


def _prefilter_width(prefilter, p_steps: float, n: int) -> int:
    """The Savitzky-Golay width [samples] that ``prefilter`` asks for (0: no filter)."""
    if prefilter is None or prefilter is False:
        return 0
    if isinstance(prefilter, str):
        if prefilter != "auto":
            raise AnalysisInputError(f"prefilter must be None, 'auto' or an odd width >= 3 [samples], got {prefilter!r}")
        if not p_steps >= PREFILTER_MIN_SAMPLES:
            return 0
        return max(3, int(round(p_steps / PREFILTER_FRACTION)) | 1)
    if isinstance(prefilter, bool) or not isinstance(prefilter, (int, np.integer)) or prefilter < 3 or prefilter % 2 == 0:
        raise AnalysisInputError(f"prefilter must be None, 'auto' or an odd width >= 3 [samples], got {prefilter!r}")
    if prefilter >= n // 4:
        raise AnalysisInputError(f"prefilter width {prefilter} is too wide for a series of {n} points")
    return int(prefilter)


def _denoise_levels(denoise, x: np.ndarray, p_steps: float):
    """The noise levels (fractions of each channel's standard deviation) that ``denoise`` asks
    for, one per channel, or None (no noise reduction)."""
    if denoise is None or denoise is False:
        return None
    cols = [x] if x.ndim == 1 else [x[:, c] for c in range(x.shape[1])]
    if isinstance(denoise, str):
        if denoise != "auto":
            raise AnalysisInputError(f"denoise must be None, 'auto' or a noise level (a fraction of the "
                                     f"standard deviation, 0 < level < 1), got {denoise!r}")
        if not p_steps < PREFILTER_MIN_SAMPLES:
            return None
        return [noise_level(c) / c.std() for c in cols]
    if isinstance(denoise, bool) or not isinstance(denoise, (int, float, np.integer, np.floating)) \
            or not 0 < denoise < 1:
        raise AnalysisInputError(f"denoise must be None, 'auto' or a noise level (a fraction of the "
                                 f"standard deviation, 0 < level < 1), got {denoise!r}")
    return [float(denoise)] * len(cols)


def _denoised(x: np.ndarray, levels) -> np.ndarray:
    """Every channel through Schreiber's simple noise reduction at its noise level."""
    cols = [x] if x.ndim == 1 else [x[:, c] for c in range(x.shape[1])]
    out = [simple_noise_reduction(c, DENOISE_EPS * lv * c.std(), k=DENOISE_HALF_WIDTH, passes=DENOISE_PASSES)
           for c, lv in zip(cols, levels)]
    return out[0] if x.ndim == 1 else np.stack(out, axis=1)


def savgol_smooth(x: np.ndarray, width: int, order: int = 2) -> np.ndarray:
    """Centred Savitzky-Golay smoothing (least-squares polynomial of ``order`` over ``width``
    samples, its value at the centre) along axis 0, 'valid' part only: N - width + 1 samples.

    It is a FIR filter with fixed coefficients; it passes polynomials up to ``order`` unchanged."""
    h = width // 2
    t = np.arange(-h, h + 1, dtype=float)
    coef = np.linalg.pinv(np.vander(t, order + 1, increasing=True))[0]
    x2 = x[:, None] if x.ndim == 1 else x
    out = np.stack([np.convolve(x2[:, c], coef[::-1], mode="valid") for c in range(x2.shape[1])], axis=1)
    return out[:, 0] if x.ndim == 1 else out


def divergence_curve(x: np.ndarray, dim: int, delay: int, j: np.ndarray, jn: np.ndarray,
                     max_steps: int, tangent_half_width: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Mean log distance y(i) of the pairs (j, jn) of delay vectors, i = 0..max_steps.

    Works on the scalar differences e_s(j) = x[j+s] - x[jn+s] (all channels), keeping a rolling
    buffer of the last (m-1) tau + 1 of their squares, so that each step costs O(pairs) and the
    memory is O(pairs * m * tau) at most; the delay vectors are never gathered. Pairs are sorted
    by how long they stay inside the data, so the valid pairs at step i are a prefix.

    With ``tangent_half_width = q > 0`` the distance is the part of the separation transverse
    to the reference trajectory: the component along the local flow direction
    t = Y(j+i+q) - Y(j+i-q) is removed, d^2 = |e|^2 - (e.t)^2 / |t|^2. Along the flow a sampled
    flow has a zero exponent, so that component grows slowly (phase drift) and bends y(i) below
    the exponential; the caller keeps j >= q and shortens the lives by q. The scalar products
    are rolling sums over the same offsets, so the cost stays O(pairs) per step."""
    x2 = x[:, None] if x.ndim == 1 else x
    q = int(tangent_half_width)
    m_pts = x2.shape[0] - (dim - 1) * delay
    life = m_pts - 1 - q - np.maximum(j, jn)          # last valid step of each pair
    order = np.argsort(-life, kind="stable")
    j, jn, life = j[order], jn[order], life[order]
    n_valid = np.searchsorted(-life, -np.arange(max_steps + 1), side="right")
    buf: dict[int, tuple] = {}

    x1 = x2[:, 0] if x2.shape[1] == 1 and not q else None

    def terms(s, n):   # at offset s, first n pairs: (|e|^2, e.t, |t|^2) summed over channels
        if x1 is not None:         # one channel: e*e is the one-term sum, to the bit, without einsum
            e1 = x1[j[:n] + s] - x1[jn[:n] + s]
            return (e1 * e1,)
        e = x2[j[:n] + s] - x2[jn[:n] + s]
        ee = np.einsum("ij,ij->i", e, e)
        if not q:
            return (ee,)
        t = x2[j[:n] + s + q] - x2[j[:n] + s - q]
        return ee, np.einsum("ij,ij->i", e, t), np.einsum("ij,ij->i", t, t)

    curve = np.full(max_steps + 1, np.nan)
    counts = np.zeros(max_steps + 1, dtype=np.int64)
    if not q:
        # the full distance: the same sums in the same order as below, with fewer passes over the
        # pairs (the first term copied rather than added to zeros, the logs into one buffer);
        # d^2 >= 0, so "nonzero" is "positive"
        logs = np.empty(int(n_valid[0]) if n_valid.size else 0)
        for i in range(max_steps + 1):
            n = int(n_valid[i])
            if n == 0:
                break
            d2 = None
            for k in range(dim):
                s = i + k * delay
                if s not in buf:
                    buf[s] = terms(s, n)
                if d2 is None:
                    d2 = buf[s][0][:n].copy()
                else:
                    d2 += buf[s][0][:n]
            buf.pop(i, None)
            npos = int(np.count_nonzero(d2))
            counts[i] = npos
            if npos:
                curve[i] = 0.5 * (np.log(d2, out=logs[:n]).mean() if npos == n else np.log(d2[d2 > 0]).mean())
        return curve, counts
    for i in range(max_steps + 1):
        n = int(n_valid[i])
        if n == 0:
            break
        acc = [np.zeros(n) for _ in range(3 if q else 1)]
        for k in range(dim):
            s = i + k * delay
            if s not in buf:
                buf[s] = terms(s, n)
            for a, b in zip(acc, buf[s]):
                a += b[:n]
        buf.pop(i, None)
        d2 = acc[0]
        if q:
            tt = acc[2]
            d2 = d2 - np.divide(acc[1] ** 2, tt, out=np.zeros(n), where=tt > 0)
            d2[d2 < 1e-14 * acc[0]] = 0.0     # rounding: the separation lies along the flow
        pos = d2 > 0
        npos = int(pos.sum())
        counts[i] = npos
        if npos:
            curve[i] = 0.5 * (np.log(d2).mean() if npos == n else np.log(d2[pos]).mean())
    return curve, counts


def smooth_over_period(curve: np.ndarray, w: int) -> np.ndarray:
    """Centred moving average of y(i) over ``w`` samples (one mean period), the window shrinking
    symmetrically at both ends so that y(0) stays y(0) and a straight line stays the same line.

    On spiral-type attractors y(i) oscillates at the mean period around its trend; averaging
    over one period removes the oscillation (exactly for a sinusoid at that period) and keeps
    the slope, so the window and the fitted slope no longer depend on the oscillation's phase."""
    if w < 2:
        return curve.copy()
    y = np.asarray(curve, dtype=float)
    ok = np.isfinite(y)
    n = int(np.argmin(ok)) if not ok.all() else y.size        # the finite prefix
    out = np.full(y.size, np.nan)
    c = np.concatenate([[0.0], np.cumsum(y[:n])])
    i = np.arange(n)
    k = np.minimum(np.minimum(i, n - 1 - i), w // 2)
    out[:n] = (c[i + k + 1] - c[i - k]) / (2 * k + 1)
    return out


def _auto_window(curve: np.ndarray, plateau: float, fractions) -> tuple[int, int]:
    """Window [i0, i1] where y(i) first reaches y0 + f0 R and then y0 + f1 R (R = plateau - y0).

    With no rise (R <= 0) the whole curve is used."""
    y0 = curve[0]
    rise = plateau - y0
    k = curve.size - 1
    if not rise > 0:
        return 0, k
    above0 = np.nonzero(curve >= y0 + fractions[0] * rise)[0]
    i0 = int(above0[0]) if above0.size else 0
    above1 = np.nonzero(curve[i0:] >= y0 + fractions[1] * rise)[0]
    i1 = i0 + int(above1[0]) if above1.size else k
    if i1 - i0 < 2:
        i0 = max(0, min(i0, k - 2))
        i1 = min(k, i0 + 2)
    return i0, i1


def combined_direction(ds, channels=("x", "y", "rz")) -> np.ndarray:
    """The (N, channels) array that :func:`lyapunov_rosenstein` embeds as the "combined direction".

    Each channel is standardised by the estimator, so units (m, rad) do not matter."""
    return as_array(ds, list(channels))
