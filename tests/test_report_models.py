"""Issue 25: ``flexchaos report`` on every model the format accepts, not only the paper's robot.

Every bundled model and a generated mechanism (a family seed no other test uses) gets a complete
report (index.html, report.md, summary.json) without a traceback, with the sections that apply
to it: the publication's sections only where the model declares the publication, the response
and the exponents only where it has a motion, the clearance section only with clearance joints;
every check carries its reference and its reason."""

from __future__ import annotations

import json
import re

import pytest
import yaml

from flexchaos.backends import unavailable_reason
from flexchaos.cli import main
from flexchaos.models import load_model
from flexchaos.models.loader import BUNDLED_DIR, bundled_models
from flexchaos.validation.report import plan, run_report

PAPER_ONLY = {"paper_style", "fig5", "fig5_window", "assumptions", "robot_clearance", "sensitivity"}
MODELS = [n for n in bundled_models() if n != "controllable_robot"]


def _checked(out, S, m):
    for f in ("index.html", "report.md", "summary.json"):
        assert (out / f).is_file(), f
    data = json.loads((out / "summary.json").read_text())
    assert data["model"] == m.name and data["model_hash"] == m.hash
    secs = set(data["sections"])
    assert not secs & PAPER_ONLY, secs & PAPER_ONLY           # no publication: none of its sections
    assert ("response" in secs) == (m.trajectory is not None)
    assert ("clearance" in secs) == (bool(m.clearance_joints()) and m.trajectory is not None)
    for c in data["checks"]:
        assert c["reason"] and c["reference"] == c["reference"] and c["tolerance"] > 0, c
    md = (out / "report.md").read_text()
    text = re.sub(r"data:image/(png|gif);base64,[A-Za-z0-9+/=]+", "", (out / "index.html").read_text())
    for page in (md, text):
        assert "the paper" not in page.lower() and not re.search(r"Figs?\. \d", page), m.name
        assert "NaN" not in page and "Traceback" not in page
    assert (out / "figures" / "linkage.png").is_file()
    return data


@pytest.mark.parametrize("name", MODELS)
def test_every_bundled_model_gets_a_report(name, tmp_path):
    """fe alone, the smoke preset (the engines' own runs: the slow test below)."""
    m = load_model(name)
    S = run_report(name, backends=("fe",), preset="smoke", out=tmp_path)
    data = _checked(tmp_path, S, m)
    refs = [c for c in data["checks"] if any(c["name"].endswith(f" vs {r.label}") for r in m.references)]
    assert len(refs) == sum(r.quantity in ("frequency_hz", "damping_ratio") for r in m.references)
    if m.trajectory is not None:
        assert (tmp_path / "fe_response.nc").is_file() and data["backends"]["fe"]["verdict"]["class"] in (
            "regular", "chaotic", "unstable", "undecided", "marginal")
    else:           # no motion: frequencies and shapes only, said so
        assert data["backends"]["fe"]["verdict"]["class"] == "no motion"
        assert "no trajectory" in (tmp_path / "report.md").read_text()


def test_a_model_without_references_says_its_checks_are_cross_backend_only(tmp_path):
    m = load_model("crank_rocker")
    assert not m.references
    S = run_report("crank_rocker", backends=("fe",), preset="smoke", out=tmp_path / "a")
    assert S["references"] == []
    assert "the model declares no references" in (tmp_path / "a" / "report.md").read_text()


