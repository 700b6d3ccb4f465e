"""Rosenstein's estimator: known answers at Rosenstein's data lengths, the verdict on regular
signals, the multichannel embedding, neighbour search exactness and memory, clear errors."""

import math
import tracemalloc

import numpy as np
import pytest
import xarray as xr

from flexchaos.analysis import testsystems as ts
from flexchaos.analysis.embedding import delay_embed, nearest_neighbours
from flexchaos.analysis.rosenstein import lyapunov_rosenstein
from flexchaos.errors import InputError


def test_logistic_map_ln2_within_10_percent():
    r = lyapunov_rosenstein(ts.logistic_series(500, x0=0.2345), 1.0)
    assert r.exponential_divergence
    assert abs(r.mle / math.log(2) - 1) < 0.10
    assert r.delay == 1 and r.n_points == 500


def test_henon_map_within_10_percent():
    r = lyapunov_rosenstein(ts.henon_series(500), 1.0)
    assert r.exponential_divergence
    assert abs(r.mle / ts.HENON_LLE - 1) < 0.10
    assert r.embedding_dimension == 2


def test_lorenz_within_15_percent_mean_of_realisations(series):
    """Five shipped records of Rosenstein's length (N = 5000, dt = 0.01; the same bytes on every
    machine). One record scatters by ~12 % (docs/analysis.md), so the accuracy goal is tested
    on the mean of the five."""
    est = [lyapunov_rosenstein(series(f"lorenz_x_{s}"), 0.01) for s in range(5)]
    assert all(r.exponential_divergence for r in est)
    mean = np.mean([r.mle for r in est])
    assert abs(mean / ts.FLOWS["lorenz"].reference - 1) < 0.15


def test_lorenz_three_channel_combined_embedding(series):
    """On the shipped record (a single realisation of a chaotic flow is not reproducible across
    machines when integrated by an adaptive solver; this one is fixed data)."""
    xyz = series("lorenz_xyz")
    r = lyapunov_rosenstein(xyz, 0.01)
    assert r.n_channels == 3
    assert r.exponential_divergence
    assert abs(r.mle / ts.FLOWS["lorenz"].reference - 1) < 0.15


@pytest.mark.parametrize("name", [
    "sprott_jerk",
    pytest.param("rossler_hyper", marks=pytest.mark.xfail(strict=True, reason=(
        "a known bias, measured: the mean of the five records is 0.0937, 16 % below the QR "
        "reference 0.1117 +- 0.0016 (the literature's 0.112). The earlier reference, 0.1050, was "
        "one trajectory counted as eight batches, and this case passed against it. Strict, so "
        "that an estimator that reaches 15 % turns this red and the mark is removed."))),
])
def test_spiral_and_hyperchaotic_flows_within_15_percent_mean_of_records(series, name):
    """A spiral-type flow (Sprott's jerk flow) and a hyperchaotic one (Rössler 1979), x observed,
    N = 5000 at dt = 0.1: the mean of five shipped records within 15 % of the QR exponent from
    the equations. One record scatters by 15 % (Sprott) and 5 % (hyperchaotic) standard
    deviation, so a single record would pass or fail by luck. These five records overlap (their
    starts are 37 time units apart, their length 500), so they scatter less than independent
    records do: on disjoint stretches one record scatters by about 12 % on both flows
    (benchmarks/accuracy_lyapunov.py).
    (Rössler's own spiral was biased low at this length with Rosenstein's straight line: the
    classic one by 11 % on the benchmark's disjoint records; the default fit model raises it to
    +15 % there, with a scatter of 25 % per record: docs/analysis.md.)"""
    recs = [series(f"{name}_x")] + [series(f"{name}_x_{s}") for s in range(1, 5)]
    est = [lyapunov_rosenstein(x, 0.1) for x in recs]
    assert all(r.exponential_divergence for r in est)
    assert all(r.parameters["smoothing_steps"] > 1 for r in est)
    assert abs(np.mean([r.mle for r in est]) / ts.FLOWS[name].reference - 1) < 0.15


def _saturating_line(slope, period, amplitude, phase, n=700):
    i = np.arange(n)
    lin = -2.5 + slope * i
    return -np.logaddexp(-4 * lin, -4 * 1.5) / 4 + amplitude * np.sin(2 * np.pi * i / period + phase)


