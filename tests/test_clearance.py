"""Clearance joints (issue 13): the model format, the up-front refusal by backends that do not
build them, the benchmark model, and the engine-neutral contact-force law."""

from __future__ import annotations

import copy

import pytest
import yaml

from flexchaos import backends
from flexchaos.backends.base import Simulator, model_features
from flexchaos.cli import main
from flexchaos.errors import ModelError, SimulationError, UnsupportedFeature
from flexchaos.models import load_model
from flexchaos.models.loader import BUNDLED_DIR, validate_model
from flexchaos.results import load, save, settings_of

INSTALLED = [b for b in ("fe", "exudyn", "mujoco") if backends.unavailable_reason(b) is None]
SLIDER = 2          # index of the slider joint (the clearance joint) in clearance_slider_crank


def bench_data():
    return yaml.safe_load((BUNDLED_DIR / "clearance_slider_crank.yaml").read_text())


def problems_of(data):
    with pytest.raises(ModelError) as ei:
        validate_model(data, source="c.yaml")
    return dict(ei.value.problems)


# ---------------------------------------------------------------- the format
def test_the_benchmark_model_loads_with_its_clearance():
    m = load_model("clearance_slider_crank")
    (j,) = m.clearance_joints()
    assert j.name == "slider" and j.type == "slider"
    c = j.clearance
    assert (c.radial, c.exponent, c.restitution, c.friction, c.law) == (5e-4, 1.5, 0.9, 0.0, "lankarani_nikravesh")
    assert m.hinge_mass(j) == 0.14
    assert model_features(m) == {"slider", "rigid_members", "clearance_joints"}


def test_a_model_without_clearances_dumps_and_hashes_as_before():
    """No ``clearance`` key appears in the dump of an ideal model, so its content hash is the one
    computed before clearances existed; a clearance changes the hash."""
    robot = load_model("controllable_robot")
    assert all("clearance" not in j for j in robot.model_dump(mode="json")["linkage"]["joints"])
    assert robot.clearance_joints() == [] and "clearance_joints" not in model_features(robot)
    data = robot.model_dump(mode="json")
    data["linkage"]["joints"][0]["clearance"] = None          # an explicit null is an ideal joint too
    assert validate_model(data).hash == robot.hash
    pin = next(i for i, j in enumerate(data["linkage"]["joints"]) if j["type"] == "pin")
    data["linkage"]["joints"][pin]["clearance"] = {"radial": 1e-4, "stiffness": 1e9, "restitution": 0.9}
    loose = validate_model(data)
    assert loose.hash != robot.hash and [j.name for j in loose.clearance_joints()] == [data["linkage"]["joints"][pin]["name"]]
    assert loose.clearance_joints()[0].clearance.exponent == 1.5     # the defaults: Hertz, frictionless
    assert loose.clearance_joints()[0].clearance.friction == 0.0


WRONG = [  # (clearance field, value, expected message)
    ("radial", -1e-3, "must be > 0, got -0.001"),
    ("radial", float("nan"), "must be a finite number"),
    ("stiffness", 0.0, "must be > 0, got 0.0"),
    ("exponent", 0.5, "must be >= 1, got 0.5"),
    ("restitution", 1.2, "must be <= 1, got 1.2"),
    ("restitution", 0.0, "must be > 0, got 0.0"),
    ("friction", -0.1, "must be >= 0, got -0.1"),
    ("friction", 1.5, "must be <= 1, got 1.5"),
    ("friction_velocity", 0.0, "must be > 0, got 0.0"),
    ("law", "hertz", "must be one of"),
    ("stiffness", "stiff", "must be a number, got 'stiff'"),
]


@pytest.mark.parametrize("field, value, expected", WRONG)
def test_a_wrong_clearance_value_is_named_with_its_field_path(field, value, expected):
    d = bench_data()
    d["linkage"]["joints"][SLIDER]["clearance"][field] = value
    probs = problems_of(d)
    path = f"linkage.joints[{SLIDER}].clearance.{field}"
    assert path in probs and expected in probs[path], probs


def test_every_wrong_clearance_value_is_named_at_once():
    d = bench_data()
    c = d["linkage"]["joints"][SLIDER]["clearance"]
    c.update(radial=-1.0, restitution=2.0, friction=-1.0, colour="red")
    del c["stiffness"]
    probs = problems_of(d)
    base = f"linkage.joints[{SLIDER}].clearance"
    assert {f"{base}.radial", f"{base}.restitution", f"{base}.friction", f"{base}.stiffness", base} <= set(probs), probs
    assert probs[f"{base}.stiffness"] == "required field missing"
    assert probs[base] == "unknown key 'colour'"


def test_clearance_cross_field_rules_name_their_field():
    d = bench_data()
    c = d["linkage"]["joints"][SLIDER]["clearance"]
    c["friction"] = 0.2
    del c["journal_radius"]
    probs = problems_of(d)
    assert "needs 'journal_radius'" in probs[f"linkage.joints[{SLIDER}].clearance.journal_radius"]
    d = bench_data()
    d["linkage"]["joints"][0]["clearance"] = copy.deepcopy(d["linkage"]["joints"][SLIDER]["clearance"])
    probs = problems_of(d)
    assert "only to pin and slider joints, not 'motor'" in probs["linkage.joints[0].clearance"]
    d = bench_data()
    d["linkage"]["joints"][SLIDER]["bearing_mass"] = 0.0
    probs = problems_of(d)
    assert "its block (the bearing) needs a mass > 0, got 0 kg" in probs[f"linkage.joints[{SLIDER}].bearing_mass"]