def test_references_in_a_model_file_become_checks(tmp_path):
    """A reference written in the model file is a check per backend, with its own tolerance and
    reason; the model's hash does not change with it (no computed number does)."""
    data = yaml.safe_load((BUNDLED_DIR / "crank_rocker.yaml").read_text())
    data["references"] = [{"quantity": "frequency_hz", "mode": 1, "value": 15.0, "label": "a hammer test's 15.0 Hz",
                           "source": "made up for the test", "tolerance": {"rel": 0.001, "reason": "too tight"}},
                          {"quantity": "frequency_hz", "mode": 1, "value": 15.3, "label": "the design value 15.3 Hz",
                           "source": "made up for the test", "tolerance": {"rel": 0.01, "reason": "1 %: the design"}}]
    p = tmp_path / "my_fourbar.yaml"
    p.write_text(yaml.safe_dump(data))
    m = load_model(p)
    assert m.hash == load_model("crank_rocker").hash
    S = run_report(str(p), backends=("fe",), preset="smoke", out=tmp_path / "r")
    rows = {c["name"]: c for c in S["checks"] if c["name"].startswith("f1 at the test pose vs")}
    assert rows["f1 at the test pose vs a hammer test's 15.0 Hz"]["passed"] is False       # 15.30 Hz against 15.0
    assert rows["f1 at the test pose vs the design value 15.3 Hz"]["passed"] is True
    assert rows["f1 at the test pose vs the design value 15.3 Hz"]["reason"] == "1 %: the design"
    md = (tmp_path / "r" / "report.md").read_text()
    assert "made up for the test" in md and "FAIL" in md


def test_a_generated_mechanism_gets_a_report(tmp_path):
    """A family mechanism of a seed no other test uses, written to a file as a user would."""
    from flexchaos.validation.studies import family
    m = family.generate(seed=25, n=4)[3]
    p = tmp_path / f"{m.name}.yaml"
    p.write_text(yaml.safe_dump(m.model_dump(mode="json", exclude_none=True)))
    S = run_report(str(p), backends=("fe",), preset="smoke", out=tmp_path / "r")
    _checked(tmp_path / "r", S, load_model(p))


def test_presets_scale_with_the_models_motion():
    """A preset names no robot: its lengths follow the model's run, its grids the model's speed,
    its steps the model's dt; on the paper's robot they are the grids the report always had."""
    robot = plan(load_model("controllable_robot"), "quick")
    assert robot.t_end == 40.0 and robot.t_transient == 10.0 and robot.radii == (0.02, 0.05, 0.08, 0.11)
    assert robot.omegas == (0.5, 1.0, 1.5708, 2.0, 3.0) and robot.benettin["fe"]["dt"] == 1e-3
    cr = load_model("crank_rocker")
    p = plan(cr, "quick")
    assert p.t_end == cr.trajectory.t_end and p.radii == () and p.periodic
    assert p.omegas[2] == pytest.approx(cr.trajectory.omega, rel=1e-4)
    assert p.benettin["fe"]["dt"] == cr.solver.dt                     # below fe's 1e-3 s bound: the model's own
    assert p.stability["r_range"] is None and p.closure is None
    spin = plan(load_model("bench_spin_up"), "quick")                 # a spin-up is not periodic
    assert not spin.periodic and spin.omegas == () and spin.zero_one_periods == 0
    still = plan(load_model("cantilever"), "quick")
    assert not still.has_motion


def test_report_cli_on_a_bundled_model_exits_cleanly(tmp_path, capsys):
    rc = main(["report", "cantilever", "--backends", "fe", "--preset", "smoke", "--out", str(tmp_path)])
    assert rc == 0
    assert "checks passed" in capsys.readouterr().out


@pytest.mark.slow
@pytest.mark.parametrize("name", MODELS)
def test_every_bundled_model_on_every_backend(name, tmp_path):
    """Every installed backend, the smoke preset: the report completes, and the cross-backend
    agreement table gives every row its tolerance and reason (or says it has none)."""
    names = [b for b in ("fe", "exudyn", "mujoco") if not unavailable_reason(b)]
    m = load_model(name)
    S = run_report(name, backends=names, preset="smoke", out=tmp_path)
    data = _checked(tmp_path, S, m)
    if len(data["backends"]) >= 2:
        A = data["agreement"]
        assert A["rows"] and all((r["tolerance"] is None) == (r["passed"] is None) for r in A["rows"])
        assert all(r["reason"] for r in A["rows"] if r["tolerance"] is not None)