@pytest.mark.parametrize("phase", [0.0, 1.5, 3.0, 4.5])
def test_window_is_robust_to_an_oscillation_at_the_mean_period(phase):
    """A divergence curve that rises linearly, oscillates by half an e-fold at the mean period
    (as on spiral attractors) and saturates: averaged over one period, the window and the fitted
    slope do not depend on the oscillation (the raw 20-70 % window was off by 4-10 %)."""
    from flexchaos.analysis.rosenstein import _auto_window, smooth_over_period
    slope, period = 0.007, 60
    y = _saturating_line(slope, period, 0.5, phase)
    ys = smooth_over_period(y, period)
    i0, i1 = _auto_window(ys, float(np.median(ys[466:])), (0.2, 0.7))
    fitted = np.polyfit(np.arange(i0, i1 + 1), ys[i0:i1 + 1], 1)[0]
    assert abs(fitted / slope - 1) < 0.01
    assert i1 - i0 >= period
    # the smoothing keeps the ends and a straight line exactly
    line = 0.3 * np.arange(50.0)
    np.testing.assert_allclose(smooth_over_period(line, 9), line, atol=1e-12)


N, DT = 5000, 0.01
REGULAR = ts.regular_controls(N, DT)


@pytest.mark.parametrize("name", list(REGULAR))
def test_regular_signals_are_not_divergent(name):
    r = lyapunov_rosenstein(REGULAR[name], DT)
    assert r.exponential_divergence is False, (name, r.mle, r.divergence_rise, r.r2)
    assert r.divergence_rise < 1.0 or r.r2 < 0.9
    assert any("no exponential divergence" in n or "no usable" in n for n in r.notes)
    # the fit's parameters are there on every path, None where there was no curve to fit
    assert "fit_model" in r.parameters and "plateau_fraction" in r.parameters
    if np.isnan(r.mle):
        assert r.parameters["fit_model"] is None and r.parameters["plateau_fraction"] is None


@pytest.mark.parametrize("f1", [1.1, 1.3, 2.0, 5.0])
def test_a_chirp_is_not_divergent_it_is_not_stationary(f1):
    """A sine swept from 1 Hz to f1 over the record (5000 samples, dt = 0.01 s) is deterministic
    and regular, but its neighbours come from times of slightly different frequency and separate
    linearly: y(i) rose by 1.5 e-folds with R^2 0.96 on every one of these sweeps, and all four
    were "divergent" until the stationarity rule. Its halves' mean frequencies are 2.0-6.7
    spectral widths apart (the chaotic records of the accuracy benchmark: at most 0.29)."""
    t = np.arange(5000) * DT
    x = np.sin(2 * np.pi * (t + (f1 - 1.0) / (2 * t[-1]) * t ** 2))
    r = lyapunov_rosenstein(x, DT)
    assert r.divergence_rise > 1.0 and r.r2 > 0.9          # the curve alone would say divergent
    assert r.exponential_divergence is False
    assert r.parameters["frequency_drift"] > 1.5
    lo, hi = r.parameters["mean_frequency_halves"]
    assert 1.0 < lo < hi < f1
    assert any("not stationary" in n for n in r.notes)


@pytest.mark.xfail(strict=True, reason="a known gap, measured: a sine swept by 3 % over the record drifts by "
                   "0.64 spectral widths, inside the stationarity rule's one width, and its linear separation "
                   "rises by 1.48 e-folds with R^2 0.97: 'divergent' (docs/analysis.md, the divergence verdict). "
                   "Strict, so that a rule that catches it turns this red and the mark is removed.")
def test_a_sweep_of_3_percent_is_not_divergent():
    t = np.arange(5000) * DT
    r = lyapunov_rosenstein(np.sin(2 * np.pi * (t + 0.03 / (2 * t[-1]) * t ** 2)), DT)
    assert r.exponential_divergence is False


def test_frequency_drift_of_stationary_records_is_small(series):
    """The shipped chaotic records (Lorenz, the spirals, the hyperchaotic flow) and the regular
    controls but the damped driven oscillator, whose first half holds its transient (5.5 widths),
    drift by well under the rule's one spectral width (measured at most 0.29 on the benchmark)."""
    from flexchaos.analysis.spectrum import frequency_drift
    for name in ("lorenz_x_0", "lorenz_x_1", "rossler_classic_x", "sprott_jerk_x", "rossler_hyper_x"):
        assert frequency_drift(series(name), 0.01)["drift"] < 0.5, name
    for name, x in REGULAR.items():
        d = frequency_drift(x, DT)["drift"]
        assert (d > 3.0) if name == "damped driven linear oscillator" else (d < 0.1), (name, d)
    half = np.r_[np.zeros(1000), np.sin(np.arange(1000) * 0.3)]
    assert frequency_drift(half)["drift"] == float("inf")      # a half with no power


