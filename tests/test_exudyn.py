"""The exudyn backend (ANCF cable beams) against Euler-Bernoulli theory and the fe backend."""

import json

import numpy as np
import pytest

pytest.importorskip("exudyn")
pytestmark = pytest.mark.exudyn

from flexchaos.analysis.spectrum import amplitude_spectrum  # noqa: E402
from flexchaos.backends import create  # noqa: E402
from flexchaos.cli import main  # noqa: E402
from flexchaos.errors import DivergenceError, SimulationError  # noqa: E402
from flexchaos.results import load  # noqa: E402

BETA_L = np.array([1.875104, 4.694091, 7.854757])
T_SHORT = 20.0          # default comparison run [s]; the full 40 s one is marked slow


def euler_bernoulli(model):
    b = model.members[0]
    EI, rhoA = model.bending_stiffness(b), model.mass_per_length(b)
    return BETA_L**2 / (2 * np.pi * b.length**2) * np.sqrt(EI / rhoA)


@pytest.fixture(scope="module")
def exu_robot(robot):
    return create("exudyn", robot)


@pytest.fixture(scope="module")
def runs(exu_robot, fe_robot):
    return exu_robot.simulate(t_end=T_SHORT), fe_robot.simulate(t_end=T_SHORT)


def rms(da):
    return float(np.sqrt((da.values**2).mean()))


def vibration_peak(da, dt, f_min=1.0):
    """Frequency of the largest spectral peak above f_min (the elastic vibration)."""
    sp = amplitude_spectrum(da.values, dt)
    m = sp.frequency > f_min
    return float(sp.frequency[m][np.argmax(sp.amplitude[m])])


def dominant(da, dt):
    sp = amplitude_spectrum(da.values, dt)
    return float(sp.frequency[np.argmax(sp.amplitude)])


def test_cantilever_three_bending_frequencies_within_01_percent(cantilever):
    # the first axial mode (2134 Hz) lies above the third bending mode (807 Hz)
    f = create("exudyn", cantilever).modes(n=3).frequency_hz.values
    err = np.abs(f / euler_bernoulli(cantilever) - 1)
    assert err.max() < 1e-3, err


def test_cantilever_hint_mesh_is_too_coarse_for_f3(cantilever):
    """refine=1 (the 4-element hint) puts f3 0.77 % off: why the default is refine=2."""
    f = create("exudyn", cantilever, refine=1).modes(n=3).frequency_hz.values
    assert abs(f[2] / euler_bernoulli(cantilever)[2] - 1) > 5e-3


def test_robot_frequencies_match_fe(exu_robot, fe_robot):
    fx = exu_robot.modes(n=4).frequency_hz.values
    ff = fe_robot.modes(n=4).frequency_hz.values
    assert abs(fx[0] / ff[0] - 1) < 0.02          # the requirement
    assert np.abs(fx / ff - 1).max() < 5e-3, (fx, ff)   # measured: 3e-4 at most


def test_response_matches_fe(runs):
    ex, fe = runs
    for v in ("x", "y"):
        assert abs(rms(ex[v]) / rms(fe[v]) - 1) < 0.10, v
    assert abs(rms(ex.rz) / rms(fe.rz) - 1) < 0.10
    for v in ("x", "y", "rz"):
        fd, fx = dominant(fe[v], 0.01), dominant(ex[v], 0.01)
        assert abs(fx / fd - 1) < 0.02, (v, fx, fd)
    # the elastic vibration of x: fe's Newmark at dt = 0.01 s and Exudyn agree within 2 %
    fd, fx = vibration_peak(fe.x, 0.01), vibration_peak(ex.x, 0.01)
    assert abs(fx / fd - 1) < 0.02, (fx, fd)


def test_y_vibration_frequency_matches_converged_fe(runs, fe_robot):
    """The 10.7 Hz vibration in y: fe at the paper's dt = 0.01 s shows it 3.5 % low (Newmark
    period elongation at ω·dt = 0.67); fe at dt = 1e-3 s agrees with Exudyn."""
    ex, _ = runs
    fine = fe_robot.simulate(t_end=T_SHORT, dt=1e-3).isel(time=slice(None, None, 10))
    fd, fx = vibration_peak(fine.y, 0.01), vibration_peak(ex.y, 0.01)
    assert abs(fx / fd - 1) < 0.02, (fx, fd)


def test_accelerations_are_rates_of_velocities(robot):
    """Sampled finely (the 45-53 Hz modes are near the Nyquist frequency of dt = 0.01 s), after
    the first 0.1 s (the start from rest rings modes of several hundred Hz that decay by then)."""
    ex = create("exudyn", robot, substeps=1).simulate(t_end=0.5, dt=1e-3)
    for v, a in (("vx", "ax"), ("vy", "ay"), ("vrz", "arz")):
        d, ref = np.gradient(ex[v].values, 1e-3)[100:-5], ex[a].values[100:-5]
        assert np.sqrt(((d - ref) ** 2).mean()) < 0.05 * np.sqrt((ref**2).mean()), v


