"""Engine-native exports (issue 15): ``flexchaos export --backend mujoco|exudyn``, loaded back in
the engine alone and compared with the backend's frequencies."""

from __future__ import annotations

import contextlib
import io
import re
import runpy
import subprocess
import sys

import numpy as np
import pytest

from flexchaos.backends import create
from flexchaos.cli import main


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


def _mujoco_frequencies(m, n=6):
    """Undamped frequencies of a loaded MjModel without gravity, from the linearised step map at
    h = 1e-6 (s = log(z)/h), written here independently of the backend's code."""
    import mujoco
    m.opt.timestep, m.opt.gravity[:], m.dof_damping[:], m.tendon_damping[:] = 1e-6, 0.0, 0.0, 0.0
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    A = np.zeros((2 * m.nv + m.na, 2 * m.nv + m.na))
    mujoco.mjd_transitionFD(m, d, 1e-7, True, A, None, None, None)
    s = np.log(np.linalg.eigvals(A).astype(complex)) / m.opt.timestep
    w = np.abs(s)
    keep = (s.imag > 0) & (-s.real < 0.3 * w)        # oscillatory modes (not the servo/constraint ones)
    return np.sort(w[keep])[:n] / (2 * np.pi)


@pytest.mark.mujoco
@pytest.mark.parametrize("model, options", [("controllable_robot", []), ("cantilever", ["--option", "approximation=rod"])])
def test_mujoco_export_loads_and_has_the_backends_frequencies(model, options, tmp_path):
    mujoco = pytest.importorskip("mujoco")
    out = tmp_path / "robot.xml"
    rc, _, err = _run(["export", model, "--backend", "mujoco", *options, "--out", str(out)])
    assert rc == 0, err
    text = out.read_text()
    assert text.startswith("<!-- flexchaos export: model") and "<mujoco model=" in text
    m = mujoco.MjModel.from_xml_path(str(out))
    sim = create("mujoco", model, **({"approximation": "rod"} if options else {}))
    ref = sim.modes(n=4).frequency_hz.values
    f = _mujoco_frequencies(m, 4)
    # MJCF carries six significant digits: the frequencies agree to ~1e-6, far below any tolerance
    assert np.allclose(f, ref, rtol=1e-4), (f, ref)
    assert m.nu == 2 * len([j for j in sim.model.linkage.joints if j.type == "motor"])   # position + velocity servo
    if sim.approximation == "chain":
        # every piece drawn (MuJoCo's viewer showed an empty scene: ngeom was 0), visual only:
        # no collisions, and the bodies' mass and inertia those of the backend's own build
        from flexchaos.backends.mujoco.export import VISUAL_GROUP
        from flexchaos.models.motion import pose_motion
        b = sim.build(pose_motion(sim.model, None, sim.linkage))
        assert m.ngeom >= b.n_pieces > 0
        assert not m.geom_contype.any() and not m.geom_conaffinity.any() and (m.geom_group == VISUAL_GROUP).all()
        capsules = m.geom_type == mujoco.mjtGeom.mjGEOM_CAPSULE
        assert capsules.sum() == b.n_pieces and (m.geom_size[capsules, 0] > 0).all()
        assert np.allclose(m.body_mass, b.model.body_mass, rtol=1e-5)
        assert np.allclose(m.body_inertia, b.model.body_inertia, rtol=1e-5, atol=1e-12)


def _damped_modes(m, n=3):
    """(frequencies [Hz], damping ratios) of the first n oscillating modes of a loaded MjModel at
    its own integrator and step, gravity off: the damped eigenvalues z of its one-step map
    (``mjd_transitionFD``, valid here: the chain has no plastic state), s = log(z)/h, ζ = -Re s/|s|;
    written here independently of the backend's measurement."""
    import mujoco
    m.opt.gravity[:] = 0.0
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    A = np.zeros((2 * m.nv + m.na, 2 * m.nv + m.na))
    mujoco.mjd_transitionFD(m, d, 1e-6, True, A, None, None, None)
    s = np.log(np.linalg.eigvals(A).astype(complex)) / m.opt.timestep
    w = np.abs(s)
    keep = (s.imag > 0) & (-s.real < 0.3 * w)
    order = np.argsort(w[keep])[:n]
    return w[keep][order] / (2 * np.pi), (-s.real / w)[keep][order]


