"""0-1 test, surrogate test and the model-based (Benettin) exponent on known systems."""

import math

import numpy as np
import pytest

from flexchaos.analysis import testsystems as ts
from flexchaos.analysis.benettin import DynamicalSystem, benettin_lle
from flexchaos.analysis.surrogates import iaaft, prediction_error, surrogate_test
from flexchaos.analysis.zero_one import zero_one_test

DT = 0.01


# The 0-1 test at the lengths the report uses: about 1000 points after suitable subsampling
# (Gottwald & Melbourne 2009): maps as they are, flows one sample per embedding delay, forced
# systems once per forcing period. Every series here is bit-reproducible (pure-Python
# generators or the shipped Lorenz record), so K is the same on every machine.
CHAOTIC = {
    "logistic r=4": lambda series: (ts.logistic_series(1000), "auto"),
    "henon": lambda series: (ts.henon_series(1000), "auto"),
    "lorenz (one sample per delay)": lambda series: (series("lorenz_x_20000"), "auto"),
    "forced Duffing, once per period": lambda series: (ts.duffing_stroboscopic(1000, 0.5), 1),
    "forced Duffing gamma=0.3, once per period": lambda series: (ts.duffing_stroboscopic(1000, 0.3), 1),
}
REGULAR01 = {
    "logistic r=3.55 (period 8)": lambda: (ts.logistic_series(1000, r=3.55), "auto"),
    "periodic": lambda: (ts.periodic_series(20000, DT, (1.013,)), "auto"),
    "quasi-periodic": lambda: (ts.quasiperiodic_series(20000, DT), "auto"),
    "damped driven oscillator (transient dropped)": lambda: (
        ts.damped_driven_oscillator_series(60000, DT, x0=(5.0, 0.0), transient=60.0), "auto"),
    "Mathieu": lambda: (ts.mathieu_series(20000, DT), "auto"),
    "forced Duffing gamma=0.37 (periodic), once per period": lambda: (ts.duffing_stroboscopic(1000, 0.37), 1),
}


@pytest.mark.parametrize("name", list(CHAOTIC))
def test_zero_one_chaotic_near_one(name, series):
    x, sub = CHAOTIC[name](series)
    r = zero_one_test(x, subsample=sub)
    assert r.n_used >= 1000
    assert r.K > 0.9, name
    assert r.chaotic and r.verdict == "chaotic"


@pytest.mark.parametrize("name", list(REGULAR01))
def test_zero_one_regular_near_zero(name):
    x, sub = REGULAR01[name]()
    r = zero_one_test(x, subsample=sub)
    assert r.n_used >= 1000
    assert abs(r.K) < 0.1, (name, r.K)
    assert r.chaotic is False and r.verdict == "regular"


def test_zero_one_with_a_transient_left_in_is_not_near_zero():
    """The test assumes a stationary series. The same oscillator with its decaying start kept
    (x0 = 5 against a steady amplitude of ~0.03) gives K of about -0.2: why the report drops
    transients, and why a negative K is not read as "regular" beyond the verdict's band."""
    r = zero_one_test(ts.damped_driven_oscillator_series(20000, DT, x0=(5.0, 0.0)))
    assert r.K < -0.1 and r.verdict == "regular"


def test_zero_one_refuses_a_verdict_on_short_or_repeating_series():
    short = zero_one_test(ts.henon_series(600))
    assert np.isnan(short.K) and short.verdict == "too short" and short.chaotic is None
    assert any("at least 1000" in n for n in short.notes)
    # a stroboscopic series of a period-1 orbit repeats to rounding: regular, no K from noise
    rep = zero_one_test(ts.duffing_stroboscopic(1000, 0.2), subsample=1)
    assert np.isnan(rep.K) and rep.verdict == "regular (repeats)" and rep.chaotic is False
    # once per forcing period needs a whole number of samples
    t = np.arange(0, 4400.0, 0.01)
    x = np.sin(2 * np.pi * 0.25 * t)
    assert zero_one_test(x, dt=0.01, subsample="period", period=4.0).subsample == 400
    with pytest.raises(ValueError, match="whole number"):
        zero_one_test(x, dt=0.01, subsample="period", period=4.0005)


