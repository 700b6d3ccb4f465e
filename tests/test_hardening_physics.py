"""Hardening, physics checks and divergence (issue 7, items 2 and 3).

Item 2: ``flexchaos simulate`` refuses, before any time step and without writing the output, an
unreachable trajectory, a joint leaving its range, an ill-conditioned (singular) Jacobian on the
path and a step too large for the explicit integrator, naming the time, joint or limit.
Item 3: every backend stops a blow-up with the simulated time and writes nothing; ``save``
refuses NaN/inf so no NaN reaches a result file; a sweep records a diverged point as failed
with its reason and goes on; a report with a diverging backend reports it as failed and keeps
the others, with no NaN in its summary or figures."""

from __future__ import annotations

import contextlib
import io
import json
import re

import numpy as np
import pytest
import xarray as xr
import yaml

from flexchaos.analysis.sweep import FailedPoint, run_sweep
from flexchaos.backends import unavailable_reason
from flexchaos.cli import main
from flexchaos.errors import SimulationError
from flexchaos.models import load_model
from flexchaos.models.loader import BUNDLED_DIR
from flexchaos.results import load, save

ROBOT = yaml.safe_load((BUNDLED_DIR / "controllable_robot.yaml").read_text())


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def _model(tmp_path, edit):
    d = json.loads(json.dumps(ROBOT))
    edit(d)
    p = tmp_path / "robot.yaml"
    p.write_text(yaml.safe_dump(d, sort_keys=False))
    return str(p)


def _sim_refused(tmp_path, argv, *expected, t_end="2"):
    out = tmp_path / "run.nc"
    rc, _, err = _run(["simulate", *argv, "--t-end", t_end, "--quiet", "--out", str(out)])
    assert rc == 2, err
    assert "Traceback" not in err and err.startswith("flexchaos: error: ")
    for e in expected:
        assert e in err, err
    assert not out.exists() and not list(tmp_path.glob(".run.nc.*"))
    return err


# ------------------------------------------------------------------------------- item 2
def test_unreachable_trajectory_refused_with_time(tmp_path):
    m = _model(tmp_path, lambda d: d["trajectory"].__setitem__("start", [1.5532, 0.0, 0.329]))
    _sim_refused(tmp_path, [m], "outside the workspace", "at t = 0 s", "wrist target (1.5532")


def test_joint_range_exceeded_refused_with_joint_limit_and_time(tmp_path):
    _sim_refused(tmp_path, ["--radius", "0.5"], "joint 2 leaves its range [20, 120] deg at t = 0.53 s",
                 "theta2 = 120.05")


def test_ill_conditioned_jacobian_on_the_path_refused_with_time_and_limit(tmp_path):
    # along the paper's circle cond(J) runs from 2.04 to 2.37 (3.46 at the upright test pose, so
    # the test pose is moved onto the path's start); a limit of 2.3 is crossed mid-path
    from flexchaos.models import load_model
    from flexchaos.models.motion import plan_motion
    theta0 = plan_motion(load_model("controllable_robot"), np.array([0.0]), exact=True).joints.theta[0, :5]

    def edit(d):
        d["ik"]["max_condition"] = 2.3
        d["test_pose"]["pose"]["theta"] = [float(v) for v in theta0]
    m = _model(tmp_path, edit)
    err = _sim_refused(tmp_path, [m], "singular Jacobian at t = ", "exceeds ik.max_condition = 2.3", t_end="4")
    t = float(err.split("at t = ")[1].split(" s")[0])
    assert 0.5 < t < 4.0                           # found on the path, not at the start


def test_rk4_step_too_large_refused_up_front_with_the_stable_step(tmp_path):
    err = _sim_refused(tmp_path, ["--method", "rk4", "--option", "rk4_max_substeps=1000"],
                       "rk4 needs a step of at most", "dt = 0.01 s", "limit 1e+03", "dt <= ")
    h = float(err.split("at most ")[1].split(" s")[0])
    assert 1e-7 < h < 1e-4