@pytest.mark.mujoco
@pytest.mark.parametrize("model", ["controllable_robot", "crank_rocker"])
def test_mujoco_export_carries_the_models_damping(model, tmp_path):
    """The file alone damps like the backend: before, every dof_damping was 0 (the backend adds
    its Rayleigh forces in Python) and the robot's file gave zeta = 0.0106/0.0170/0.0706 (the
    discrete integrator's own damping) against the backend's 0.0202/0.0155/0.0219. Also checks
    that ``--backend`` defaults to the one the extension names (.xml -> mujoco)."""
    mujoco = pytest.importorskip("mujoco")
    from flexchaos.backends.mujoco.simulator import DAMPING_TOLERANCE
    out = tmp_path / "robot.xml"
    rc, _, err = _run(["export", model, "--out", str(out)])
    assert rc == 0, err
    text = out.read_text()
    m = mujoco.MjModel.from_xml_path(str(out))
    f, zeta = _damped_modes(m)
    sim = create("mujoco", model)
    w_b, zeta_b = sim.modal_damping(None)
    assert np.allclose(f, w_b / (2 * np.pi), rtol=1e-3), (f, w_b / (2 * np.pi))
    # Tolerance: DAMPING_TOLERANCE (5 % of the ratio + 1e-4), the one the backend's own runs are
    # held to against the model's Rayleigh ratios; the file's step is chosen by the same rule, and
    # the backend's modal damping (at 1e-5 s) is the model's to 0.1 %. Without the mass part
    # (alpha M: 86 % of the robot's first ratio) or with the integrator's own damping the file
    # misses it by far more (0.0106 against 0.0202 before).
    tol = DAMPING_TOLERANCE["rel"] * zeta_b + DAMPING_TOLERANCE["abs"]
    assert (np.abs(zeta - zeta_b) <= tol).all(), (zeta, zeta_b)
    # the stiffness part is native joint damping (beta - h) k on every spring
    h = m.opt.timestep
    springs = m.jnt_stiffness > 0
    assert np.allclose(m.dof_damping[m.jnt_dofadr[springs]], max(sim.beta - h, 0.0) * m.jnt_stiffness[springs],
                       rtol=1e-5)
    assert m.ntendon > 0 and (m.tendon_damping > 0).all()          # the mass part: alpha M as tendons
    # the header states the ratios measured when exporting, beside the backend's: the same numbers
    head = text[:text.index("-->")]
    stated = [float(x) for x in re.findall(r"Hz   file ([0-9.]+)   backend", head)]
    backend = [float(x) for x in re.findall(r"   backend ([0-9.]+)   difference", head)]
    assert len(stated) == 3 and "Not represented:" in head and "Largest difference from the backend" in head
    # the export measures with the backend's K-step map at FD_EPS = 1e-5, this test with one step
    # at 1e-6: they agreed to 0.05 % on these models; the header prints 5 decimals
    assert np.allclose(stated, zeta, rtol=0.01, atol=5e-6), (stated, zeta)
    assert np.allclose(backend, zeta_b, rtol=0, atol=5e-6), (backend, zeta_b)


