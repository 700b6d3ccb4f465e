"""The bench: references, the slider joint, reduced cases on every backend, the CLI."""

from __future__ import annotations

import json

import numpy as np
import pytest

from flexchaos import backends
from flexchaos.backends.base import Simulator, model_features
from flexchaos.errors import FlexchaosError, ModelError
from flexchaos.models import load_model
from flexchaos.models.linkage import Linkage
from flexchaos.models.loader import validate_model
from flexchaos.models.motion import plan_motion
from flexchaos.validation import bench as B
from flexchaos.validation.bench import reference as R

INSTALLED = [b for b in ("fe", "exudyn", "mujoco") if backends.unavailable_reason(b) is None]


# ---------------------------------------------------------------- references
@pytest.mark.parametrize("delta", sorted(R.WRIGHT_1982_FLAPWISE))
def test_rotating_reference_matches_wright_flapwise(delta):
    lam = float(R.rotating_beam_lambda(delta, chordwise=False)[0])
    assert abs(lam - R.WRIGHT_1982_FLAPWISE[delta]) < 6e-5      # their 4 decimals (±5e-5) + solver error


def test_rotating_reference_chordwise_is_flapwise_minus_softening_and_converged():
    assert abs(R.rotating_beam_lambda(0)[0] - B.BETA_L[0] ** 2) < 1e-7
    for d in (2, 4, 6, 10):
        c, f = R.rotating_beam_lambda(d)[0], R.rotating_beam_lambda(d, chordwise=False)[0]
        assert abs(c**2 - (f**2 - d**2)) < 1e-7 * f**2     # exact identity, up to eigh round-off (K ~ h^-4)
        assert abs(R.rotating_beam_lambda(d, n_el=20)[0] - c) < 1e-5 * c     # mesh-converged


def test_spin_up_reference_converged_in_modes():
    t, w6 = R.spin_up_reference(4.0, t_end=10.0, n_modes=6)
    _, w10 = R.spin_up_reference(4.0, t_end=10.0, n_modes=10)
    m6, m10 = R.minimum_with_time(t, w6), R.minimum_with_time(t, w10)
    assert m10[0] < -0.1                                   # the tip lags behind the hub (signed)
    assert abs(m6[0] - m10[0]) < 1e-4 * abs(m10[0]) and abs(m6[1] - m10[1]) < 1e-3


def test_fit_frequency_recovers_a_sinusoid_with_a_second_mode():
    t = np.linspace(0, 20, 4001)
    y = 0.01 * np.sin(3.3 * t + 0.4) + 1e-3 * np.sin(21.0 * t) + 0.002
    assert abs(B.fit_frequency(t, y, 3.0) - 3.3) < 1e-4


# ---------------------------------------------------------------- slider joint
def test_slider_crank_kinematics_match_the_closed_form():
    m = load_model("bench_slider_crank")
    t = np.linspace(0, m.trajectory.t_end, 801)
    mo = plan_motion(m, t)
    p, v, a = mo.linkage.point("rod_b.end")
    r, l, w = 0.15, 0.30, 150.0
    th = w * t
    root = np.sqrt(l**2 - (r * np.sin(th)) ** 2)
    x = r * np.cos(th) + root
    xd = -r * w * np.sin(th) - (r**2 * w * np.sin(th) * np.cos(th)) / root
    assert np.abs(p[:, 0] - x).max() < 1e-12 and np.abs(p[:, 1]).max() < 1e-12
    assert np.abs(v[:, 0] - xd).max() < 1e-9 * r * w
    assert np.abs(a[:, 1]).max() < 1e-9 * r * w**2          # stays on the axis in acceleration too
    mid, _, _ = mo.linkage.point("rod_a.end")
    assert np.allclose(mid, (mo.linkage.point("crank.end")[0] + p) / 2, atol=1e-12)


def test_slider_fields_are_validated():
    data = load_model("bench_slider_crank").model_dump()
    bad = json.loads(json.dumps(data))
    bad["linkage"]["joints"][3].pop("axis_deg")
    with pytest.raises(ModelError, match="axis_deg"):
        validate_model(bad)
    bad = json.loads(json.dumps(data))
    bad["linkage"]["joints"][1]["axis_deg"] = 0.0
    with pytest.raises(ModelError, match="only to slider"):
        validate_model(bad)
    m = validate_model(data)
    assert m.hinge_mass(m.linkage.joints[3]) == pytest.approx(0.03337772)
    assert Linkage(m).nq == 6                        # two bodies: the crank and the (two-member) rod


