"""The contract the base class owns for every backend (issue 11): the run's time grid, declared
features, the divergence check in physical units, delivered damping in the provenance, progress
only on terminals, bench failures never shown as skips, calibrate on every backend."""

import json
import math

import numpy as np
import pytest

from flexchaos.backends import available, create
from flexchaos.backends.damping import delivered
from flexchaos.cli import main
from flexchaos.errors import DivergenceError, SimulationError, UnsupportedFeature
from flexchaos.models import load_model

BACKENDS = available()


# ---------------------------------------------------------------- member stations
def test_every_backend_cuts_the_members_at_the_one_helpers_stations(robot):
    """fe's mesh nodes, exudyn's ANCF nodes and mujoco's chain pieces come from
    backends.stations.member_stations: joint stations merged into the meshing-hint stations."""
    from flexchaos.backends.fe.mesh import build_mesh
    from flexchaos.backends.stations import member_stations
    st = member_stations(robot, 2)
    for m in robot.members:
        s = st[m.name]
        assert s[0] == 0.0 and s[-1] == 1.0 and all(b - a > 1e-12 for a, b in zip(s, s[1:]))
        assert len(s) >= m.elements * 2 + 1
    mesh = build_mesh(robot, refine=2)
    for m in robot.members:
        assert [s for n, s in zip(mesh.node_members, mesh.node_station) if n == m.name] == st[m.name]
    if "exudyn" in BACKENDS:
        assert create("exudyn", robot, refine=2).stations == st
    if "mujoco" in BACKENDS:
        from flexchaos.backends.mujoco.build import member_stations as mj_stations
        assert {k: list(v) for k, v in mj_stations(robot, 2).items()} == st


# ---------------------------------------------------------------- the time grid
@pytest.mark.parametrize("backend", BACKENDS)
def test_a_run_length_that_is_not_a_whole_number_of_steps_ends_on_the_grid(backend):
    """t_end = 0.0705 s at dt = 0.01 s: exudyn used to fail with 'sensor samples do not match the
    output grid (8 samples, expected 8; worst offset 0.0005 s)'. The grid ends at 0.07 s on every
    backend and the provenance records the asked-for end."""
    ds = create(backend, "controllable_robot").simulate(t_end=0.0705, dt=0.01)
    assert ds.sizes["time"] == 8
    np.testing.assert_allclose(ds.time.values, np.arange(8) * 0.01, atol=1e-12)
    s = json.loads(ds.attrs["settings"])
    assert s["t_end"] == pytest.approx(0.07) and s["t_end_requested"] == 0.0705
    assert all(np.isfinite(ds[v].values).all() for v in ("x", "y", "rz"))


def test_run_settings_grid():
    sim = create("fe", "controllable_robot")
    s = sim.run_settings(t_end=0.3, dt=0.01)
    assert s.t_end == 0.3 and s.t_end_requested is None and s.n_steps == 30
    s = sim.run_settings(t_end=72.84, dt=0.01 * 1.0000001)
    assert s.t_end_requested == 72.84 and s.time[-1] == pytest.approx(s.t_end) and s.duration == s.t_end


# ---------------------------------------------------------------- declared features
def test_static_initial_state_is_a_declared_feature():
    m = load_model("controllable_robot").with_updates(solver={"initial_state": "static"})
    fe = create("fe", m)
    assert "static_initial_state" in fe.features
    ds = fe.simulate(t_end=0.05)
    assert json.loads(ds.attrs["settings"])["initial_state"] == "static"
    for b in BACKENDS:
        if b == "fe":
            continue
        with pytest.raises(UnsupportedFeature, match="initial_state: static"):
            create(b, m)             # refused up front, not at run time


# ---------------------------------------------------------------- divergence in physical units
def test_fe_thin_crank_rocker_runs_to_the_end():
    """The thin-link four-bar: the crank root's curvature passes 1/m (the old guard compared it
    with 1 and stopped the run at t = 0.51 s); displacements stay far below the member lengths."""
    sim = create("fe", "crank_rocker")
    settings = sim.run_settings()
    motion, phi, phid, acc = sim.prepare(settings)
    U, *_ = sim.integrate(settings, phi, phid, acc)
    curv = [i for i, lab in enumerate(sim.mesh.dof_labels) if lab.endswith(":k")]
    disp = [i for i, lab in enumerate(sim.mesh.dof_labels) if lab[-1] in "xy"]
    assert np.abs(U[:, curv]).max() > 1.0          # would have tripped the old guard
    assert np.abs(U[:, disp]).max() < 0.1 * 0.3    # below a tenth of the rocker (0.3 m)
    assert U.shape[0] == settings.n_steps + 1 and np.isfinite(U).all()
    # the old guard, reproduced: every coordinate against 1 in its own unit
    sim.bounds = np.ones(sim.n_dof)
    with pytest.raises(DivergenceError, match=r"crank@0:k = .* 1/m"):
        sim.simulate()


def test_fe_divergence_names_the_coordinate_and_limit_in_units(robot):
    sim = create("fe", robot, divergence_bound=1e-6)
    with pytest.raises(DivergenceError, match=r"blew up at t = .* m \(divergence_bound 1e-06 x member length"):
        sim.simulate(t_end=0.2)
    with pytest.raises(SimulationError, match="divergence_bound"):
        create("fe", robot, divergence_bound=0)