def test_validate_model_cli_lists_the_clearances(capsys):
    assert main(["validate-model", "clearance_slider_crank"]) == 0
    assert "clearance slider 0.0005 m" in capsys.readouterr().out
    assert main(["validate-model", "bench_slider_crank"]) == 0
    assert "clearance" not in capsys.readouterr().out


def test_validate_model_cli_names_a_wrong_clearance_and_exits_2(tmp_path, capsys):
    d = bench_data()
    d["linkage"]["joints"][SLIDER]["clearance"]["restitution"] = 1.5
    p = tmp_path / "c.yaml"
    p.write_text(yaml.safe_dump(d, sort_keys=False))
    assert main(["validate-model", str(p)]) == 2
    err = capsys.readouterr().err
    assert f"linkage.joints[{SLIDER}].clearance.restitution: must be <= 1, got 1.5" in err and "Traceback" not in err


# ---------------------------------------------------------------- backends refuse up front
def test_which_backends_declare_clearance_joints():
    for name in INSTALLED:
        assert "clearance_joints" in backends.get(name).features


class Ideal(Simulator):
    """A backend that builds ideal joints only."""
    name = "ideal"
    features = frozenset({"slider", "rigid_members"})

    def modes(self, pose=None, n=6):
        raise NotImplementedError

    def _simulate(self, settings, progress):
        raise NotImplementedError


def test_a_backend_without_the_feature_refuses_a_clearance_naming_the_joint():
    with pytest.raises(UnsupportedFeature, match=r"joint 'slider': radial clearance 0.0005 m"):
        Ideal(load_model("clearance_slider_crank"))
    # a clearance in a plain pin of a model the backend otherwise builds
    d = load_model("bench_slider_crank").model_dump(mode="json")
    d["linkage"]["joints"][1]["clearance"] = {"radial": 2e-4, "stiffness": 1e10, "restitution": 0.8}
    with pytest.raises(UnsupportedFeature, match=r"joint 'crank_pin': radial clearance 0.0002 m") as ei:
        Ideal(validate_model(d))
    assert "backend 'ideal' cannot build" in str(ei.value)


def test_a_backend_that_declares_clearance_joints_is_let_through():
    class Declares(Simulator):
        name = "declares"
        features = frozenset({"slider", "rigid_members", "clearance_joints"})

        def modes(self, pose=None, n=6):
            raise NotImplementedError

        def _simulate(self, settings, progress):
            raise NotImplementedError

    assert Declares(load_model("clearance_slider_crank")).model.name == "clearance_slider_crank"


def test_cli_refusal_is_a_clean_error(capsys, tmp_path):
    # fe builds an unclamped rigid member only with a clearance joint on it: the benchmark's rigid
    # rod with an ideal slider is refused
    d = bench_data()
    d["linkage"]["joints"][SLIDER].pop("clearance")
    path = tmp_path / "ideal_rigid.yaml"
    path.write_text(yaml.safe_dump(d))
    assert main(["modes", str(path), "--backend", "fe"]) == 2
    err = capsys.readouterr().err
    assert "rigid member 'rod' must be clamped to a motor" in err and "Traceback" not in err


# ---------------------------------------------------------------- the contact-force law
from flexchaos.backends.contact import APPROACH_FLOOR, ContactLaw, approach_velocity  # noqa: E402

import numpy as np  # noqa: E402


def law(**kw):
    base = dict(radial=5e-4, stiffness=1e10, exponent=1.5, restitution=0.9, friction=0.2,
                friction_velocity=1e-3, journal_radius=0.01)
    base.update(kw)
    return ContactLaw(**base)


def test_the_law_takes_the_model_clearance():
    c = load_model("clearance_slider_crank").clearance_joints()[0].clearance
    L = ContactLaw.from_clearance(c)
    assert (L.radial, L.stiffness, L.restitution, L.journal_radius) == (5e-4, 6.95e10, 0.9, 0.01)
    assert L.hysteresis == pytest.approx(0.75 * (1 - 0.81))
    assert law(law="flores", restitution=0.5).hysteresis == pytest.approx(1.6)


@pytest.mark.parametrize("e, edot", [((0.0, 0.0), (3.0, -1.0)), ((3e-4, -3.9e-4), (-2.0, 5.0)),
                                     ((5e-4 - 1e-12, 0.0), (10.0, 0.0))])
def test_no_force_inside_the_clearance(e, edot):
    p = law().pin(e, edot, approach=1.0, omega_journal=50.0, omega_bearing=-20.0)
    assert not p.in_contact and p.normal == 0.0
    for a in (p.force, p.torque, p.dforce_de, p.dforce_dedot, p.dforce_domega, p.dtorque_de, p.dtorque_dedot,
              p.dtorque_domega):
        assert not np.any(a)


def test_the_force_is_continuous_at_contact():
    """Along a ray through the wall the force grows from 0 like K δ^1.5 (1 + χ δ̇/v⁻) for any
    approach rate: no jump at δ = 0 (the continuous-contact model's point)."""
    L = law(friction=0.0)
    n = np.array([0.6, 0.8])
    for rate in (0.0, 0.5, 5.0):
        for eps in (1e-9, 1e-12, 1e-15):
            p = L.pin((L.radial + eps) * n, rate * n, approach=max(rate, 0.5))
            bound = L.stiffness * eps ** 1.5 * (1 + L.hysteresis * rate / max(rate, 0.5))
            assert 0 < p.normal <= bound * (1 + 1e-9) and np.allclose(p.force, -p.normal * n, rtol=1e-12, atol=0)
        assert L.pin((L.radial - 1e-15) * n, rate * n, approach=1.0).normal == 0.0