def test_result_layout_matches_fe(runs):
    ex, fe = runs
    assert set(ex.data_vars) == set(fe.data_vars) and dict(ex.sizes) == dict(fe.sizes)
    s = json.loads(ex.attrs["settings"])
    for k in ("internal_step", "newton_relative_tolerance", "spectral_radius", "solver", "n_elements"):
        assert k in s, k


@pytest.mark.slow
def test_paper_settings_40s(exu_robot, fe_robot):
    ex, fe = exu_robot.simulate(), fe_robot.simulate()
    for v in ("x", "y", "rz"):
        assert abs(rms(ex[v]) / rms(fe[v]) - 1) < 0.10, v
        assert abs(dominant(ex[v], 0.01) / dominant(fe[v], 0.01) - 1) < 0.02, v
    assert abs(vibration_peak(ex.x, 0.01) / vibration_peak(fe.x, 0.01) - 1) < 0.02


def test_divergence_is_an_error_with_the_time(robot):
    sim = create("exudyn", robot, divergence_bound=1e-5)
    with pytest.raises(DivergenceError) as exc:
        sim.simulate(t_end=0.1)
    assert exc.value.t is not None and 0 <= exc.value.t <= 0.1


def test_bad_options_rejected(robot):
    with pytest.raises(SimulationError):
        create("exudyn", robot, refine=0)


def test_cli_modes_json_like_fe(capsys):
    out = []
    for b in ("fe", "exudyn"):
        assert main(["modes", "--backend", b, "--n", "2", "--json"]) == 0
        out.append(json.loads(capsys.readouterr().out))
    assert out[0].keys() == out[1].keys() and out[0]["pose"] == out[1]["pose"]
    assert np.allclose(out[0]["frequencies_hz"], out[1]["frequencies_hz"], rtol=5e-3)


def test_cli_simulate_same_netcdf_layout_as_fe(tmp_path, capsys):
    ds = {}
    for b in ("fe", "exudyn"):
        p = tmp_path / f"{b}.nc"
        assert main(["simulate", "--backend", b, "--t-end", "0.3", "--out", str(p), "--quiet"]) == 0
        ds[b] = load(p)
    assert capsys.readouterr().out == ""
    assert set(ds["fe"].data_vars) == set(ds["exudyn"].data_vars)
    assert ds["fe"].sizes == ds["exudyn"].sizes
    for v in ds["fe"].data_vars:
        assert ds["fe"][v].attrs == ds["exudyn"][v].attrs


def test_dynamical_system_restarts_deterministically(exu_robot):
    sys_ = exu_robot.dynamical_system(t_end=40.0)
    sys_.advance(0.2)
    x = sys_.get_state()
    sys_.advance(0.1)
    a = sys_.get_state()
    sys_.set_state(x)
    sys_.advance(0.1)
    assert np.array_equal(sys_.get_state(), a)
    assert a[-1] == pytest.approx(0.3)
    B = sys_.perturbation_basis()
    assert B.shape[0] == x.size and np.all(B[-1] == 0)


def test_benettin_exponent_is_the_damping_rate(exu_robot, robot):
    """Damped, linear-like elastic response: after the first interval (where the random
    perturbation's stiff axial components convert into velocity) the log-stretch rate is about
    -ζ ω1 = -0.86 1/s, the decay of the fundamental."""
    from flexchaos.analysis.benettin import benettin_lle
    tau = 0.2
    r = benettin_lle(exu_robot.dynamical_system(t_end=40.0), d0=1e-7, renorm_interval=tau, n_renorm=16)
    rate = r.log_stretch[1:].mean() / tau
    zeta_w1 = robot.damping.ratio * 2 * np.pi * 6.84
    assert -3 * zeta_w1 < rate < -0.3 * zeta_w1, rate


def test_a_mechanism_of_rigid_members_only():
    """The crank-rocker with every member rigid (no beam to damp, no elastic coordinate): its
    Rayleigh damping has nothing to act on, and the run is the rigid motion, the output point's
    elastic displacement zero to rounding. Before, building the beams' damping from an empty list
    of flexible members raised a ValueError."""
    import yaml
    from flexchaos.models.loader import BUNDLED_DIR, validate_model
    data = yaml.safe_load((BUNDLED_DIR / "crank_rocker.yaml").read_text())
    for m in data["members"]:
        m["rigid"] = True
    ds = create("exudyn", validate_model(data)).simulate(t_end=0.2)
    assert float(abs(ds.rigid_x).max()) > 0.3
    assert float(abs(ds.x).max()) < 1e-10 and float(abs(ds.y).max()) < 1e-10