def test_cao_on_few_distinct_values_is_refused_or_skips_the_undefined_dimension():
    """A two-level signal (a square wave) has no pair of distinct neighbouring delay vectors: Cao's
    E(d) was a mean of nothing (NaN, a RuntimeWarning) and the dimension came from NaN ratios; it is
    refused with what to do. An 8-bit sine has no distinct neighbours in one dimension only: that
    E(1) is skipped and the estimate runs, "not divergent", without a warning."""
    import warnings
    from flexchaos.analysis.embedding import cao_dimension
    t = np.arange(5000) * DT
    with pytest.raises(InputError, match="repeats a few values exactly"):
        lyapunov_rosenstein(np.sign(np.sin(2 * np.pi * 1.3 * t) + 1e-9), DT)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        quantised = np.round(np.sin(2 * np.pi * 1.013 * t) * 127) / 127
        cao = cao_dimension(quantised, 19, theiler=99)
        assert np.isnan(cao.E1[0]) and np.isfinite(cao.E1[1:]).all()
        r = lyapunov_rosenstein(quantised, DT)
        assert r.exponential_divergence is False
    with pytest.raises(InputError, match="no delay vector .* has a neighbour outside the temporal exclusion"):
        lyapunov_rosenstein(np.sin(2 * np.pi * t / 50.0), DT)      # one period in the record


def test_regular_signal_can_still_have_positive_slope():
    """The paper's number alone would mislead: a positive slope, but no divergence."""
    r = lyapunov_rosenstein(REGULAR["damped driven linear oscillator"], DT)
    assert r.mle > 0.1 and not r.exponential_divergence


def test_result_is_complete_and_json_serialisable():
    import json
    r = lyapunov_rosenstein(ts.henon_series(500), 1.0)
    d = json.loads(json.dumps(r.to_dict()))
    for key in ("mle", "exponential_divergence", "delay", "embedding_dimension", "mean_period",
                "fit_range", "r2", "divergence_rise", "n_points", "times", "divergence", "parameters"):
        assert key in d
    assert len(d["times"]) == len(d["divergence"]) == r.max_steps + 1
    i0, i1 = r.fit_steps
    assert d["fit_range"] == pytest.approx([i0 * 1.0, i1 * 1.0])


def test_exponent_is_per_second():
    x = ts.henon_series(500)
    a = lyapunov_rosenstein(x, 1.0, delay=1, dim=2)
    b = lyapunov_rosenstein(x, 0.5, delay=1, dim=2)
    assert b.mle == pytest.approx(2 * a.mle)
    assert b.mean_period == pytest.approx(0.5 * a.mean_period)


def test_dataset_input_and_channels(series):
    x = series("lorenz_xyz")[:3000]
    t = np.arange(3000) * 0.01
    ds = xr.Dataset({c: ("time", x[:, k]) for k, c in enumerate(("x", "y", "rz"))}, coords={"time": t})
    r1 = lyapunov_rosenstein(ds, channels="x")
    r2 = lyapunov_rosenstein(x[:, 0], 0.01)
    assert r1.mle == r2.mle and r1.dt == pytest.approx(0.01)
    r3 = lyapunov_rosenstein(ds, channels=["x", "y", "rz"])
    assert r3.n_channels == 3
    with pytest.raises(InputError, match="available"):
        lyapunov_rosenstein(ds, channels="q")


def test_user_fit_range_and_overrides():
    r = lyapunov_rosenstein(ts.logistic_series(500, x0=0.31), 1.0, delay=1, dim=2, fit_range=(0, 5))
    assert r.fit_steps == (0, 5)
    assert r.delay == 1 and r.embedding_dimension == 2


def test_neighbour_search_is_exact_against_brute_force():
    rng = np.random.default_rng(3)
    x = np.cumsum(rng.standard_normal(400))    # strongly correlated: many temporal neighbours
    y = delay_embed(x, 3, 2)
    w = 25
    idx, dist = nearest_neighbours(y, w, k0=2)
    d = np.linalg.norm(y[:, None] - y[None], axis=2)
    j = np.arange(len(y))
    d[np.abs(j[:, None] - j[None]) <= w] = np.inf
    assert np.all(np.abs(idx - j) > w)
    np.testing.assert_allclose(dist, d.min(axis=1))


def test_memory_is_linear_not_quadratic(series):
    x = series("lorenz_x_20000")
    tracemalloc.start()
    lyapunov_rosenstein(x, 0.01)
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    assert peak < 100e6   # an N x N float matrix would be 3.2 GB


def test_too_short_series_says_how_many_points_are_needed(series):
    with pytest.raises(InputError, match=r"needs at least \d+ points"):
        lyapunov_rosenstein(series("lorenz_x_0")[:200], 0.01, delay=17, dim=3, max_steps=100)