@pytest.mark.exudyn
@pytest.mark.parametrize("model", ["controllable_robot", "bench_slider_crank"])
def test_exudyn_export_is_a_script_that_builds_the_same_system(model, tmp_path):
    pytest.importorskip("exudyn")
    out = tmp_path / "robot.py"
    rc, _, err = _run(["export", model, "--backend", "exudyn", "--out", str(out)])
    assert rc == 0, err
    text = out.read_text()
    assert "flexchaos" not in "".join(l for l in text.splitlines() if l.startswith(("import", "from")))
    ref = create("exudyn", model).modes(n=4).frequency_hz.values
    ns = runpy.run_path(str(out), run_name="exported")
    SC, mbs = ns["build"]()
    assert np.allclose(ns["frequencies"](mbs, 4), ref, rtol=1e-9)   # numbers written in full precision
    assert ns["simulate"](mbs, t_end=0.02, dt=1e-3)                   # the damped system integrates
    # run as a script in a fresh interpreter (no flexchaos on the path): prints the frequencies
    r = subprocess.run([sys.executable, "-I", str(out)], capture_output=True, text=True, timeout=120, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert np.allclose([float(v) for v in r.stdout.split()][:4], ref, rtol=1e-5)


@pytest.mark.exudyn
def test_exudyn_export_at_another_pose(tmp_path):
    pytest.importorskip("exudyn")
    out = tmp_path / "p.py"
    # no --backend: the .py extension names exudyn
    assert _run(["export", "--pose", "[0, 1.3, -0.5, 0, 0]", "--out", str(out)])[0] == 0
    ns = runpy.run_path(str(out), run_name="exported")
    ref = create("exudyn", "controllable_robot").modes([0, 1.3, -0.5, 0, 0], n=3).frequency_hz.values
    test_pose = create("exudyn", "controllable_robot").modes(n=1).frequency_hz.values[0]
    f = ns["frequencies"](ns["build"]()[1], 3)
    assert np.allclose(f, ref, rtol=1e-9) and abs(f[0] - test_pose) > 1e-3


@pytest.mark.parametrize("argv, expected", [
    (["export", "--backend", "fe", "--out", "r.xml"], "--backend 'fe': nothing to export"),
    (["export", "--backend", "mujoco", "--out", "r.py"], "--out r.py: an export for mujoco is a .xml file"),
    (["export", "--backend", "exudyn", "--out", "r.xml"], "--out r.xml: an export for exudyn is a .py file"),
    (["export", "--backend", "mujoco", "--pose", "[1]", "--out", "r.xml"], "--pose: needs 5 or 6 joint angles, got 1"),
    # no --backend: the extension must name one (it was "fe: nothing to export")
    (["export", "--out", "r.txt"], "--out r.txt: the extension '.txt' names no backend and --backend is not given; "
                                   "engine-native exports: .xml -> mujoco, .py -> exudyn"),
    (["export", "--out", "robot"], "--out robot: a file name without extension names no backend"),
    (["export", "--backend", "mujocoo", "--out", "r.xml"], "unknown backend 'mujocoo'; registered backends: fe, exudyn, mujoco"),
    (["export", "--out", "no/such/dir/r.xml"], "--out no/such/dir/r.xml: the folder no/such/dir does not exist"),
])
def test_export_bad_input(argv, expected, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, _, err = _run(argv)
    assert rc == 2 and expected in err and "Traceback" not in err
    assert not (tmp_path / "no").exists()


@pytest.mark.mujoco
def test_the_report_writes_the_engine_files_and_links_them_from_the_linkage_caption(tmp_path, fe_robot):
    mujoco = pytest.importorskip("mujoco")
    from flexchaos.validation.report.page import captions
    from flexchaos.validation.report.sections.mechanism import exports as _exports
    (tmp_path / "figures").mkdir()
    files = _exports({"fe": fe_robot, "mujoco": create("mujoco", fe_robot.model)}, tmp_path)
    assert files == {"mujoco": "mujoco_model.xml"}                   # fe has no engine of its own
    assert mujoco.MjModel.from_xml_path(str(tmp_path / "mujoco_model.xml")).nu == 4
    (tmp_path / "figures" / "linkage.png").write_bytes(b"")
    S = {"model": "controllable_robot", "model_hash": "x", "backends": {"fe": {}, "mujoco": {}}, "exports": files,
         "paper": {}}                  # the model reproduces the publication: its figure labels
    [(_, label, _, text, links, what)] = captions(S, {"linkage": [tmp_path / "figures" / "linkage.png"]}, tmp_path)
    assert label == "Figs. 1-2" and links == ["mujoco_model.xml"] and what == "Engine files"
    del S["paper"]                     # a model without it: no paper labels
    [(_, label, _, text, links, what)] = captions(S, {"linkage": [tmp_path / "figures" / "linkage.png"]}, tmp_path)
    assert label == "" and "paper" not in text and links == ["mujoco_model.xml"]