def test_no_adhesion_and_the_approach_floor():
    L = law(friction=0.0)
    assert L.normal_force(1e-6, -10.0, approach=1.0) == (0.0, 0.0, 0.0)      # fast separation: F = 0, not < 0
    f0, _, _ = L.normal_force(1e-6, 1e-3, approach=0.0)
    f1, _, _ = L.normal_force(1e-6, 1e-3, approach=APPROACH_FLOOR)
    assert np.isfinite(f0) and f0 == f1


def _fd(fun, x, h):
    cols = []
    for k in range(len(x)):
        dx = np.zeros(len(x))
        dx[k] = h[k]
        cols.append((fun(x + dx) - fun(x - dx)) / (2 * h[k]))
    return np.array(cols).T


@pytest.mark.parametrize("slip_regime", ["sliding", "regularised"])
def test_jacobian_matches_finite_differences(slip_regime):
    L = law(law="flores", restitution=0.7)
    e0 = (L.radial + 2e-6) * np.array([np.cos(0.7), np.sin(0.7)])
    if slip_regime == "sliding":
        ed0, om = np.array([0.3, -1.2]), np.array([40.0, -15.0])
    else:                                                # |v_t| < v_reg: the linear friction ramp
        t = np.array([-np.sin(0.7), np.cos(0.7)])
        ed0, om = 0.05 * np.array([np.cos(0.7), np.sin(0.7)]) + 2e-4 * t, np.array([0.0, 0.0])
    p = L.pin(e0, ed0, 0.4, *om)
    assert p.in_contact and p.normal > 0
    assert (abs(p.slip) < L.friction_velocity) == (slip_regime == "regularised")

    def out(e=e0, ed=ed0, w=om):
        q = L.pin(e, ed, 0.4, *w)
        return np.concatenate([q.force, q.torque])

    J_e = _fd(lambda x: out(e=x), e0, [1e-10, 1e-10])
    J_ed = _fd(lambda x: out(ed=x), ed0, [1e-7, 1e-7])
    J_w = _fd(lambda x: out(w=x), om, [1e-5, 1e-5])
    for exact, fd in ((np.vstack([p.dforce_de, p.dtorque_de]), J_e), (np.vstack([p.dforce_dedot, p.dtorque_dedot]), J_ed),
                      (np.vstack([p.dforce_domega, p.dtorque_domega]), J_w)):
        assert np.allclose(exact, fd, rtol=2e-5, atol=1e-6 * np.abs(fd).max()), (exact, fd)


def test_friction_opposes_slip_and_balances_the_moments():
    L = law(friction=0.3)
    n = np.array([1.0, 0.0])
    p = L.pin((L.radial + 1e-6) * n, (0.0, 2.0), approach=1.0)        # journal slides along +t = +y
    assert p.slip == pytest.approx(2.0) and p.force[1] == pytest.approx(-0.3 * p.normal)
    assert p.torque[0] == pytest.approx(-L.journal_radius * 0.3 * p.normal)
    assert p.torque[1] == pytest.approx((L.journal_radius + L.radial) * 0.3 * p.normal)
    q = L.pin((L.radial + 1e-6) * n, (0.0, 0.0), approach=1.0, omega_journal=-2.0 / L.journal_radius)
    assert q.slip == pytest.approx(-2.0) and q.force[1] == pytest.approx(0.3 * q.normal)     # rolling back: friction reversed


def _impact(L: ContactLaw, v0: float, m: float, steps: int = 1500):
    """One impact of a point mass m on the wall, normal approach at v0, RK4 on the normal law with
    the approach velocity kept by approach_velocity; returns (exit speed / v0, dissipated work /
    lost kinetic energy)."""
    dmax = (5 * m * v0**2 / (4 * L.stiffness)) ** 0.4          # Hertz: the undamped peak penetration
    dt = 3.5 * dmax / v0 / steps                                # the contact lasts about 2.94 dmax/v0
    x, v, vm, hit, work = -dt * v0 * 0.37, v0, 0.0, False, 0.0  # start just outside, mid-step crossing

    def acc(x, v):
        return -L.normal_force(x, v, vm)[0] / m

    while True:
        k1x, k1v = v, acc(x, v)
        k2x, k2v = v + dt / 2 * k1v, acc(x + dt / 2 * k1x, v + dt / 2 * k1v)
        k3x, k3v = v + dt / 2 * k2v, acc(x + dt / 2 * k2x, v + dt / 2 * k2v)
        k4x, k4v = v + dt * k3v, acc(x + dt * k3x, v + dt * k3v)
        xn = x + dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x)
        vn = v + dt / 6 * (k1v + 2 * k2v + 2 * k3v + k4v)
        # the work of the damping part of the force (trapezoid): F_n - K δ^n times δ̇
        fd = [(L.normal_force(y, u, vm)[0] - (L.stiffness * y**1.5 if y > 0 else 0.0)) * u for y, u in ((x, v), (xn, vn))]
        vm = approach_velocity(x, xn, v, vn, vm)
        work += 0.5 * dt * (fd[0] + fd[1])
        x, v = xn, vn
        hit = hit or x > 0
        if hit and x < 0:
            return -v / v0, work / (0.5 * m * (v0**2 - v**2))


# the law's own accuracy on one impact: Lankarani-Nikravesh is derived for c_r -> 1 and
# over-predicts the restitution as c_r falls (realised here: 0.99 -> 0.9901, 0.95 -> 0.9535,
# 0.9 -> 0.9131); Flores et al. 2011 fit the whole range and under-predict slightly (0.9 -> 0.8939,
# 0.7 -> 0.6830, 0.5 -> 0.4703). Bounds on |c_realised - c_r| hold each law to about 1.5x
# its deviation here (a change of the law or of its χ breaks them); LN's bias direction is below.
IMPACT = [("lankarani_nikravesh", 0.99, 5e-4), ("lankarani_nikravesh", 0.95, 5e-3),
          ("lankarani_nikravesh", 0.9, 0.02), ("flores", 0.9, 0.01), ("flores", 0.7, 0.025), ("flores", 0.5, 0.04)]


