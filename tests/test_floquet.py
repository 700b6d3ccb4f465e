"""Floquet analysis: analytic cases, the fe monodromy, its agreement with Benettin and the other
backends."""

import json
import math

import numpy as np
import pytest
from scipy.linalg import expm

from flexchaos.analysis.floquet import floquet_fd, floquet_from_monodromy, unwrap_frequencies
from flexchaos.analysis.testsystems import DampedOscillator, MathieuOscillator


# ---------------------------------------------------------------------------- analytic cases
def test_constant_coefficients_give_the_eigenvalues_real_parts():
    """ẋ = A x: Φ = exp(AT), exponents = Re(eig A) exactly, frequencies = Im/2π (modulo 1/T)."""
    A = np.array([[0.0, 1.0, 0.0, 0.0], [-4.0, -0.2, 0.0, 0.0], [0.0, 0.0, 0.0, 1.0], [0.0, 0.0, -100.0, -3.0]])
    T = 0.7
    res = floquet_from_monodromy(expm(A * T), T)
    lam = np.linalg.eigvals(A)
    assert res.exponents == pytest.approx(np.sort(lam.real)[::-1], abs=1e-10)
    f = unwrap_frequencies(res.frequencies_hz, T, np.abs(lam.imag[np.argsort(-lam.real)]) / (2 * np.pi))
    assert f == pytest.approx(np.abs(lam.imag[np.argsort(-lam.real)]) / (2 * np.pi), abs=1e-9)


def test_block_cyclic_factors_resolve_what_the_product_hides():
    """Φ = Φ_m⋯Φ_1 of a strongly damped system: the product's rounding hides the fast exponents,
    the block-cyclic eigenvalues of the factors recover them."""
    A = np.diag([-0.5, -30.0, -60.0])
    T, m = 2.0, 8
    whole = floquet_from_monodromy(expm(A * T), T)
    parts = floquet_from_monodromy([expm(A * T / m)] * m, T)
    assert whole.exponents.size == 1 and whole.exponents[0] == pytest.approx(-0.5, abs=1e-9)
    assert parts.exponents == pytest.approx([-0.5, -30.0, -60.0], rel=1e-6)


def test_damped_mathieu_outside_a_tongue_decays_at_exactly_zeta_omega():
    """x'' + 2ζω x' + ω²(1 + ε cos Ωt) x = 0: det Φ = exp(−2ζωT) (Liouville), and a complex pair
    has |μ1| = |μ2|, so both exponents are −ζω exactly where the motion is stable."""
    s = MathieuOscillator(omega_n=2 * np.pi, zeta=0.02, eps=0.3, Omega=2 * np.pi * 0.71, h=0.002)
    T = 2 * np.pi / s.Om
    s.h = T / round(T / 0.002)
    res = floquet_fd(s, T, n_dirs=2, n_iter=2, eps=1e-6)
    assert res.exponents == pytest.approx([-0.02 * 2 * np.pi] * 2, abs=1e-6)


def test_damped_mathieu_in_the_principal_tongue_is_unstable():
    """At Ω = 2ω (principal parametric resonance) with ε = 0.3 > 4ζ the multipliers are real and
    the largest exponent is positive; their sum is still −2ζω (Liouville)."""
    s = MathieuOscillator(omega_n=2 * np.pi, zeta=0.02, eps=0.3, Omega=4 * np.pi, h=0.001)
    T = 2 * np.pi / s.Om
    res = floquet_fd(s, T, n_dirs=2, n_iter=2, eps=1e-6)
    assert res.exponents[0] > 0.1
    assert res.exponents.sum() == pytest.approx(-2 * 0.02 * 2 * np.pi, abs=1e-6)
    assert np.abs(np.imag(res.multipliers)).max() < 1e-9


def test_fd_on_a_linear_oscillator_is_exact():
    s = DampedOscillator(omega_n=3.0, zeta=0.1)
    res = floquet_fd(s, 1.3, n_dirs=2, n_iter=1)
    assert res.exponents == pytest.approx([-0.3, -0.3], abs=1e-7)