def test_zero_one_oversampled_flow_needs_subsampling_and_says_so(series):
    x = series("lorenz_x_20000")
    r = zero_one_test(x, subsample=1)
    assert r.K < 0.5                                  # the known failure when oversampled
    assert any("oversampled" in n for n in r.notes) and r.verdict == "undecided"
    assert zero_one_test(x).subsample > 5


def test_zero_one_is_reproducible_and_serialisable():
    import json
    x = ts.logistic_series(1500)
    a, b = zero_one_test(x, seed=3), zero_one_test(x, seed=3)
    assert a.K == b.K
    assert json.loads(json.dumps(a.to_dict()))["K"] == a.K


def test_iaaft_keeps_values_and_spectrum(series):
    rng = np.random.default_rng(0)
    x = series("lorenz_x_2048_dt002")
    s = iaaft(x, rng)
    np.testing.assert_array_equal(np.sort(s), np.sort(x))
    ax, as_ = np.abs(np.fft.rfft(x)), np.abs(np.fft.rfft(s))
    assert np.linalg.norm(ax - as_) / np.linalg.norm(ax) < 0.05
    assert not np.array_equal(s, x)


def test_surrogate_test_rejects_for_henon_not_for_linear_noise():
    r = surrogate_test(ts.henon_series(1500), n_surrogates=19, seed=1)
    assert r.rejected and r.rank == 0 and r.p_value == pytest.approx(0.05)
    rng = np.random.default_rng(2)
    n = 2000
    e, ar = rng.standard_normal(n), np.zeros(n)
    for i in range(2, n):        # linear stochastic oscillator: the IAAFT null is true
        ar[i] = 1.9 * 0.98 * np.cos(0.1) * ar[i - 1] - 0.98 ** 2 * ar[i - 2] + e[i]
    r2 = surrogate_test(ar, n_surrogates=19, seed=1)
    assert not r2.rejected
    assert prediction_error(ts.henon_series(1500), dim=2, delay=1) < 0.1


def test_pseudo_periodic_surrogates_of_an_exact_cycle_follow_it():
    """An exactly periodic record (30 cycles of 50 samples): its pseudo-periodic surrogates jump
    between coinciding points and stay on the cycle, also at the end of the data (they used to
    stall on the last point), so the null (a periodic orbit with noise) is not rejected."""
    from flexchaos.analysis.surrogates import pseudo_periodic
    k = np.arange(1500)
    x = np.sin(2 * np.pi * k / 50) + 0.3 * np.sin(6 * np.pi * k / 50 + 0.4)
    rng = np.random.default_rng(1)
    for _ in range(3):
        s = pseudo_periodic(x, rng, dim=4, delay=5)
        assert prediction_error(s, dim=4, delay=5, horizon=12, theiler=20) < 1e-8
    res = surrogate_test(x, null="pps", n_surrogates=19, dim=4, delay=5, horizon=12, seed=0)
    assert not res.rejected