def test_validate_model_and_simulate_agree_on_a_bad_trajectory(tmp_path):
    m = _model(tmp_path, lambda d: d["trajectory"].__setitem__("radius", 0.5))
    rc, _, err = _run(["validate-model", m])
    assert rc == 2 and "joint 2 leaves its range [20, 120] deg" in err


# ------------------------------------------------------------------------------- item 3
BACKENDS = ["fe", "exudyn", "mujoco"]


@pytest.mark.parametrize("backend", BACKENDS)
def test_every_backend_stops_a_blow_up_with_the_simulated_time(tmp_path, backend):
    why = unavailable_reason(backend)
    if why:
        pytest.skip(why)
    out = tmp_path / "run.nc"
    out.write_bytes(b"an earlier result")               # must survive the failed run
    rc, _, err = _run(["simulate", "--backend", backend, "--option", "divergence_bound=1e-9", "--t-end", "0.2",
                       "--quiet", "--out", str(out)])
    assert rc == 2 and "Traceback" not in err
    assert f"{backend}: " in err and "at t = 0.01 s" in err and "nothing was written" in err, err
    assert out.read_bytes() == b"an earlier result"
    assert not list(tmp_path.glob(".run.nc.*"))


def test_mujoco_explicit_springs_with_a_too_large_step_are_refused_up_front(tmp_path):
    """The mujoco backend measures its step map before running: an explicit step beyond the
    stability limit is refused with the step and the spectral radius, and nothing is written
    (a blow-up during a run is a divergence with the time: tests/test_mujoco.py)."""
    why = unavailable_reason("mujoco")
    if why:
        pytest.skip(why)
    out = tmp_path / "run.nc"
    rc, _, err = _run(["simulate", "--backend", "mujoco", "--method", "implicitfast", "--option", "timestep=0.001",
                       "--t-end", "0.5", "--quiet", "--out", str(out)])
    assert rc == 2 and "internal step of 0.001 s" in err and "unstable step map (spectral radius" in err, err
    assert "Traceback" not in err
    assert not out.exists()


def _response(values):
    t = np.arange(len(values)) * 0.1
    return xr.Dataset({"x": ("time", np.asarray(values, float))}, coords={"time": t}, attrs={"backend": "test"})


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_no_nan_reaches_a_result_file(tmp_path, bad):
    p = tmp_path / "r.nc"
    save(_response([0.0, 1.0, 2.0]), p)
    before = p.read_bytes()
    with pytest.raises(SimulationError, match=r"non-finite x .* at time = 0.2"):
        save(_response([0.0, 1.0, bad, 3.0]), p)
    assert p.read_bytes() == before and not list(tmp_path.glob(".r.nc.*"))
    # a NaN in a coordinate too
    ds = _response([0.0, 1.0]).assign_coords(time=[0.0, np.nan])
    with pytest.raises(SimulationError, match="non-finite time"):
        save(ds, tmp_path / "c.nc")
    assert not (tmp_path / "c.nc").exists()


def diverging_point(params, seed):
    """A sweep point on fe whose run blows up when ``bound`` is tiny."""
    from flexchaos.backends import create
    sim = create("fe", "controllable_robot", divergence_bound=params["bound"])
    ds = sim.simulate(t_end=0.3)
    return {"rms_x": float(np.sqrt(np.mean(ds.x.values ** 2)))}


def test_a_sweep_records_a_diverged_point_as_failed_and_goes_on(tmp_path):
    params = [{"bound": 1.0}, {"bound": 1e-9}, {"bound": 1.0}]
    res = run_sweep(diverging_point, params, tmp_path, progress=False)
    assert isinstance(res[1], FailedPoint)
    assert res[1].error.startswith("DivergenceError: fe: the response blew up at t = 0.01 s")
    assert isinstance(res[0], dict) and isinstance(res[2], dict) and res[0] == res[2]
    rec = json.loads((tmp_path / "point_00001.json").read_text())
    assert rec["status"] == "failed" and "t = 0.01 s" in rec["error"]
    for f in tmp_path.glob("point_*.json"):
        assert "NaN" not in f.read_text() and "Infinity" not in f.read_text()


