"""The paper's robot with a clearance joint (issue 13, part 4; validation/robot_clearance.py)."""

import math

import numpy as np
import pytest

from flexchaos import backends
from flexchaos.errors import FlexchaosError
from flexchaos.models.motion import plan_motion, pose_motion
from flexchaos.validation.studies import robot_clearance as rc

G = 9.81


def test_the_clearance_goes_on_the_named_pin_with_the_hertz_stiffness(robot):
    m = rc.robot_clearance("E", 1e-4, robot)
    (j,) = m.clearance_joints()
    assert j.name == "E" and j.clearance.radial == 1e-4 and j.clearance.restitution == 0.9
    # Flores' estimate for a 10 mm steel journal in a bore 0.1 mm larger:
    # 4/(3 * 2(1 - 0.3^2)/2.06e11) * sqrt(0.01 * 0.0101 / 1e-4)
    assert j.clearance.stiffness == pytest.approx(4 / (3 * 2 * 0.91 / 2.06e11) * math.sqrt(0.01 * 0.0101 / 1e-4))
    with pytest.raises(FlexchaosError, match="no joint 'Z'"):
        rc.robot_clearance("Z", 1e-4, robot)
    with pytest.raises(FlexchaosError, match="'motor', not a pin"):
        rc.robot_clearance("left_motor", 1e-4, robot)


def test_the_elbow_reaction_at_the_test_pose_is_the_hand_statics(robot):
    """At the test pose the pull rod is vertical (parallelogram 1 square), so it carries no
    horizontal force at B, and the bell crank (rotating arm back along -x, elbow arm up, forearm
    and wrist forward) hangs on E and B: moments about E give B, the vertical balance E."""
    m = rc.robot_clearance("E", 1e-4, robot)                  # E's bearing mass on the bell crank side
    mass = {mb.name: mb.mass for mb in robot.members}
    # centroids' horizontal distance from E (m): rotating arm -0.1, elbow arm 0, forearm
    # 0.366/2, wrist 0.366 + 0.257/2; the hinge mass at B sits on the pull rod (its side a)
    arms = {"rotating_arm": -0.1, "elbow_arm": 0.0, "forearm": 0.183, "wrist": 0.366 + 0.1285}
    moment = sum(mass[k] * x for k, x in arms.items()) * G
    B_z = -moment / 0.2                                      # the pull rod's force on the bell crank, at x = -0.2
    W = (sum(mass[k] for k in arms) + 0.2) * G               # + E's bearing mass
    E_z = W - B_z
    r = rc.pin_reactions(m, pose_motion(m))
    assert r["E"][0] == pytest.approx([0.0, E_z], abs=1e-9 * E_z)        # the rear arm holds the bell crank up
    assert E_z == pytest.approx(209.26, abs=0.01)
    # the whole robot: what the members put on the ground is their weight
    total = (sum(mb.mass for mb in robot.members) + 0.2 * 6) * G   # 6 hinges with 0.2 kg: A, B, E, D, C, shoulder
    ground = r["shoulder"][0] + r["left_motor"][0] + r["right_motor"][0]
    assert ground == pytest.approx([0.0, -total], abs=1e-9 * total)


def test_the_reaction_is_affine_in_omega_squared(robot):
    m = rc.robot_clearance("C", 1e-4, robot)
    b = rc.load_boundary(m, "C", phases=256)
    w = 3.7
    mo = plan_motion(m, b.phase / w, radius=b.radius, omega=w, exact=True)
    assert np.allclose(rc.pin_reactions(m, mo)["C"], b.force(w), rtol=0, atol=1e-7 * np.abs(b.G).max())


def test_the_load_boundary_of_the_elbow(robot):
    """At the paper's speed the elbow's load is gravity's (about 250 N, its direction within a few
    degrees); at ω* it passes through zero, beyond it it turns round the bearing every revolution."""
    b = rc.load_boundary(rc.robot_clearance("E", 1e-4, robot), "E", phases=1024)
    paper = b.summary(robot.trajectory.omega)
    assert 200 < paper["min_N"] < paper["max_N"] < 300 and paper["swing_deg"] < 10 and paper["winding"] == 0
    assert 10 < b.omega_star < 30
    below, above = b.summary(0.98 * b.omega_star), b.summary(1.02 * b.omega_star)
    assert below["winding"] == 0 and abs(above["winding"]) == 1
    F = b.force(b.omega_star)
    assert np.hypot(*F.T).min() < 0.02 * np.hypot(*F.T).max()


@pytest.mark.parametrize("joint", ["E", "C"])
def test_a_tight_stiff_clearance_reproduces_the_ideal_robot(robot, joint):
    """A tight, stiff clearance on a loop-closing pin: the wrist follows the ideal robot's
    deflection, closer as the clearance shrinks. Measured at dt = 5e-4 s over 0.3 s (E): 1.2e-5 m
    at 1 µm / 1e12 N/m^1.5 (the journal sits c + δ = 1.6 µm off the bearing centre, which the
    levers to the wrist multiply), 3e-6 m at 0.1 µm / 1e13, on a 4.5e-3 m deflection; what is
    left is the discretisation's (the contact steps are substepped with interpolated poses): at
    dt = 1e-3 s it is 1.5e-5 m for either clearance."""
    dt = 5e-4
    ideal = backends.create("fe", robot).simulate(t_end=0.3, dt=dt)
    scale = float(np.abs(ideal.y).max())
    diffs = []
    for c, K in ((1e-6, 1e12), (1e-7, 1e13)):
        ds = backends.create("fe", rc.robot_clearance(joint, c, robot, stiffness=K)).simulate(t_end=0.3, dt=dt)
        assert list(ds.clearance_joint.values) == [joint]
        d = ds.contact_delta.values[:, 0]
        # loaded, shallow: twice the Hertz depth of 500 N (twice the static load) at most
        assert 0 < d.max() < 2 * (500 / K) ** (2 / 3) and (ds.contact_fn.values[-50:, 0] > 10).all()
        diffs.append(max(float(np.abs(ds.x - ideal.x).max()), float(np.abs(ds.y - ideal.y).max())))
    assert diffs[1] < 0.5 * diffs[0] and diffs[0] < 5e-3 * scale and diffs[1] < 1.5e-3 * scale