def test_nan_is_reported_with_position():
    x = ts.henon_series(500)
    x[123] = np.nan
    with pytest.raises(InputError, match="index 123"):
        lyapunov_rosenstein(x, 1.0)
    with pytest.raises(ValueError):          # also a ValueError for library users
        lyapunov_rosenstein(x, 1.0)


def test_what_is_not_a_real_series_of_workable_size_is_refused_by_every_estimator():
    """Complex values were cast to their real part (numpy's ComplexWarning only), text raised
    numpy's own ValueError, and values of 1e200 or a range of 1e-300 were called "constant" (their
    squares overflow or underflow). The same check applies to every estimator (one as_array)."""
    from flexchaos.analysis.noise import noise_level
    from flexchaos.analysis.zero_one import zero_one_test
    x = ts.henon_series(600)
    cases = [(x + 0.5j, "complex numbers"), (np.array(["1.0"] * 600), "values of type <U3"),
             (x * 1e200, "values reach"), (x * 1e-300, "values span only")]
    for fn in (lambda v: lyapunov_rosenstein(v, 1.0), zero_one_test, noise_level):
        for bad, message in cases:
            with pytest.raises(InputError, match=message):
                fn(bad)
    # a legitimately scaled series is the same series: the exponent does not depend on the scale
    a, b = lyapunov_rosenstein(x, 1.0), lyapunov_rosenstein(x * 1e100, 1.0)
    assert b.mle == pytest.approx(a.mle, rel=1e-9) and b.exponential_divergence == a.exponential_divergence


def test_savgol_prefilter_passes_quadratics_and_keeps_the_valid_part():
    from flexchaos.analysis.rosenstein import savgol_smooth
    t = np.arange(60.0)
    q = 3 + 2 * t - 0.1 * t ** 2
    out = savgol_smooth(q, 7)
    assert out.shape == (54,)
    np.testing.assert_allclose(out, q[3:-3], atol=1e-9)
    two = savgol_smooth(np.stack([q, -q], axis=1), 5)
    np.testing.assert_allclose(two[:, 1], -two[:, 0])


@pytest.mark.parametrize("name, dt, ref", [("lorenz_x", 0.01, "lorenz"), ("sprott_jerk_x", 0.1, "sprott_jerk"),
                                           ("rossler_hyper_x", 0.1, "rossler_hyper")])
def test_prefilter_narrows_the_noise_bias_mean_of_records(series, name, dt, ref):
    """5 % observational noise on the five shipped records (noise from fixed generators, so the
    inputs are the same on every machine). With Rosenstein's straight line (``fit="line"``) the
    mean is 17 / 36 / 24 % low without the filter (Lorenz / Sprott / hyperchaotic) and 5 / 23 /
    19 % low with ``prefilter="auto"``, inside the 25 % target (one record scatters by 4-8 %, so
    the mean of five by about 2-4 %: Sprott's margin is about one standard deviation of the mean,
    which is why these are fixed data). With the default fit (the offset model on Sprott's
    upward-bending curve; the line on the other two) Sprott's mean is 18 % low without the
    filter and 21 % with it (measured 2026-12-17): the filter no longer helps there, and the
    default with the filter stays inside 25 % on all three. A FIR filter leaves the exponents
    unchanged: on the clean records the estimate moves by at most 2 %."""
    keys = [f"{name}_{s}" for s in range(5)] if name == "lorenz_x" else \
        [name] + [f"{name}_{s}" for s in range(1, 5)]
    reference = ts.FLOWS[ref].reference
    raw, filt, default = [], [], []
    for i, k in enumerate(keys):
        x = series(k)
        rng = np.random.default_rng(100 + i)
        xx = x + 0.05 * x.std() * rng.standard_normal(x.size)
        raw.append(lyapunov_rosenstein(xx, dt, fit="line").mle)
        r = lyapunov_rosenstein(xx, dt, prefilter="auto", fit="line")
        assert r.exponential_divergence
        assert r.parameters["prefilter_width"] >= 3 and r.n_points == x.size - r.parameters["prefilter_width"] + 1
        filt.append(r.mle)
        r = lyapunov_rosenstein(xx, dt, prefilter="auto")
        assert r.exponential_divergence
        default.append(r.mle)
    err_raw, err_filt = np.mean(raw) / reference - 1, np.mean(filt) / reference - 1
    assert abs(err_filt) < 0.25
    assert abs(err_filt) < abs(err_raw) - 0.05
    assert abs(np.mean(default) / reference - 1) < 0.25
    clean = series(keys[0])
    a, b = lyapunov_rosenstein(clean, dt).mle, lyapunov_rosenstein(clean, dt, prefilter="auto").mle
    assert abs(b / a - 1) < 0.03