def test_report_with_a_diverging_backend_reports_it_and_keeps_the_others(tmp_path, monkeypatch):
    """A backend that blows up in the main run is listed as failed with its time; the report
    goes on with the others; no NaN in summary.json, report.md or index.html."""
    why = unavailable_reason("mujoco")
    if why:
        pytest.skip(why)
    from flexchaos.validation import report as rep

    from flexchaos.validation.report import pipeline
    real_create = pipeline.create

    def create(name, model, **opts):
        if name == "mujoco":
            opts["divergence_bound"] = 1e-9
        return real_create(name, model, **opts)

    monkeypatch.setattr(pipeline, "create", create)
    monkeypatch.setitem(rep.PRESETS, "tiny", rep.Preset.from_absolute(load_model("controllable_robot"),
        t_end=4.0, t_transient=1.0, radii=(0.05,), omegas=(1.5708,), n_poses=2, bif_freqs=(0.16,), bif_samples=1,
        benettin={"fe": {"dt": 1e-3, "t_transient": 0.5, "t_total": 1.0, "renorm_interval": 0.5},
                                           "other": {"dt": None, "t_transient": 0.5, "t_total": 1.0,
                                                     "renorm_interval": 0.5}},
        n_surrogates=9))
    S = rep.run_report("controllable_robot", backends=("fe", "mujoco"), preset="tiny", out=tmp_path)
    assert "mujoco" not in S["backends"] and "fe" in S["backends"]
    assert "the response run failed" in S["skipped"]["mujoco"] and "t = 0.01 s" in S["skipped"]["mujoco"]
    assert all(c["backend"] != "mujoco" for c in S["checks"])
    assert not (tmp_path / "mujoco_response.nc").exists()
    for f in ("summary.json", "report.md", "index.html"):
        text = re.sub(r"data:image/(png|gif);base64,[A-Za-z0-9+/=]+", "", (tmp_path / f).read_text())
        assert "NaN" not in text and "Infinity" not in text and "nan " not in text, f
    assert "the response run failed" in (tmp_path / "report.md").read_text()
    for f in tmp_path.glob("*.nc"):
        for v in load(f).data_vars.values():
            assert np.isfinite(v.values).all()


def test_report_with_a_diverging_sweep_point_shows_a_gap_and_the_reason(tmp_path, monkeypatch):
    from flexchaos.errors import DivergenceError
    from flexchaos.validation import report as rep
    from flexchaos.validation.report import tasks

    real = tasks.chaos_indicators

    def chaos(params, seed):
        if params.get("radius") == 0.06:
            raise DivergenceError("fe: the response blew up at t = 1.23 s (test)", t=1.23)
        return real(params, seed)

    monkeypatch.setattr(tasks, "chaos_indicators", chaos)
    monkeypatch.setitem(rep.PRESETS, "tiny", rep.Preset.from_absolute(load_model("controllable_robot"),
        t_end=4.0, t_transient=1.0, radii=(0.05, 0.06), omegas=(1.5708,), n_poses=2, bif_freqs=(0.16,), bif_samples=1,
        benettin={"fe": {"dt": 1e-3, "t_transient": 0.5, "t_total": 1.0, "renorm_interval": 0.5},
                                           "other": {"dt": None, "t_transient": 0.5, "t_total": 1.0,
                                                     "renorm_interval": 0.5}},
        n_surrogates=9))
    S = rep.run_report("controllable_robot", backends=("fe",), preset="tiny", out=tmp_path)
    sw = S["backends"]["fe"]["sweeps"]
    assert sw["mle_vs_R"]["x"][1] is None and sw["mle_vs_R"]["x"][0] is not None
    [f] = sw["failed_points"]
    assert f["sweep"] == "mle_R" and f["index"] == 1 and f["params"]["radius"] == 0.06
    assert "DivergenceError" in f["error"] and "t = 1.23 s" in f["error"]
    for name in ("report.md", "index.html"):
        text = re.sub(r"data:image/(png|gif);base64,[A-Za-z0-9+/=]+", "", (tmp_path / name).read_text())
        assert "Failed sweep point" in text and "t = 1.23 s" in text and "NaN" not in text
    assert (tmp_path / "figures" / "fig13_mle_R.png").is_file()