@pytest.mark.parametrize("name, cr, tol", IMPACT)
def test_one_impact_dissipates_what_the_restitution_says(name, cr, tol):
    L = law(law=name, restitution=cr, friction=0.0)
    c, balance = _impact(L, v0=1.0, m=0.5)
    assert abs(c - cr) < tol, c
    # the kinetic energy lost is the damping's work (trapezoid of its power: 0.7-1.8e-3 at 1500 steps)
    assert abs(balance - 1.0) < 5e-3
    # converged in the step (RK4 loses order at the δ^1.5 kink: 5e-6..1.5e-4 from 1500 to 3000 steps)
    c3, _ = _impact(L, v0=1.0, m=0.5, steps=3000)
    assert abs(c3 - c) < tol / 10
    # the realised restitution depends on c_r only (the law is scale-free): other stiffness, speed,
    # mass agree to the step error
    c2, _ = _impact(ContactLaw(radial=1e-4, stiffness=1e9, restitution=cr, law=name), v0=0.05, m=3.0)
    assert abs(c2 - c) < tol / 10


def test_lankarani_nikravesh_error_shrinks_as_restitution_tends_to_one():
    errs = [_impact(law(restitution=cr, friction=0.0), 1.0, 0.5)[0] - cr for cr in (0.8, 0.9, 0.95, 0.99)]
    assert all(a > b > 0 for a, b in zip(errs, errs[1:]))       # LN over-predicts the restitution, less near 1
    assert errs[-1] < 0.02 * (1 - 0.99)


def test_approach_velocity_is_the_rate_at_the_crossing():
    assert approach_velocity(-1e-6, 1e-6, 2.0, 1.0, 0.0) == pytest.approx(1.5)     # crossing mid-step
    assert approach_velocity(1e-6, 2e-6, 1.0, 0.5, 1.7) == 1.7                     # in contact: kept
    assert approach_velocity(1e-6, -1e-6, -1.0, -1.0, 1.7) == 0.0                  # separated


# ---------------------------------------------------------------- fe: clearance joints built
def _loose_slider_crank(radial, stiffness, restitution=0.9, joint=3, **solver):
    """bench_slider_crank (flexible rod, rigid crank) with a clearance in its slider pin (joint 3)
    or its crank pin (joint 1)."""
    d = load_model("bench_slider_crank").model_dump(mode="json")
    d["linkage"]["joints"][joint]["clearance"] = {"radial": radial, "stiffness": stiffness, "restitution": restitution}
    d["solver"].update(solver)
    return validate_model(d)


@pytest.fixture(scope="module", params=[3, 1], ids=["slider", "crank_pin"])
def fe_tight(request):
    """A tight, stiff clearance (1 µm, 1e12 N/m^1.5) over 0.002 s at dt = 2e-5 s, beside the ideal
    mechanism's run."""
    m = _loose_slider_crank(1e-6, 1e12, joint=request.param)
    ds = backends.create("fe", m).simulate(t_end=0.002, dt=2e-5)
    ideal = backends.create("fe", load_model("bench_slider_crank")).simulate(t_end=0.002, dt=2e-5)
    return ds, ideal


def test_fe_declares_clearance_joints_and_splits_the_pin():
    fe = backends.create("fe", _loose_slider_crank(5e-4, 1e10))
    ideal = backends.create("fe", load_model("bench_slider_crank"))
    assert "clearance_joints" in backends.get("fe").features
    # the rod end gains its coordinate normal to the axis, and the block one along it
    assert fe.n_dof == ideal.n_dof + 2 and fe.mesh.dof_labels[-1] == "slider:block"
    (c,) = fe.mesh.contacts
    assert c.joint == "slider" and c.block_mass == pytest.approx(0.03337772) and c.block == fe.n_dof - 1
    assert fe.mesh.lumped_mass.size == 0          # the block's mass is on the block, not on the rod end


def test_fe_a_clearance_pins_bearing_mass_goes_to_the_bearing_side():
    # a mesh check only: with the rod's middle joint a pin this linkage is never run
    d = load_model("bench_slider_crank").model_dump(mode="json")
    d["linkage"]["joints"][2] = {"name": "rod_mid", "type": "pin", "a": "rod_a.end", "b": "rod_b.start",
                                 "bearing_mass": 0.05,
                                 "clearance": {"radial": 1e-4, "stiffness": 1e10, "restitution": 0.9}}
    fe = backends.create("fe", validate_model(d))
    (c,) = fe.mesh.contacts
    k = list(fe.mesh.lumped_mass).index(0.05)
    assert fe.mesh.lumped_nodes[k] == fe.mesh.node_of("rod_b.start") != c.journal_node == fe.mesh.node_of("rod_a.end")
    assert set(c.journal) & set(c.bearing) == set() and min(c.journal.min(), c.bearing.min()) >= 0


def test_fe_tight_clearance_reproduces_the_ideal_slider(fe_tight):
    ds, ideal = fe_tight
    dmax = float(ds.contact_delta.max())
    assert 0 < dmax < 5e-6                                      # in contact, shallow
    diff = float(np.abs(ds.y - ideal.y).max())
    # the rod's midpoint moves off its ideal path by the order of the clearance plus the
    # penetration (measured 6.6e-7 m on a 8.1e-4 m deflection; 2.6e-7 m remain as c -> 0: the
    # substeps' interpolated poses against the ideal run's grid poses)
    assert diff < 3 * (1e-6 + dmax) and diff < 2e-3 * float(np.abs(ideal.y).max())