def test_backends_refuse_features_they_lack():
    m = load_model("bench_slider_crank")
    assert model_features(m) == {"slider", "rigid_members"}
    assert model_features(load_model("controllable_robot")) == set()

    class Plain(Simulator):
        name = "plain"

        def modes(self, pose=None, n=6):
            raise NotImplementedError

        def _simulate(self, settings, progress):
            raise NotImplementedError

    with pytest.raises(FlexchaosError, match="slider"):
        Plain(m)


# ---------------------------------------------------------------- reduced cases
# (level, tolerance): fe 8 quintic elements (5.6e-6 at 4, docs/fe.md); exudyn 8 cubic ANCF
# elements (f3 6e-4, exudyn probe notes); mujoco 16 hinge pieces (f3 -1.03 %, docs/mujoco.md)
CANTILEVER = {"fe": (1, 1e-5), "exudyn": (1, 1e-3), "mujoco": (2, 1.5e-2)}


@pytest.mark.parametrize("backend", INSTALLED)
def test_cantilever_case_on_every_backend(backend):
    level, tol = CANTILEVER[backend]
    runs = B.run_case("cantilever", backend, levels=[level])
    ref, _ = B.cantilever_reference()
    rows = B.records("cantilever", runs, ref)
    assert [r["quantity"] for r in rows] == ["f1_hz", "f2_hz", "f3_hz"]
    for r in rows:
        assert r["rel_error"] < tol, r


@pytest.mark.skipif("fe" not in INSTALLED, reason="fe backend not installed")
def test_fe_geometric_stiffness_on_the_rotating_beam():
    """δ = 4 lies above the non-rotating first frequency (λ = 3.516): the paper's KED model has
    only the centrifugal softening and diverges; with geometric stiffness it gives λ1."""
    lam = B.rotating_reference()[0]["lambda1_delta4"]
    plain, notes = B.run_rotating("fe", {"refine": 1}, 200, deltas=(4,))
    assert plain["lambda1_delta4"] is None and "diverged" in notes["lambda1_delta4"]
    gs, _ = B.run_rotating("fe+gs", {"refine": 1, "geometric_stiffness": True}, 200, deltas=(4,))
    assert abs(gs["lambda1_delta4"] - lam) < 1e-3 * lam


@pytest.mark.skipif("fe" not in INSTALLED, reason="fe backend not installed")
def test_fe_geometric_stiffness_leaves_the_robot_model_unchanged_at_rest_without_gravity():
    m = load_model("cantilever")
    a = backends.create("fe", m).modes(n=3).frequency_hz.values
    b = backends.create("fe", m, geometric_stiffness=True).modes(n=3).frequency_hz.values
    assert np.array_equal(a, b)                       # no loads, no axial force, no change


def test_cli_json_records(tmp_path, capsys):
    from flexchaos.cli import main
    assert main(["bench", "--case", "cantilever", "--backend", "fe", "--levels", "0", "--json",
                 "--out", str(tmp_path)]) == 0
    rows = json.loads(capsys.readouterr().out)
    assert len(rows) == 3
    for r in rows:
        assert {"case", "backend", "quantity", "value", "reference", "rel_error", "wall_s"} <= set(r)
        assert r["case"] == "cantilever" and r["backend"] == "fe" and r["wall_s"] > 0
    assert (tmp_path / "work_precision_cantilever.png").stat().st_size > 1000
    assert json.loads((tmp_path / "bench.json").read_text())["records"] == rows


def test_cli_unknown_case_is_a_clean_error(tmp_path, capsys):
    from flexchaos.cli import main
    assert main(["bench", "--case", "nope", "--out", str(tmp_path)]) == 2
    assert "unknown case" in capsys.readouterr().err


def test_clearance_case_backends_without_the_feature_are_skips():
    """A backend that does not declare clearance_joints is a skip naming the joint; any other
    error of a backend on this case is a failure (run_case's rule)."""
    lacking = [b for b in INSTALLED if "clearance_joints" not in backends.get(b).features]
    for b in lacking:
        runs = B.run_case("clearance_slider_crank", b)
        assert len(runs) == 1 and runs[0].failed is None
        assert "clearance" in runs[0].skipped and "slider" in runs[0].skipped
        rows = B.records("clearance_slider_crank", runs, {q: 0.0 for q in B.CLEARANCE_QUANTITIES})
        assert rows[0]["skipped"] and rows[0]["quantity"] is None
    assert B.CASE_LEVELS["clearance_slider_crank"].keys() == {"fe", "exudyn", "mujoco"}