# ---------------------------------------------------------------------------- fe
@pytest.fixture(scope="module")
def fe_floquet(fe_robot):
    return fe_robot.floquet()


def test_fe_monodromy_at_the_paper_settings(fe_floquet):
    """R = 0.05 m, ω = π/2: |μ|max 0.0320, −0.8603 1/s, a pair at 6.870 Hz, then −1.0435 1/s
    (the probe's superposition through the public API gave the same numbers)."""
    r = fe_floquet
    assert r.period == pytest.approx(4.0) and r.n_steps == 4000
    assert abs(r.multipliers[0]) == pytest.approx(0.03202, rel=1e-3)
    assert r.exponents[:4] == pytest.approx([-0.8603, -0.8603, -1.0435, -1.0435], rel=1e-3)
    assert r.frequencies_hz[0] == pytest.approx(6.870, abs=2e-3)
    assert r.exponents.size >= 10 and np.all(np.diff(r.exponents) <= 0)


def test_fe_kernel_matches_finite_differences_of_its_own_runs(fe_robot, fe_floquet):
    """The compiled monodromy and the engine-neutral FD subspace iteration on FESystem (the same
    Newmark runs) agree: the model is linear, so FD is exact up to rounding."""
    T = fe_floquet.period
    sysm = fe_robot.dynamical_system(t_end=6 * T + 0.5, dt=1e-3)
    res = floquet_fd(sysm, T, n_dirs=4, n_iter=5, eps=1e-6, tol=1e-5)
    assert res.exponents[0] == pytest.approx(fe_floquet.exponents[0], abs=1e-4)


def test_fe_refuses_coarse_steps_and_why(fe_robot):
    """At dt = 0.01 s the stiff axial modes give spurious multipliers near 1 (measured here with the
    refusal lifted), so the step is refused."""
    from flexchaos.backends.fe import floquet as F
    from flexchaos.errors import FlexchaosError
    with pytest.raises(FlexchaosError, match="spurious multipliers"):
        fe_robot.floquet(dt=0.01)
    coarse = F.floquet(fe_robot, dt=0.01, max_dt=0.01, factors=1)
    assert abs(coarse.multipliers[0]) > 0.5


def test_fe_benettin_within_one_percent_of_the_largest_floquet_exponent(fe_robot, fe_floquet):
    from flexchaos.analysis import benettin_lle
    res = benettin_lle(fe_robot.dynamical_system(t_end=18.0, dt=1e-3), renorm_interval=0.5, t_total=12.0,
                       t_transient=4.0, t_align=4.0, seed=0)
    assert res.exponent == pytest.approx(fe_floquet.largest_exponent, rel=0.01)