def test_fe_contact_quantities_in_the_response(fe_tight):
    ds, _ = fe_tight
    for v, unit in (("contact_ex", "m"), ("contact_ey", "m"), ("contact_delta", "m"), ("contact_fn", "N")):
        assert ds[v].dims == ("time", "clearance_joint") and ds[v].attrs["units"] == unit
    assert list(ds.clearance_joint.values) in (["slider"], ["crank_pin"])
    e = np.hypot(ds.contact_ex, ds.contact_ey).values[:, 0]
    delta, fn = ds.contact_delta.values[:, 0], ds.contact_fn.values[:, 0]
    assert np.allclose(e - 1e-6, delta, atol=1e-15)
    assert np.all(fn[delta <= 0] == 0) and np.all(fn >= 0) and fn.max() > 100
    assert fn[delta > 0].size > 0
    s = settings_of(ds)
    assert s["impacts"] >= 1 and s["newton_iterations"] > 0


def test_fe_contact_quantities_survive_a_netcdf_round_trip(fe_tight, tmp_path):
    ds, _ = fe_tight
    back = load(save(ds, tmp_path / "loose.nc"))
    assert list(back.clearance_joint.values) == list(ds.clearance_joint.values)
    assert np.array_equal(back.contact_fn.values, ds.contact_fn.values) and back.contact_fn.attrs["units"] == "N"


def test_fe_open_clearance_flies_and_hits():
    """0.5 mm, 7e10 N/m^1.5 (the benchmark's contact) on the flexible rod at 150 rad/s: the journal
    leaves the wall and comes back (free flight and impacts), penetrating far less than c."""
    ds = backends.create("fe", _loose_slider_crank(5e-4, 6.95e10)).simulate(t_end=0.004, dt=1e-5)
    delta, fn = ds.contact_delta.values[:, 0], ds.contact_fn.values[:, 0]
    assert (delta < 0).mean() > 0.05 and (delta > 0).any()
    assert delta.max() < 0.05 * 5e-4 and np.all(np.hypot(ds.contact_ex, ds.contact_ey).values < 5e-4 + delta.max() + 1e-12)


def test_fe_refuses_what_it_cannot_do_with_a_clearance():
    fe = backends.create("fe", _loose_slider_crank(5e-4, 1e10))
    with pytest.raises(UnsupportedFeature, match="newmark only"):
        fe.simulate(t_end=1e-4, dt=1e-5, method="rk4")
    with pytest.raises(UnsupportedFeature, match="newmark only"):
        fe.dynamical_system(t_end=1e-3, dt=1e-5, method="rk4")
    with pytest.raises(UnsupportedFeature, match="linear model"):
        fe.floquet()
    with pytest.raises(UnsupportedFeature, match="initial_state: static"):
        backends.create("fe", _loose_slider_crank(5e-4, 1e10, initial_state="static"))
    with pytest.raises(UnsupportedFeature, match="geometric_stiffness.*free journal \\(slider\\)"):
        backends.create("fe", _loose_slider_crank(5e-4, 1e10), geometric_stiffness=True)


def test_fe_friction_converges_through_slip_reversals():
    """Friction 0.1 on a 5 mm journal in the crank pin (the journal turns against the crank, the
    slip reverses): Newton with backtracking converges in about 3 iterations per (sub)step, as
    without friction (full Newton steps cycled across the friction law's kink before)."""
    d = load_model("bench_slider_crank").model_dump(mode="json")
    d["linkage"]["joints"][1]["clearance"] = {"radial": 5e-4, "stiffness": 6.95e10, "restitution": 0.9,
                                              "friction": 0.1, "journal_radius": 0.005}
    ds = backends.create("fe", validate_model(d)).simulate(t_end=0.002, dt=1e-5)
    s = settings_of(ds)
    solves = 200 + 7 * s["substepped_steps"]          # grid steps, and 8 substeps where a contact is on
    assert s["impacts"] >= 1 and s["newton_iterations"] < 5 * solves
    assert float(ds.contact_fn.max()) > 100


# ---------------------------------------------------------------- fe: the dynamical system
def test_fe_clearance_dynamical_system_is_the_simulation():
    """advance() from rest runs simulate()'s integrator: the same state to round-off, with the
    impacts' approach velocities carried in the state."""
    fe = backends.create("fe", _loose_slider_crank(5e-4, 6.95e10))
    ds = fe.simulate(t_end=0.002, dt=1e-5)
    system = fe.dynamical_system(t_end=0.003, dt=1e-5)
    n, nc = fe.n_dof, 1
    assert system.get_state().shape == (2 * n + nc + 1,)
    system.advance(0.002)
    s = system.get_state()
    assert s[-1] == pytest.approx(0.002)
    assert np.allclose(s[:n][fe.tool_dofs[1]], ds.y.values[-1], rtol=0, atol=1e-12)
    assert np.allclose(s[n:2 * n][fe.tool_dofs[1]], ds.vy.values[-1], rtol=0, atol=1e-9)
    delta, fn = system.contact()
    assert delta[0] == pytest.approx(float(ds.contact_delta.values[-1, 0]), abs=1e-12)
    assert (s[2 * n] > 0) == (delta[0] > 0)                # the approach velocity lives while in contact
    w, basis = system.state_weights(), system.perturbation_basis()
    assert np.all(w[2 * n:] == 0) and np.all(basis[2 * n:] == 0) and basis.shape == (2 * n + nc + 1, 2 * n)
    with pytest.raises(SimulationError, match="entries"):
        system.set_state(s[:-2])


def test_fe_clearance_dynamical_system_restarts_deterministically():
    fe = backends.create("fe", _loose_slider_crank(5e-4, 6.95e10))
    system = fe.dynamical_system(t_end=0.003, dt=1e-5)
    system.advance(0.001)
    s0 = system.get_state()
    system.advance(0.001)
    s1 = system.get_state()
    system.set_state(s0)
    system.advance(0.001)
    assert np.array_equal(system.get_state(), s1)