@pytest.mark.parametrize("name", list(REGULAR))
def test_regular_signals_stay_regular_with_the_prefilter(name):
    r = lyapunov_rosenstein(REGULAR[name], DT, prefilter="auto")
    assert r.exponential_divergence is False, (name, r.mle, r.divergence_rise, r.r2)


def test_prefilter_is_off_on_maps_and_bad_values_are_refused():
    from flexchaos.analysis._util import AnalysisInputError
    r = lyapunov_rosenstein(ts.henon_series(500), 1.0, prefilter="auto")
    assert r.parameters["prefilter_width"] == 0
    for bad in (4, 1, "yes", 2.5, True, 400):
        with pytest.raises(AnalysisInputError, match="prefilter"):
            lyapunov_rosenstein(ts.henon_series(500), 1.0, prefilter=bad)


def _noisy_map_records(name, level):
    """The accuracy benchmark's five records of a map (pure-Python iterations, the same bytes on
    every machine) with Gaussian observational noise from a fixed generator."""
    rng = np.random.default_rng(1000 + int(level * 1000))
    out = []
    for s in range(5):
        x = ts.logistic_series(500, x0=0.1013 + 0.0371 * s) if name == "logistic" else \
            ts.henon_series(500, x0=(0.1 + 0.02 * s, 0.1))
        out.append((x, x + level * x.std() * rng.standard_normal(x.size)))
    return out


@pytest.mark.parametrize("name, reference", [("logistic", math.log(2)), ("henon", ts.HENON_LLE)])
def test_noise_level_estimate_of_the_maps(name, reference):
    """The noise level read off the local linear interpolation error: 0.0 / 0.97 / 4.8 % of the
    standard deviation on the logistic map, 0.01 / 1.0 / 4.9 % on Hénon's, for 0 / 1 / 5 % noise
    (means of the five records; one record scatters by about 5 % of the level)."""
    from flexchaos.analysis.noise import noise_level
    for level in (0.01, 0.05):
        est = [noise_level(xn) / (level * x.std()) for x, xn in _noisy_map_records(name, level)]
        assert abs(np.mean(est) - 1) < 0.15, (level, est)
    for x, _ in _noisy_map_records(name, 0.0):
        assert noise_level(x) < 0.002 * x.std()


@pytest.mark.parametrize("name, reference", [("logistic", math.log(2)), ("henon", ts.HENON_LLE)])
def test_denoise_brings_5_percent_noise_on_the_maps_inside_25_percent(name, reference):
    """5 % noise on the benchmark's five records of each map: the mean is 36 % (logistic) and
    31 % (Hénon) low without noise reduction, 14 % and 5 % low with ``denoise="auto"``.
    One record scatters by 8 % (logistic) and 7 % (Hénon) with it, so the mean of five by about
    4 % and 3 % (22 % and 11 % for one record until 2026-12-17, when the dimension was still
    chosen on the reduced record); these are fixed data. On the clean records the estimate moves
    by less than 1 %."""
    recs = _noisy_map_records(name, 0.05)
    raw = [lyapunov_rosenstein(xn, 1.0).mle for _, xn in recs]
    den = [lyapunov_rosenstein(xn, 1.0, denoise="auto") for _, xn in recs]
    assert all(r.exponential_divergence for r in den)
    assert all(0.03 < r.parameters["noise_level"][0] < 0.07 for r in den)
    err_raw, err_den = np.mean(raw) / reference - 1, np.mean([r.mle for r in den]) / reference - 1
    assert abs(err_den) < 0.25
    assert abs(err_den) < abs(err_raw) - 0.10
    for x, _ in recs:
        a, b = lyapunov_rosenstein(x, 1.0).mle, lyapunov_rosenstein(x, 1.0, denoise="auto").mle
        assert abs(b / a - 1) < 0.01


def _map_records(name, n_real, level):
    """The accuracy benchmark's ``n_real`` records of a map with its noise draws (the same
    generator, drawn in the same order): fixed data."""
    rng = np.random.default_rng(1000 + int(level * 1000))
    out = []
    for s in range(n_real):
        x = ts.logistic_series(500, x0=0.1013 + 0.0371 * s) if name == "logistic" else \
            ts.henon_series(500, x0=(0.1 + 0.02 * s, 0.1))
        out.append(x + level * x.std() * rng.standard_normal(x.size))
    return out