# ---------------------------------------------------------------- full cases (slow)
@pytest.mark.slow
@pytest.mark.skipif("fe" not in INSTALLED, reason="fe backend not installed")
def test_spin_up_fe_diverges_without_and_matches_kane_with_geometric_stiffness():
    ref, _ = B.spin_up_reference()
    plain, notes = B.run_spin_up("fe", {"refine": 1}, 200)
    assert all(v is None for v in plain.values()) and all("diverged" in n for n in notes.values())
    gs, _ = B.run_spin_up("fe+gs", {"refine": 4, "geometric_stiffness": True}, 800)
    for q, v in ref.items():
        assert abs(gs[q] - v) < 5e-4 * abs(v), q          # measured <= 1.1e-4 at this level (docs/bench.md)


@pytest.mark.slow
@pytest.mark.skipif("exudyn" not in INSTALLED, reason="exudyn not installed")
def test_slider_crank_fe_geometric_stiffness_against_the_exudyn_reference():
    ref, _ = B.slider_crank_reference()
    gs, _ = B.run_slider_crank("fe+gs", {"refine": 1, "geometric_stiffness": True}, 200)
    plain, _ = B.run_slider_crank("fe", {"refine": 1}, 200)
    r = ref["mid_max_over_L"]
    assert abs(gs["mid_max_over_L"] - r) < 5e-3 * r        # measured 1.5e-3
    assert plain["mid_max_over_L"] > 1.15 * r               # KED without geometric stiffness: +22 %


@pytest.mark.slow
@pytest.mark.skipif("exudyn" not in INSTALLED, reason="exudyn not installed")
def test_rotating_beam_exudyn_finest_level():
    runs = B.run_case("rotating_beam", "exudyn", levels=[2])
    ref, _ = B.rotating_reference()
    for q, v in ref.items():
        assert abs(runs[0].values[q] - v) < 2e-3 * v, q     # measured <= 9.6e-4 (delta = 10)


def test_records_take_a_zero_reference():
    """The periodic clearance control has no impacts on the reference and the backends: the
    records give 0 for 0 against 0 (they divided by zero there, and the run was lost), no
    number for a nonzero value against 0; a configuration not run has no value."""
    assert B.rel_error(0.0, 0.0) == 0.0 and B.rel_error(0.5, 0.0) is None and B.rel_error(None, 0.0) is None
    run = B.Run("mujoco", 0, {})
    run.values, run.notes, run.wall_s = {"impacts_per_rev_periodic": 0.0, "mle_benettin_periodic": -350.0}, {}, 1.0
    rows = B.records("clearance_slider_crank", [run], {"impacts_per_rev_periodic": 0.0, "mle_benettin_periodic": -400.0,
                                                      "mle_benettin": 400.0})
    got = {r["quantity"]: r["rel_error"] for r in rows}
    assert got == {"impacts_per_rev_periodic": 0.0, "mle_benettin_periodic": pytest.approx(0.125), "mle_benettin": None}


def test_bench_config_is_refused_outside_the_clearance_case():
    with pytest.raises(FlexchaosError, match="only with --case clearance-slider-crank"):
        B.run_bench(["cantilever"], "fe", configs=["periodic"])
    with pytest.raises(FlexchaosError, match="unknown configuration 'both'"):
        B.run_bench(["clearance_slider_crank"], "fe", configs=["both"])


def test_the_table_prints_a_quantity_without_a_reference():
    """The periodic clearance control has no impacts on the reference, so its impact-velocity
    quantiles have no reference value (None): the text table shows "-" there instead of
    raising (it did, after the bench's JSON was written)."""
    rows = [{"case": "clearance", "backend": "fe", "quantity": "v_impact_p10_periodic", "value": 0.2,
             "reference": None, "rel_error": None, "wall_s": 1.0},
            {"case": "clearance", "backend": "fe", "quantity": "mle_benettin", "value": 416.0,
             "reference": 396.0, "rel_error": 0.05, "wall_s": 1.0}]
    lines = B.format_table(rows).splitlines()
    assert lines[1].split()[3:5] == ["0.2", "-"] and lines[2].split()[3:5] == ["416", "396"]