# ---------------------------------------------------------------- delivered damping
def test_step_maps_reproduce_known_integrator_damping():
    w, z = np.array([10.0, 100.0]), np.array([0.02, 0.02])
    # small steps: every integrator delivers the physical mode
    for method, kw in (("newmark", {}), ("generalized_alpha", {"rho_inf": 0.9}), ("rk4", {"substeps": 1})):
        wd, zd = delivered(method, w, z, 1e-5, **kw)
        np.testing.assert_allclose(wd, w, rtol=1e-6)
        np.testing.assert_allclose(zd, z, rtol=1e-4)
    # average acceleration: no numerical damping of an undamped mode, period elongation
    # ω_d h = 2 atan(ω h / 2) (the trapezoidal rule)
    wd, zd = delivered("newmark", [100.0], [0.0], 0.01)
    assert abs(zd[0]) < 1e-12 and wd[0] * 0.01 == pytest.approx(2 * math.atan(0.5), rel=1e-12)
    # generalized-α: spectral radius ρ∞ at ω h -> ∞ (undamped mode): |z| -> ρ∞
    wd, zd = delivered("generalized_alpha", [1e6], [0.0], 1.0, rho_inf=0.5)
    assert math.exp(-zd[0] * wd[0]) == pytest.approx(0.5, rel=1e-3)


def test_every_run_records_delivered_beside_model_damping(robot):
    ds = create("fe", robot).simulate(t_end=0.05)
    d = json.loads(ds.attrs["settings"])["damping_delivered"]
    assert len(d["zeta_model"]) == len(d["zeta_delivered"]) == len(d["frequency_hz"]) == 3
    # fe's damped eigenvalues are the model's Rayleigh ratios; Newmark at the paper's 0.01 s
    # delivers less at the higher modes (period elongation and the trapezoidal decay)
    assert d["zeta_delivered"][0] == pytest.approx(d["zeta_model"][0], rel=0.05)
    assert d["zeta_delivered"][2] < 0.7 * d["zeta_model"][2]
    fine = json.loads(create("fe", robot).simulate(t_end=0.01, dt=1e-4).attrs["settings"])["damping_delivered"]
    np.testing.assert_allclose(fine["zeta_delivered"], fine["zeta_model"], rtol=2e-3)


@pytest.mark.exudyn
def test_exudyn_damped_eigenvalues_are_the_model_rayleigh_ratios(robot):
    pytest.importorskip("exudyn")
    sim = create("exudyn", robot)
    w, z = sim.modal_damping(None, 3)
    np.testing.assert_allclose(z, sim.rayleigh_zeta(w), rtol=0.01)


# ---------------------------------------------------------------- progress and logging
def test_progress_is_plain_lines_when_stderr_is_not_a_terminal(capsys, tmp_path):
    rc = main(["simulate", "--t-end", "120", "--dt", "0.01", "--out", str(tmp_path / "r.nc")])
    err = capsys.readouterr().err
    assert rc == 0
    assert "\r" not in err                              # no bar in a log file
    assert "fe newmark: started (12000 steps)" in err and "12000 of 12000 steps done" in err


def test_progress_is_a_bar_on_a_terminal(monkeypatch):
    from flexchaos import progress
    monkeypatch.setattr(progress, "on_terminal", lambda: True)
    b = progress.bar(10, "x")
    assert type(b).__name__ == "_Bar"
    b.close()
    monkeypatch.setattr(progress, "on_terminal", lambda: False)
    assert type(progress.bar(10, "x")).__name__ == "_Phase"
    assert type(progress.bar(10, "x", enabled=False)).__name__ == "_Silent"


# ---------------------------------------------------------------- bench and calibrate
def test_bench_reports_an_internal_error_as_failed_never_skipped(monkeypatch, tmp_path):
    from flexchaos.validation import bench

    def broken(backend, options, spp):
        raise SimulationError("exudyn: sensor samples do not match the output grid")

    def refused(backend, options, spp):
        raise UnsupportedFeature("backend 'x' cannot build model 'y': it needs slider joints")
    monkeypatch.setitem(bench.RUNNERS, "cantilever", (broken, bench.cantilever_reference))
    runs = bench.run_case("cantilever", "fe", levels=[0])
    assert runs[0].failed and runs[0].skipped is None
    rows = bench.records("cantilever", runs, {"f1_hz": 1.0})
    assert rows[0]["failed"].startswith("exudyn: sensor samples") and "skipped" not in rows[0]
    assert "FAILED" in bench.format_table(rows) and "skipped" not in bench.format_table(rows)
    monkeypatch.setitem(bench.RUNNERS, "cantilever", (refused, bench.cantilever_reference))
    runs = bench.run_case("cantilever", "fe", levels=[0])
    assert runs[0].skipped and runs[0].failed is None
    monkeypatch.setitem(bench.RUNNERS, "cantilever", (broken, bench.cantilever_reference))
    assert main(["bench", "--case", "cantilever", "--backend", "fe", "--levels", "0", "--out", str(tmp_path)]) == 1


@pytest.mark.parametrize("backend", [b for b in BACKENDS if b != "exudyn"])
def test_calibrate_on_every_backend(backend):
    from flexchaos.validation.calibration import calibrate
    cal = calibrate(backend=backend, rtol=1e-6)
    assert cal.result_hz == pytest.approx(6.84, rel=1e-5) and 0.05 < cal.stiffness_factor < 0.1


def test_calibrate_refuses_a_backend_that_cannot_build_the_model():
    from flexchaos.validation.calibration import calibrate
    others = [b for b in BACKENDS if b != "fe"]
    if not others:
        pytest.skip("needs a backend without static initial states")
    m = load_model("controllable_robot").with_updates(solver={"initial_state": "static"})
    with pytest.raises(UnsupportedFeature, match="initial_state: static"):
        calibrate(m, backend=others[0])