def test_denoise_chooses_the_embedding_on_the_record_as_given():
    """Schreiber's reduction makes 45-50 % of a noisy map record's samples exact duplicates, and
    Cao's method drops coincident neighbours: chosen on the reduced record, the dimension of the
    benchmark's twenty logistic records at 1 % noise ranged from 2 to 8, and record 9 (m = 8, a fit
    window of 2 steps, a rise of 0.87 e-folds) was "not divergent". The delay and the dimension are
    now chosen on the record before the reduction (m = 4-5 on all twenty): every record is divergent
    and the dimension is the one the estimator picks without ``denoise``."""
    for k, x in enumerate(_map_records("logistic", 20, 0.01)):
        r = lyapunov_rosenstein(x, 1.0, denoise="auto")
        plain = lyapunov_rosenstein(x, 1.0)
        assert (r.embedding_dimension, r.delay) == (plain.embedding_dimension, plain.delay), k
        assert r.exponential_divergence, (k, r.notes)
        assert any("before the noise reduction" in note for note in r.notes)
    # given explicitly, the embedding is the caller's and no note says otherwise
    r = lyapunov_rosenstein(x, 1.0, denoise="auto", dim=3, delay=1)
    assert r.embedding_dimension == 3 and not any("before the noise reduction" in note for note in r.notes)


def test_denoise_keeps_the_period_8_map_regular_and_is_off_on_flows():
    r = lyapunov_rosenstein(ts.logistic_series(2000, r=3.55), 1.0, denoise="auto")
    assert r.exponential_divergence is False
    assert r.parameters["noise_level"][0] < 1e-6
    flow = lyapunov_rosenstein(REGULAR["periodic + 2 % noise"], DT, denoise="auto")
    assert flow.parameters["noise_level"] is None and flow.exponential_divergence is False


def test_simple_noise_reduction_keeps_a_line_and_bad_denoise_values_are_refused():
    from flexchaos.analysis._util import AnalysisInputError
    from flexchaos.analysis.noise import simple_noise_reduction
    line = np.linspace(0.0, 1.0, 200)          # spacing 0.005: 10 samples either side within eps
    out = simple_noise_reduction(line, 0.05)
    np.testing.assert_allclose(out[11:-11], line[11:-11], atol=1e-12)    # symmetric neighbourhoods
    assert out[1] > line[1]                                              # one-sided at the ends
    for bad in (0, 1.0, -0.1, "yes", True, [0.1]):
        with pytest.raises(AnalysisInputError, match="denoise"):
            lyapunov_rosenstein(ts.henon_series(500), 1.0, denoise=bad)


def test_local_jacobian_cross_check_on_maps_and_lorenz(series):
    """``jacobian=True`` adds the exponent from local linear maps on the same embedding (Sano &
    Sawada 1985). Means of five records: logistic -1 %, Hénon +2 % (map records of the accuracy
    benchmark; one record scatters by 2 % and 6 %), Lorenz -3 % (the five shipped records; one
    scatters by 10 %, so the mean by about 5 %). Rosenstein's ``mle`` and verdict do not change."""
    cases = [([ts.logistic_series(500, x0=0.1013 + 0.0371 * s) for s in range(5)], 1.0, math.log(2), 0.10),
             ([ts.henon_series(500, x0=(0.1 + 0.02 * s, 0.1)) for s in range(5)], 1.0, ts.HENON_LLE, 0.10),
             ([series(f"lorenz_x_{s}") for s in range(5)], 0.01, ts.FLOWS["lorenz"].reference, 0.15)]
    for recs, dt, reference, target in cases:
        est = [lyapunov_rosenstein(x, dt, jacobian=True) for x in recs]
        assert abs(np.mean([r.mle_jacobian for r in est]) / reference - 1) < target
        assert all(r.parameters["jacobian_step"] >= 1 for r in est)
    plain = lyapunov_rosenstein(recs[0], 0.01)
    assert plain.mle == est[0].mle and plain.exponential_divergence == est[0].exponential_divergence
    assert math.isnan(plain.mle_jacobian)


def test_a_cache_reuses_the_curve_and_gives_the_same_results_to_the_bit(series):
    """cache=: the embedding, neighbours and divergence curve of a series are computed once for
    every estimate that embeds it the same way; the results (every field) are those computed
    without a cache, whatever the fit settings, and a changed series or setting is computed anew."""
    import json
    x = series("lorenz_x_0")[:3000]
    runs = [dict(), dict(fit_range=(0.1, 0.6)), dict(fit_fractions=(0.1, 0.5), min_rise=0.5), dict(jacobian=True),
            dict(dim=4), dict()]
    cache = {}
    for kw in runs:
        a, b = lyapunov_rosenstein(x, 0.01, **kw), lyapunov_rosenstein(x, 0.01, cache=cache, **kw)
        assert json.dumps(a.to_dict()) == json.dumps(b.to_dict())
    assert len(cache) == 2                                   # the automatic embedding and dim=4
    lyapunov_rosenstein(x[1:], 0.01, cache=cache)
    lyapunov_rosenstein(x, 0.02, cache=cache)
    assert len(cache) == 4
    r = lyapunov_rosenstein(x, 0.01, cache=cache)
    r.divergence[:] = 0.0                                    # a result's arrays are its own
    assert lyapunov_rosenstein(x, 0.01, cache=cache).mle == lyapunov_rosenstein(x, 0.01).mle