def test_cli_floquet_json(capsys):
    from flexchaos.cli import main
    assert main(["floquet", "--backend", "fe", "--omega", "6.283185307179586", "--json"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert {"backend", "period", "n_steps", "multipliers_abs", "exponents"} <= set(d)
    assert d["backend"] == "fe" and d["period"] == pytest.approx(1.0) and d["n_steps"] == 1000
    assert d["exponents"] == sorted(d["exponents"], reverse=True)
    assert math.log(d["multipliers_abs"][0]) / d["period"] == pytest.approx(d["exponents"][0], rel=1e-9)


def test_cli_floquet_bad_input(capsys):
    from flexchaos.cli import main
    assert main(["floquet", "--backend", "fe", "--omega", "-1"]) == 2
    assert "--omega" in capsys.readouterr().err
    assert main(["floquet", "--backend", "fe", "--dt", "0.01"]) == 2
    assert "spurious" in capsys.readouterr().err


# ---------------------------------------------------------------------------- exudyn, mujoco vs fe
@pytest.mark.slow
@pytest.mark.parametrize("backend", [pytest.param("exudyn", marks=pytest.mark.exudyn),
                                     pytest.param("mujoco", marks=pytest.mark.mujoco)])
def test_other_backends_largest_exponent_within_5_percent_of_fe(backend, fe_floquet):
    """At the paper's settings the nonlinear models' orbits have leading exponents within 5 % of
    the fe model's (the least-damped mode, shared damping and f1 within 2-3 %)."""
    pytest.importorskip(backend)
    from flexchaos.backends import create
    res = create(backend, "controllable_robot").floquet(n_dirs=4, n_iter=5)
    assert res.info["orbit_residual"] < 1e-4
    assert res.largest_exponent == pytest.approx(fe_floquet.largest_exponent, rel=0.05)


# ---------------------------------------------------------------------------- stability map
@pytest.mark.parametrize("R, w", [(0.1, 43.3), (0.1, 12.0), (0.1, 60.0), (0.1, 0.5)])
def test_block_largest_exponent_matches_the_whole_monodromy(fe_robot, R, w):
    """The map's cheap estimate (4 columns, or 2 for T >= 8 s; 2 s warm-up; one period) against the
    full 86-column monodromy, including a point near the principal tongue where the leading
    multiplier is real."""
    from flexchaos.backends.fe.floquet import largest_exponent
    full = fe_robot.floquet(radius=R, omega=w, factors=1)
    quick = largest_exponent(fe_robot, radius=R, omega=w, warmup=2.0)
    assert quick["largest_exponent"] == pytest.approx(full.largest_exponent, rel=1e-4)


def test_damping_scale_lowers_the_exponent_in_proportion(fe_robot):
    """Away from tongues the largest exponent is −ζ1ω1 (to 0.1 %); scaling both Rayleigh
    coefficients scales it."""
    from flexchaos.backends.fe.floquet import largest_exponent
    a = largest_exponent(fe_robot, radius=0.1, omega=12.0, warmup=2.0)["largest_exponent"]
    b = largest_exponent(fe_robot, radius=0.1, omega=12.0, warmup=2.0, damping_scale=0.5)["largest_exponent"]
    assert b == pytest.approx(0.5 * a, rel=0.01)


def test_stability_map_small_grid(tmp_path):
    from flexchaos.validation.report.sections.stability import stability_map
    m = stability_map("controllable_robot", [0.02, 0.1], [30.0, 60.0], tmp_path / "map")
    E = np.array(m["largest_exponent"])
    assert E.shape == (2, 2) and m["n_failed"] == 0
    assert np.all(E < 0) and m["n_tongue_cells"] == 0      # the model's 2 % damping: no tongue there
    again = stability_map("controllable_robot", [0.02, 0.1], [30.0, 60.0], tmp_path / "map")
    assert again["largest_exponent"] == m["largest_exponent"]      # resumed from the written points


@pytest.mark.slow
def test_principal_tongue_opens_at_low_damping_and_closes(fe_robot):
    """Near ω ≈ ω1 (the 2ω harmonic of the pose variation at 2ω1) at R = 0.1 m a tongue opens
    when the damping is cut to 5 %; it closes at a damping ratio between that and the model's."""
    from flexchaos.validation.report.sections.stability import tongue_closure
    out = tongue_closure(fe_robot, radius=0.1, w_range=(42.0, 44.5))
    assert out["exponent_at_low_damping"] > 0 > out["exponent_at_model_damping"]
    assert 0.05 < out["closing_scale"] < 1.0


def test_tracked_floquet_frequency_resolves_the_alias(fe_robot, fe_floquet):
    """At ω = 0.25 rad/s (T = 25 s) the multiplier's phase fixes the frequency only modulo 0.04 Hz
    and up to sign; tracking the mode's phase through the period gives the moving structure's
    6.870 Hz, as at ω = π/2."""
    from flexchaos.backends.fe.floquet import largest_exponent
    q = largest_exponent(fe_robot, omega=0.25, track_frequency=True)
    assert q["frequency_tracked_hz"] == pytest.approx(fe_floquet.frequencies_hz[0], abs=1e-3)
    p = largest_exponent(fe_robot, omega=3.0, track_frequency=True)
    assert p["frequency_tracked_hz"] == pytest.approx(p["frequencies_hz"][0], abs=1e-9)