def test_report_refuses_a_misspelt_backend_and_preset_at_once(tmp_path, capsys):
    """Issue 28: an unknown backend name or preset is an error before any work (exit 2, one line),
    not a skipped backend after minutes; a known but uninstalled backend is still skipped."""
    rc = main(["report", "--backends", "fe,mujocoo", "--preset", "smoke", "--out", str(tmp_path / "a")])
    err = capsys.readouterr().err
    assert rc == 2 and "mujocoo" in err and "registered backends" in err and "Traceback" not in err
    assert not (tmp_path / "a").exists()
    rc = main(["report", "--backends", "fe", "--preset", "quik", "--out", str(tmp_path / "b")])
    assert rc == 2 and "unknown preset" in capsys.readouterr().err
    rc = main(["report", "--backends", "fe", "--out", str(tmp_path / "no" / "such" / "dir")])
    assert rc == 2 and not (tmp_path / "no").exists()


def test_free_journal_modes_are_left_out_of_the_frozen_pose_comparison():
    """A clearance pin leaves its journal free at a frozen pose: fe and exudyn report that motion as
    modes near 0 Hz, mujoco does not; the report compares the elastic modes (and a relative check
    against a zero never divides by it)."""
    import numpy as np
    import xarray as xr

    from flexchaos.validation.report.sections.modes import elastic_modes
    from flexchaos.validation.tolerances import Tolerance
    md = xr.Dataset({"frequency_hz": ("mode", np.array([1.7e-4, 2.2e-4, 17.8, 58.3]))})
    kept, dropped = elastic_modes(md, 2)
    assert list(kept.frequency_hz.values) == [17.8, 58.3] and dropped == [1.7e-4, 2.2e-4]
    kept, dropped = elastic_modes(xr.Dataset({"frequency_hz": ("mode", np.array([17.7, 58.3, 103.0]))}), 2)
    assert dropped == [] and kept.sizes["mode"] == 3
    assert Tolerance(rel=0.02).passed(0.0, 0.0) and not Tolerance(rel=0.02).passed(1e-3, 0.0)


def test_an_oversampled_record_is_strided_but_never_below_the_indicators_minimum():
    from flexchaos.validation.report.sections.exponents import MIN_SAMPLES, record_stride
    assert record_stride(load_model("controllable_robot")) == 1            # 400 samples per period
    cl = load_model("clearance_slider_crank")                              # 12 000 per revolution
    assert record_stride(cl) == 12 and record_stride(cl, 36000) == 12
    assert record_stride(cl, 3000) == 1 and record_stride(cl, 5 * MIN_SAMPLES) == 5


def test_records_of_a_fine_contact_step_stay_within_the_step_budget():
    """A clearance mechanism at a contact step on a slow crank: the once-per-period 0-1 record and
    the sweep points are capped (and say so) instead of running for hours; the paper's robot and
    the bundled clearance slider-crank keep every period the preset asks for."""
    from flexchaos.validation.report.sections.exponents import ZERO_ONE_STEP_BUDGET, zero_one_periods
    from flexchaos.validation.report.sections.sweeps import bif_samples
    for name in ("controllable_robot", "clearance_slider_crank"):
        m = load_model(name)
        assert zero_one_periods(m, plan(m, "quick")) == 1000
    data = yaml.safe_load((BUNDLED_DIR / "crank_rocker.yaml").read_text())
    data["solver"]["dt"] = 1e-5                                         # a contact step on a 0.67-s period
    m = load_model_data(data)
    P = plan(m, "quick")
    n = zero_one_periods(m, P)
    dof = 34
    assert n < 1000 and (n + 1) * 2 * 3.14159 / m.trajectory.omega / 1e-5 * dof <= ZERO_ONE_STEP_BUDGET
    assert min(bif_samples(P, f, 1e-5, dof) for f in P.bif_freqs) >= 3 and bif_samples(P, P.bif_freqs[0], 1e-5, dof) < 20


def load_model_data(data):
    from flexchaos.models.schema import RobotModel
    return RobotModel.model_validate(data)