@pytest.mark.parametrize("share", [0.0, 0.3, 0.7, 0.9])
def test_offset_fit_recovers_the_growth_under_a_non_growing_part(share):
    """y(i) = ln(A e^(lambda i) + B) with the non-growing part B a share of 0 ... 0.9 of the
    separation at the window's start (what a component along a flow does to the mean log
    distance): the offset model's rate is lambda to 1e-4 and its share is B's, while the straight
    line through the same window is low by 10, 36 and 65 % at shares 0.3, 0.7 and 0.9."""
    from flexchaos.analysis.rosenstein import offset_fit
    lam, i = 0.01, np.arange(100, 400)
    a = (1 - share) * np.exp(-lam * i[0])
    y = -3.0 + np.log(a * np.exp(lam * i) + share)
    slope = np.polyfit(i, y, 1)[0]
    off = offset_fit(i, y, slope)
    rate, got_share, fitted = off["rate"], off["share"], off["fitted"]
    assert off["end_ratio"] == pytest.approx((1 - share) * np.exp(lam * 299) / max(share, 1e-300), rel=1e-3) \
        if share else off["end_ratio"] > 1e6
    assert rate == pytest.approx(lam, rel=1e-4)
    assert got_share == pytest.approx(share, abs=1e-3)
    np.testing.assert_allclose(fitted, y, atol=1e-6)
    if share >= 0.3:
        assert slope < (1 - 0.1 * share / 0.3) * lam     # what the line gives: too low


def test_fit_auto_keeps_the_line_on_maps_and_downward_bending_curves(series):
    """fit="auto" changes nothing where the curve does not bend upward (the five Lorenz records)
    or on a map (logistic): the exponent is Rosenstein's straight line to the bit. On Rössler's
    classic spiral (a shipped record) the curve bends upward: the offset model raises the estimate
    (measured: from 14 % to 10 % below the reference) and says so in a note; fit="line" gives the
    line's slope, and an unknown fit model is refused by name."""
    for s in range(5):
        r = lyapunov_rosenstein(series(f"lorenz_x_{s}"), 0.01)
        assert r.parameters["fit_model"] == "line" and r.mle == r.mle_line
        assert r.mle == lyapunov_rosenstein(series(f"lorenz_x_{s}"), 0.01, fit="line").mle
    m = lyapunov_rosenstein(ts.logistic_series(500), 1.0)
    assert m.parameters["fit_model"] == "line" and m.mle == m.mle_line
    r = lyapunov_rosenstein(series("rossler_classic_x"), 0.1)
    assert r.parameters["fit_model"] == "line + offset" and r.mle > 1.02 * r.mle_line
    assert 0 < r.parameters["offset_share"] < 1 and any("bends upward" in n for n in r.notes)
    line = lyapunov_rosenstein(series("rossler_classic_x"), 0.1, fit="line")
    assert line.mle == r.mle_line and line.parameters["fit_model"] == "line"
    # a periodic signal whose flat curve bends up at rounding: the offset model would put almost
    # everything in the non-growing part (and a rate of 5.9 1/s in the rest); the line is kept
    flat = lyapunov_rosenstein(ts.regular_controls(5000, 0.01)["periodic, f incommensurate with dt"], 0.01)
    assert flat.parameters["fit_model"] == "line" and abs(flat.mle) < 1e-3
    assert any("no growth to fit" in n for n in flat.notes) and not flat.exponential_divergence
    with pytest.raises(InputError, match="fit must be one of auto, line, offset"):
        lyapunov_rosenstein(series("rossler_classic_x"), 0.1, fit="quadratic")