def test_benettin_runs_on_fe_with_a_clearance_and_keeps_the_reference():
    """Benettin's two trajectories on the rattling slider pin: a finite exponent, and the
    reference trajectory untouched by the perturbed one (its state equals plain advances over the
    same intervals: the contact memory is restored with the state)."""
    from flexchaos.analysis.benettin import benettin_lle
    fe = backends.create("fe", _loose_slider_crank(5e-4, 6.95e10))
    system = fe.dynamical_system(t_end=0.003, dt=1e-5)
    res = benettin_lle(system, d0=1e-9, renorm_interval=2e-4, n_renorm=5, t_transient=5e-4)
    assert np.isfinite(res.exponent) and res.used_basis and res.used_weights and res.log_stretch.size == 5
    plain = fe.dynamical_system(t_end=0.003, dt=1e-5)
    plain.advance(5e-4)
    for _ in range(5):
        plain.advance(2e-4)
    assert np.array_equal(system.get_state(), plain.get_state())


@pytest.mark.parametrize("joint, friction", [(3, 0.0), (1, 0.1)], ids=["slider", "crank_pin_friction"])
def test_fe_compiled_contact_loop_matches_the_python_loop(joint, friction):
    """The numba kernel (clearance_kernel.contact_newmark, without located contact starts) against
    ContactRun's Python loop on a short run with impacts and substeps (and friction with the journal's rotation on the crank
    pin): the same states to round-off, the same Newton iterations, substeps and impacts."""
    from flexchaos.backends.fe import clearance
    d = load_model("bench_slider_crank").model_dump(mode="json")
    d["linkage"]["joints"][joint]["clearance"] = {"radial": 5e-4, "stiffness": 6.95e10, "restitution": 0.9,
                                                  "friction": friction, **({"journal_radius": 0.005} if friction else {})}
    sim = backends.create("fe", validate_model(d))
    st = sim.run_settings(t_end=0.002, dt=1e-5)
    motion, phi, _, acc = sim.prepare(st)
    fast = clearance.integrate(sim, st, motion, phi, acc, compiled=True, locate=False)
    slow = clearance.integrate(sim, st, motion, phi, acc, compiled=False)
    for x, y in zip(fast[:3], slow[:3]):
        assert np.allclose(x, y, rtol=0, atol=1e-10 * np.abs(y).max())
    for x, y in zip(fast[3], slow[3]):                 # ex, ey, δ, F_n
        assert np.allclose(x, y, rtol=0, atol=1e-10 * np.abs(y).max())
    for key in ("substepped_steps", "newton_iterations", "impacts"):
        assert fast[5][key] == slow[5][key]
    assert fast[5]["impacts"] >= 1 and fast[5]["substepped_steps"] >= 10
    assert fast[5]["contact_loop"] == "compiled" and slow[5]["contact_loop"] == "python"
    assert fast[4].shape == (fast[5]["impacts"], 6) and slow[4] is None


def test_fe_impacts_are_listed_with_located_starts():
    """Every impact is a row (joint, located start, v⁻, peak F_n over the substeps, end, peak δ),
    in the response over the dimension ``impact``; the grid record's forces never exceed the
    impacts' peaks."""
    ds = backends.create("fe", _loose_slider_crank(5e-4, 6.95e10)).simulate(t_end=0.002, dt=1e-5)
    s = settings_of(ds)
    n = ds.sizes["impact"]
    assert n == s["impacts"] >= 3 and "located contact starts" in s["contact_integrator"]
    t0, t1 = ds.impact_time.values, ds.impact_end.values
    done = ds.impact_over.values == 1
    assert np.all(t1[~done] == s["t_end"])
    assert np.all(np.diff(t0) > 0) and np.all(t1[done] > t0[done]) and done[:-1].all()
    assert np.all(t1[done][:-1] < t0[1:][: done.sum() - 1])          # one impact ends before the next starts
    assert np.all(ds.impact_velocity > 0) and np.all(ds.impact_peak_force > 0) and np.all(ds.impact_peak_delta > 0)
    assert float(ds.contact_fn.max()) <= float(ds.impact_peak_force.max()) + 1e-9
    assert float(ds.contact_delta.max()) <= float(ds.impact_peak_delta.max()) + 1e-15
    assert set(ds.impact_joint.values) == {0} and ds.impact_peak_force.attrs["units"] == "N"


def test_fe_first_impacts_converge_as_the_step_shrinks():
    """The first impacts of the flexible-rod slider-crank (before the rattling gets sensitive):
    start, approach velocity and peak force converge to a fine-step run (6.25e-7 s) as dt
    shrinks; at 2.5e-6 s (the rod's highest mode, 37 kHz, resolved to ω h = 0.6) within 0.2 %
    on the first impact and 3 % on the third (the largest)."""
    sim = backends.create("fe", _loose_slider_crank(5e-4, 6.95e10))

    def first(dt):
        ds = sim.simulate(t_end=0.00062, dt=dt)
        assert (ds.impact_over.values[:3] == 1).all()         # the three are over
        return np.stack([ds.impact_time.values[:3], ds.impact_velocity.values[:3], ds.impact_peak_force.values[:3]])

    ref = first(6.25e-7)
    err = {dt: np.abs(first(dt) / ref - 1.0) for dt in (1e-5, 2.5e-6)}
    assert err[2.5e-6][:, 0].max() < 2e-3 and err[2.5e-6][:, 2].max() < 3e-2
    assert err[2.5e-6][1:, 0].max() < err[1e-5][1:, 0].max() and err[2.5e-6][2, 2] < err[1e-5][2, 2]