def test_the_paper_speed_is_periodic_with_the_pin_loaded(robot):
    """0.1 mm at the elbow at the paper's (R, ω): the journal never leaves the wall, its force is
    the rigid reaction's plus the elastic start's ringing, and the trajectories converge."""
    p = rc.map_point("E", 1e-4, robot.trajectory.omega, settings=rc.SHORT, model=robot)
    assert p["verdict"] == "periodic" and p["mle_benettin"] < 0
    assert p["free_flight"] == 0.0 and p["impacts_per_rev"] == 0.0 and p["fn_min"] > 100
    rigid = rc.load_boundary(rc.robot_clearance("E", 1e-4, robot), "E", phases=512).summary(robot.trajectory.omega)
    assert p["fn_mean"] == pytest.approx(rigid["mean_N"], rel=0.05)


def test_the_verdict_rule():
    assert rc.verdict(5.0, 1.0, 1.0) == "chaotic"
    assert rc.verdict(0.02, 0.001, 1.0) == "undecided"       # below 0.05 e-folds per revolution
    assert rc.verdict(-1.0, 0.2, 4.0) == "periodic"
    assert rc.verdict(-0.1, 0.2, 4.0) == "undecided"


@pytest.mark.slow
@pytest.mark.parametrize("backend", [pytest.param("exudyn", marks=pytest.mark.exudyn),
                                     pytest.param("mujoco", marks=pytest.mark.mujoco)])
def test_the_engines_build_the_robot_with_a_clearance_at_the_elbow(robot, backend):
    """exudyn and mujoco build the robot with a clearance on E (no refusal: every member is elastic)
    and a tight stiff one follows their own ideal robot (measured over 0.05 s: exudyn 1.2e-5 m on
    4.5e-3 m; mujoco over 0.2 s 4.2e-5 m); 30 s (exudyn) and 15 s (mujoco) per 0.05 s here."""
    m = rc.robot_clearance("E", 1e-6, robot, stiffness=1e12)
    ds = backends.create(backend, m).simulate(t_end=0.05, dt=1e-3)
    ideal = backends.create(backend, robot).simulate(t_end=0.05, dt=1e-3)
    assert list(ds.clearance_joint.values) == ["E"]
    assert ds.contact_delta.values[:, 0].max() < 2 * (500 / 1e12) ** (2 / 3) and ds.contact_fn.values[-1, 0] > 100
    assert float(np.abs(ds.y - ideal.y).max()) < 0.02 * float(np.abs(ideal.y).max())


def test_the_map_keeps_its_points_as_the_grid_grows(monkeypatch, tmp_path, robot):
    """Each map point is kept under its parameters: a larger grid computes only the new points."""
    calls = []

    def fake(joint, radial, omega, *, radius=None, settings=rc.MapSettings(), model=None):
        calls.append((joint, radial, omega))
        return {"joint": joint, "radial": radial, "omega": omega, "radius": radius, "period": 2 * math.pi / omega,
                "mle_benettin": -0.8, "mle_stderr": 0.1, "efolds_per_rev": -1.0, "free_flight": 0.0,
                "impacts_per_rev": 0.0, "fn_min": 200.0, "fn_max": 300.0, "verdict": "periodic"}

    monkeypatch.setattr(rc, "map_point", fake)
    monkeypatch.setattr(rc, "boundary_summary", lambda model, joints, radius, omegas=None: {})
    S = rc.clearance_map(["E"], [1e-4], [1.5708, 5.0], tmp_path, progress=False)
    # the grid and the ideal robot's baseline at the paper's speed
    assert calls == [("E", 1e-4, 1.5708), ("E", 1e-4, 5.0), (None, 0.0, 1.5708)]
    assert [p["omega"] for p in S["points"]] == [1.5708, 5.0] and S["ideal"]["joint"] is None
    S = rc.clearance_map(["E"], [1e-4, 2e-4], [1.5708, 5.0], tmp_path, progress=False)
    assert calls[3:] == [("E", 2e-4, 1.5708), ("E", 2e-4, 5.0)] and len(S["points"]) == 4
    assert "periodic" in S["conclusion"] and S["points"][0]["fn_min"] == 200.0


@pytest.mark.slow
def test_contact_loss_appears_where_the_load_boundary_says(robot):
    """0.1 mm at the elbow: below ω₉₀ the journal stays on the wall; near ω* (17.6 rad/s) it leaves
    it about twice per revolution (measured: 2.1-2.4 % of the time in free flight at 17 rad/s), and
    Benettin's exponent is not positive there (about -0.4 to -0.8 1/s, the structural damping rate)."""
    b = rc.load_boundary(rc.robot_clearance("E", 1e-4, robot), "E", phases=512)
    below = rc.map_point("E", 1e-4, 10.0, settings=rc.PRESET, model=robot)
    near = rc.map_point("E", 1e-4, 17.0, settings=rc.PRESET, model=robot)
    assert below["free_flight"] == 0.0 and below["verdict"] == "periodic" and 10.0 < rc.reversal_speed(b)[0]
    assert 0.005 < near["free_flight"] < 0.1 and 1 <= near["impacts_per_rev"] <= 4 and near["fn_min"] == 0.0
    assert abs(17.0 - b.omega_star) < 1.0 and near["verdict"] != "chaotic"