def test_a_record_repeating_to_rounding_is_not_rejected_by_its_rounding():
    """A cycle whose copies drift by 1e-15 (as fe's periodic clearance control repeats to 6e-17 m
    of 5e-5 m): the data's prediction error (1e-15) and its surrogates' (7e-15) are rounding; below
    PREDICTION_FLOOR they tie, so the periodic orbit (the null) is not rejected (it was, p = 0.05)."""
    from flexchaos.analysis import surrogates
    k = np.arange(1500)
    c = np.sin(2 * np.pi * np.arange(50) / 50) + 0.3 * np.sin(6 * np.pi * np.arange(50) / 50 + 0.4)
    x = c[k % 50] * (1 + 1e-15 * (k // 50))
    res = surrogate_test(x, null="pps", n_surrogates=19, dim=4, delay=5, horizon=12, seed=0)
    assert res.statistic < np.median(res.surrogate_statistics) < surrogates.PREDICTION_FLOOR
    assert not res.rejected and res.p_value == 1.0
    noisy = surrogate_test(ts.henon_series(1500), n_surrogates=19, seed=1)     # errors far above the floor
    assert noisy.rejected and noisy.statistic > 1e3 * surrogates.PREDICTION_FLOOR


def test_testsystems_follow_the_protocol():
    for s in (ts.LorenzSystem(), ts.DampedOscillator(), ts.MathieuOscillator(), ts.HenonMap(), ts.LogisticMap()):
        assert isinstance(s, DynamicalSystem)


def test_benettin_lorenz_within_2_percent():
    """One fixed realisation: the reference trajectory is pure-Python RK4 (bit-reproducible) and
    the perturbation's direction is seeded. Over 12 initial conditions the 1000-s estimate
    scatters by 0.8 % (standard deviation) around 0.905, so 2 % is 2.5 standard deviations
    (benchmarks/accuracy_lyapunov.py measured it)."""
    r = benettin_lle(ts.LorenzSystem(h=0.005), renorm_interval=0.1, t_total=1000.0, t_transient=20.0, seed=0)
    assert abs(r.exponent / ts.LORENZ_LLE - 1) < 0.02
    assert r.running.size == r.times.size == r.log_stretch.size == 10000
    assert r.running[-1] == r.exponent


@pytest.mark.parametrize("zeta", [0.02, 0.1, 0.5])
def test_benettin_damped_oscillator_within_2_percent(zeta):
    wn = 2 * np.pi * 1.5
    r = benettin_lle(ts.DampedOscillator(wn, zeta), renorm_interval=0.05, t_total=20.0)
    assert r.exponent == pytest.approx(-zeta * wn, rel=0.02)
    assert r.used_weights


def test_benettin_uses_the_admissible_perturbation_space():
    r = benettin_lle(ts.MathieuOscillator(zeta=0.02), renorm_interval=0.1, t_total=100.0)
    assert r.used_basis
    assert r.exponent == pytest.approx(-0.02 * 2 * np.pi, rel=0.02)


def test_benettin_maps():
    r = benettin_lle(ts.HenonMap(), renorm_interval=1, n_renorm=20000, t_transient=100)
    assert r.exponent == pytest.approx(ts.HENON_LLE, rel=0.01)
    r = benettin_lle(ts.LogisticMap(), d0=1e-9, renorm_interval=1, n_renorm=20000, t_transient=100)
    assert r.exponent == pytest.approx(math.log(2), rel=0.01)
    assert r.to_dict()["exponent"] == r.exponent


def test_benettin_t_align_drops_the_alignment_intervals():
    """A perturbation with a fast-decaying component first stretches unlike the exponent;
    t_align leaves those intervals out of the estimate (they stay in ``running``)."""
    wn = 2 * np.pi * 1.5
    full = benettin_lle(ts.DampedOscillator(wn, 0.02), renorm_interval=0.05, t_total=20.0)
    aligned = benettin_lle(ts.DampedOscillator(wn, 0.02), renorm_interval=0.05, t_total=20.0, t_align=5.0)
    assert aligned.running.size == full.running.size
    kept = full.log_stretch[100:]
    assert aligned.exponent == pytest.approx(kept.sum() / (0.05 * kept.size))
    with pytest.raises(ValueError):
        benettin_lle(ts.DampedOscillator(wn, 0.02), renorm_interval=0.05, t_total=1.0, t_align=1.0)


def test_zero_one_on_noise_says_what_k_near_one_means():
    """The 0-1 test assumes deterministic data: white noise (a fixed PCG64 draw) gives K near 1,
    the verdict "chaotic" by its thresholds, and the note says that K near 1 means irregular and
    that a surrogate test or a model-based exponent excludes noise."""
    from flexchaos.analysis.zero_one import zero_one_test
    r = zero_one_test(np.random.default_rng(1).standard_normal(5000))
    assert r.K > 0.95 and r.verdict == "chaotic"
    assert any("noise gives K near 1 too" in n for n in r.notes)