# ---------------------------------------------------------------- fe: the all-rigid benchmark
def test_fe_builds_the_rigid_benchmark_with_rigid_body_coordinates():
    """models/clearance_slider_crank.yaml: the rigid rod hinged on the (prescribed) crank pin gets
    one coordinate, its small rotation about the nominal motion; the block one along the axis."""
    fe = backends.create("fe", load_model("clearance_slider_crank"))
    assert fe.mesh.dof_labels == ["rod:rotation", "slider:block"]
    (b,) = fe.mesh.rigid_bodies
    assert b.member == "rod" and b.ref == "rod.start" and list(b.dofs) == [-1, -1, 0]
    M, K, _ = fe.matrices()
    # about the crank pin: J_c + m d^2 = 2.5e-4 + 0.21 * 0.06^2; the block 0.14 kg; no stiffness
    assert M[0, 0] == pytest.approx(2.5e-4 + 0.21 * 0.06 ** 2) and M[1, 1] == pytest.approx(0.14)
    assert np.all(K == 0) and M[0, 1] == 0


def test_fe_rigid_benchmark_first_impacts_match_the_exact_equations():
    """fe's small rotation about the nominal motion against the mechanism's exact nonlinear
    equations (validation/clearance_reference.py, located contacts, Dormand-Prince): the first
    impact to 5e-5 (start, approach velocity, peak force; measured 1.5e-6, 7e-6, 2.4e-5), the second to 1 % (the rotation's
    linearisation, O(c/L) = 0.4 %, and the first impact's small differences grow)."""
    from flexchaos.validation.bench.clearance_reference import Mechanism, Reference
    ds = backends.create("fe", load_model("clearance_slider_crank")).simulate(t_end=8e-4, dt=1e-6)
    ref = Reference(Mechanism.from_model()).run(8e-4, 1e-5).impacts
    fe = np.stack([ds.impact_time.values, ds.impact_velocity.values, ds.impact_peak_force.values], axis=1)
    assert fe.shape[0] == ref.shape[0] == 3
    exact = ref[:, [0, 1, 4]]
    assert np.allclose(fe[0], exact[0], rtol=5e-5)
    assert np.allclose(fe[1:], exact[1:], rtol=1e-2)
    assert 4e4 < fe[0, 2] < 5e4                       # 46.7 kN at v- = 4.4 m/s, 0.23 ms after the start
    # the tool (the rod's end, the journal) moves by the rod's rotation about the crank pin: L |Θ|
    assert float(np.abs(ds.rz).max()) > 1e-3
    assert np.allclose(np.hypot(ds.x, ds.y), 0.12 * np.abs(ds.rz), rtol=1e-9, atol=1e-15)


def test_fe_rigid_member_refusals_name_the_joints():
    d = bench_data()
    d["linkage"]["joints"].append({"name": "extra", "type": "ground_pin", "ground": "O", "a": "rod@0.5"})
    with pytest.raises(UnsupportedFeature, match="rigid member 'rod' without a motor.*'crank_pin' \\(pin\\), 'extra' \\(ground_pin\\)"):
        backends.create("fe", validate_model(d))


def test_fe_tight_clearance_on_the_rigid_rod_follows_the_ideal_mechanism():
    """1 µm, 1e12 N/m^1.5 in the rigid benchmark: the penetration stays of the order of the
    quasi-static (F/K)^(2/3) = 1.6 µm under the block's 2 kN inertia load (3.8 µm with the start's
    transient), the rod's rotation below (c + δ)/L and the journal within c + δ of the bearing."""
    d = bench_data()
    d["linkage"]["joints"][SLIDER]["clearance"].update(radial=1e-6, stiffness=1e12)
    ds = backends.create("fe", validate_model(d)).simulate(t_end=2e-3, dt=1e-6)
    dmax = float(ds.contact_delta.max())
    assert 0 < dmax < 5e-6
    assert float(np.abs(ds.rz).max()) < 1.5 * (1e-6 + dmax) / 0.12
    assert float(np.abs(ds.contact_ex).max()) < 1e-6 + dmax + 1e-12


def test_benettin_runs_on_the_rigid_benchmark():
    """The rigid benchmark as a dynamical system: rates weigh 1/ω (no elastic mode), Benettin runs."""
    from flexchaos.analysis.benettin import benettin_lle
    system = backends.create("fe", load_model("clearance_slider_crank")).dynamical_system(t_end=1.2e-3, dt=1e-6)
    assert np.allclose(system.state_weights()[2:4], 1 / 523.5987756)
    res = benettin_lle(system, d0=1e-9, renorm_interval=1e-4, n_renorm=4, t_transient=3e-4)
    assert np.isfinite(res.exponent) and res.log_stretch.size == 4


def test_fe_clearance_system_prepares_its_grid_in_windows():
    """A long run's pose data are prepared in windows (memory): 30-step windows reproduce the
    one-window run over 2 ms (200 steps, 7 windows, with impacts) to 1e-8 of the motion, and the
    arrays hold one window only."""
    fe = backends.create("fe", _loose_slider_crank(5e-4, 6.95e10))
    whole = fe.dynamical_system(t_end=0.002, dt=1e-5)
    parts = type(whole)(fe, whole.settings, window=30)
    whole.advance(0.002)
    parts.advance(0.0005)
    s_early = parts.get_state()
    for _ in range(3):
        parts.advance(0.0005)
    a, b = whole.get_state(), parts.get_state()
    n = fe.n_dof
    assert parts.w0 > 0 and parts.U.shape[0] <= 31 and a[-1] == b[-1]
    assert np.abs(a[:n] - b[:n]).max() < 1e-8 * np.abs(a[:n]).max()
    parts.set_state(s_early)                        # back into an earlier window: planned again there
    assert parts.w0 == 50 and np.array_equal(parts.get_state(), s_early)