def test_divergence_that_stops_far_below_the_attractor_size_is_not_chaos(series):
    """A sine repeating exactly every 75 samples plus a Lorenz record scaled to 1e-6 of it: the
    nearest neighbours are the same phase a period later, their separation is the tiny chaotic
    part, and it diverges (rise >= 1 e-fold with R^2 >= 0.9, which alone gave "divergent")
    but stops at 1e-6 of the attractor's size: not divergent, and the note says why (the
    periodic clearance control on exudyn did this with solver noise: rise 1.10, saturating at
    5e-8, docs/bench.md). The same sine with the record at full size is divergent."""
    lz = series("lorenz_x_0")
    lz = (lz - lz.mean()) / lz.std()
    sine = np.sin(2 * np.pi * np.arange(lz.size) / 75)
    tiny = lyapunov_rosenstein(sine + 1e-6 * lz, 0.01, fit="line")
    assert tiny.divergence_rise >= 1.0 and tiny.r2 >= 0.9 and tiny.mle > 0
    assert tiny.parameters["plateau_fraction"] < 1e-5 and not tiny.exponential_divergence
    assert any("stop growing at" in n and "of the attractor's size" in n for n in tiny.notes)
    full = lyapunov_rosenstein(sine + lz, 0.01, fit="line")
    assert full.exponential_divergence and full.parameters["plateau_fraction"] > 0.5


@pytest.mark.parametrize("name, seed", [("red noise, AR(1) phi = 0.999", 5), ("random walk", 15)])
def test_a_record_of_few_mean_periods_gets_no_verdict(name, seed):
    """Slowly correlated noise (fixed draws of ``stochastic_controls``: numpy's PCG64 and a plain
    recursion, the same on every machine): its divergence curve rises by more than one e-fold
    with R^2 >= 0.9 and saturates at the attractor's size, which alone gave "divergent", but the
    record spans only 4-7 mean periods, so its neighbours come from a few passes of a drift: no
    verdict, and the note says why. In 20 draws each, 4 red-noise records and 3 random walks
    were "divergent" before the rule (docs/analysis.md); the chaotic records span 34 mean
    periods and more, the shipped Lorenz record among them."""
    x = ts.stochastic_controls(5000, seed=seed)[name]
    r = lyapunov_rosenstein(x, 1.0)
    assert r.divergence_rise >= 1.0 and r.r2 >= 0.9 and r.parameters["plateau_fraction"] > 0.5
    assert r.parameters["record_periods"] < 10 and not r.exponential_divergence
    assert any("mean periods (< 20)" in n for n in r.notes)


def test_the_shipped_chaotic_records_span_enough_mean_periods(series):
    """The rule above leaves the chaotic records their verdict: each spans >= 20 mean periods."""
    for key, dt in (("lorenz_x_0", 0.01), ("rossler_classic_x", 0.1)):
        r = lyapunov_rosenstein(series(key), dt)
        assert r.parameters["record_periods"] >= 20 and r.exponential_divergence, key


def test_the_verdict_is_judged_on_the_curve_up_to_its_plateau(series):
    """The classic Rössler's y(i) grows at the exponent only until the separations reach the
    band's width (3-6 mean periods), then by the slow drift of phase along the orbit, and the
    default horizon (10 mean periods) ends before its plateau on all 20 records of the accuracy
    benchmark. On its record 6 (shipped) the default window rises by 0.88 e-folds, and the verdict
    judged there was "not divergent". It is judged on the curve up to its plateau now: extended
    (doubling, up to a third of the record) to 1655 steps, where it saturates, the window rises by
    1.69 e-folds with R^2 0.99 (the 20 records: 1.45-1.81, measured 2026-12-17). The exponent stays
    the fit on the first horizon, to the bit; where the default horizon reaches the plateau
    (Lorenz), or where it is already a third of the record, nothing is extended."""
    x = series("rossler_classic_x_record6")
    r = lyapunov_rosenstein(x, 0.1)
    v = r.parameters["verdict_curve"]
    assert not r.saturated and r.divergence_rise < 1.0 <= 1.5 < r.verdict_rise == v["rise"] and r.verdict_r2 == v["r2"]
    assert r.exponential_divergence and v["saturated"] and v["r2"] >= 0.9 and v["max_steps"] > r.max_steps
    assert any("the verdict is judged on the curve extended" in n for n in r.notes)
    first = lyapunov_rosenstein(x, 0.1, max_steps=r.max_steps)     # a given horizon is not extended
    assert "verdict_curve" not in first.parameters and not first.exponential_divergence
    assert first.mle == r.mle and first.divergence_rise == r.divergence_rise and first.fit_steps == r.fit_steps
    long = lyapunov_rosenstein(x, 0.1, max_steps=v["max_steps"])
    assert long.divergence_rise == v["rise"] and list(long.fit_steps) == v["fit_steps"] and long.saturated
    short = lyapunov_rosenstein(x[:1600], 0.1)    # the default horizon is already a third of the record
    assert not short.saturated and "verdict_curve" not in short.parameters
    assert not any("extended" in n for n in short.notes)
    lor = lyapunov_rosenstein(series("lorenz_x_0"), 0.01)
    assert lor.saturated and "verdict_curve" not in lor.parameters and lor.verdict_rise == lor.divergence_rise
    assert lor.verdict_r2 == lor.r2