@pytest.mark.parametrize("model", ["flexible", "rigid"])
def test_fe_clearance_system_offset_is_the_responses_contact_ex_ey(model):
    m = _loose_slider_crank(5e-4, 6.95e10) if model == "flexible" else load_model("clearance_slider_crank")
    fe = backends.create("fe", m)
    dt = 1e-5 if model == "flexible" else 1e-6
    ds = fe.simulate(t_end=400 * dt, dt=dt)
    system = fe.dynamical_system(t_end=400 * dt, dt=dt)
    system.advance(400 * dt)
    e = system.offset()
    assert e.shape == (1, 2) and abs(float(np.hypot(*e[0]))) > 1e-5
    assert np.allclose(e[0], [ds.contact_ex.values[-1, 0], ds.contact_ey.values[-1, 0]], rtol=0, atol=1e-12)


def _impact_rows(ds):
    cols = ("impact_joint", "impact_time", "impact_velocity", "impact_peak_force", "impact_end", "impact_peak_delta")
    return np.column_stack([ds[c].values for c in cols])


def test_fe_clearance_system_sample_is_the_simulation_at_the_sampled_steps():
    """sample() (the strided response of long records) is one uninterrupted run of simulate()'s
    integrator: at every 20th step the journal offset and the penetration equal the response's to
    round-off (offset() sums S U in another order), the normal force to the Python law's
    round-off against the kernel's, and the impact table is the response's, row for row."""
    fe = backends.create("fe", _loose_slider_crank(5e-4, 6.95e10))
    ds = fe.simulate(t_end=0.003, dt=1e-5)
    system = fe.dynamical_system(t_end=0.003, dt=1e-5)
    rec = system.sample(0.003, 20)
    k = np.arange(20, 301, 20)
    assert rec["t"] == pytest.approx(ds.time.values[k], abs=1e-15)
    for key, tol in (("ex", 1e-15), ("ey", 1e-15), ("delta", 1e-15), ("fn", 1e-8)):
        assert np.abs(rec[key][:, 0] - ds[f"contact_{key}"].values[k, 0]).max() <= tol, key
    imp = _impact_rows(ds)
    assert len(imp) >= 3 and rec["impacts"].shape == imp.shape
    np.testing.assert_array_equal(rec["impacts"][:, :4], imp[:, :4])
    assert system.time == pytest.approx(0.003)
    with pytest.raises(SimulationError, match="must divide"):
        fe.dynamical_system(t_end=0.003, dt=1e-5).sample(0.003, 7)


def test_fe_clearance_system_sample_across_windows_keeps_the_run_times():
    """Sampled across planning windows (30 steps each), the impacts carry the run's times, not
    the window's (the same impacts as the one-window sample, to the windows' 1e-8 of the motion)."""
    fe = backends.create("fe", _loose_slider_crank(5e-4, 6.95e10))
    whole = fe.dynamical_system(t_end=0.002, dt=1e-5)
    parts = type(whole)(fe, whole.settings, window=30)
    a, b = whole.sample(0.002, 10), parts.sample(0.002, 10)
    assert parts.w0 > 0 and np.abs(a["ex"] - b["ex"]).max() < 1e-8 * np.abs(a["ex"]).max()
    ia, ib = a["impacts"], b["impacts"]
    assert len(ia) >= 2 and len(ib) >= len(ia)       # an impact under way at a window's end is split there
    for row in ia:
        assert np.min(np.abs(ib[:, 1] - row[1])) < 1e-7


def test_fe_clearance_system_advance_is_unchanged_by_sample():
    """advance() (Benettin's stepping) after the sample refactor: an advance from a state equals
    the same advance from that state set again, and a sample from rest ends where simulate ends."""
    fe = backends.create("fe", _loose_slider_crank(5e-4, 6.95e10))
    ds = fe.simulate(t_end=0.002, dt=1e-5)
    system = fe.dynamical_system(t_end=0.003, dt=1e-5)
    system.sample(0.002, 50)
    s = system.get_state()
    assert s[:fe.n_dof][fe.tool_dofs[1]] == ds.y.values[-1]
    system.advance(0.0005)
    s1 = system.get_state()
    system.set_state(s)
    system.advance(0.0005)
    assert np.array_equal(system.get_state(), s1)


@pytest.mark.parametrize("backend", INSTALLED)
def test_a_bearing_mass_on_a_motor_clamped_rigid_member(backend):
    """A pin whose point a (where its bearing mass sits) is on the motor-clamped rigid crank:
    that mass moves on the prescribed motion and enters no free coordinate's equation. Every
    backend builds the model (exudyn raised a KeyError for the missing node before) and gives
    the response it gives without the mass: fe and exudyn to the bit, mujoco (whose motor is a
    stiff position servo, not a constraint: the mass changes its tracking error) to 1e-5 of the
    response (measured 7e-7 over these 3 ms)."""
    data = copy.deepcopy(bench_data())
    pin = next(j for j in data["linkage"]["joints"] if j["name"] == "crank_pin")
    pin["a"], pin["b"] = "crank.end", "rod.start"
    data["bearings"] = {"mass_per_hinge": 0.05}
    with_mass = backends.create(backend, validate_model(copy.deepcopy(data))).simulate(t_end=0.003)
    pin["bearing_mass"] = 0.0
    without = backends.create(backend, validate_model(data)).simulate(t_end=0.003)
    gap = float(abs(with_mass.x - without.x).max())
    scale = float(abs(without.x).max())
    assert scale > 0 and gap <= (0.0 if backend in ("fe", "exudyn") else 1e-5 * scale), (gap, scale)
