"""Rigid kinematics: the DH chain (pinocchio) against Eqs. (1)-(2), the IK of Eq. (6), the linkage."""

import numpy as np
import pytest

from flexchaos.errors import KinematicsError
from flexchaos.models.kinematics import SerialArm, dh_forward
from flexchaos.models.linkage import Linkage
from flexchaos.models.motion import plan_motion, pose_motion


def test_pinocchio_fk_equals_dh_product(robot):
    arm = SerialArm(robot)
    rng = np.random.default_rng(1)
    for _ in range(50):
        th = rng.uniform(-np.pi, np.pi, 6)
        assert np.abs(arm.forward(th) - dh_forward(robot, th)).max() < 1e-12


def test_jacobian_matches_finite_differences(robot):
    arm = SerialArm(robot)
    th = np.array([0.1, 1.2, -0.4, 0.3, 0.2, 0.1])
    J = arm.jacobian(th)
    h = 1e-7
    for j in range(6):
        e = np.zeros(6); e[j] = h
        fd = (arm.position(th + e) - arm.position(th - e)) / (2 * h)
        assert np.abs(fd - J[:, j]).max() < 1e-8


def test_test_pose_geometry(robot):
    arm = SerialArm(robot)
    p = arm.position(robot.test_pose.pose.theta)
    # upright: rear arm vertical, bell crank a3 up, forearm + wrist horizontal
    assert p == pytest.approx([-0.15 + 0.366 + 0.257, 0.0, 0.1 + 0.6 + 0.1725], abs=1e-12)


@pytest.fixture(scope="module")
def motion(robot):
    return plan_motion(robot, np.arange(0, 4.0 + 1e-9, 0.01))


def test_ik_tracks_the_circle(motion, robot):
    assert motion.joints.tracking_error <= 1e-9
    th = np.degrees(motion.joints.theta[0, 1:3])
    assert th == pytest.approx([74.598, -32.798], abs=1e-3)   # start point (0.5532, 0, 0.329)


def test_eq6_acceleration_matches_differentiated_angles(motion):
    t = motion.t
    th, dth, ddth = motion.joints.theta[:, 1:3], motion.joints.dtheta[:, 1:3], motion.joints.ddtheta[:, 1:3]
    assert np.abs(np.gradient(th, t, axis=0)[2:-2] - dth[2:-2]).max() < 1e-4
    assert np.abs(np.gradient(dth, t, axis=0)[2:-2] - ddth[2:-2]).max() < 1e-4


def test_linkage_closes_and_matches_dh_wrist(motion):
    lk = motion.linkage.linkage
    res = max(lk.residual(motion.linkage.q[k], motion.motor_angle[k]) for k in range(len(motion.t)))
    assert res <= 1e-12
    wrist = motion.tool()[0]
    assert np.abs(wrist - motion.joints.wrist[:, [0, 2]]).max() <= 1e-9


def test_linkage_rates_are_consistent(motion):
    t = motion.t
    for ref in ("wrist.end", "pull_rod@0.5", "auxiliary_rod.start"):
        p, v, a = motion.linkage.point(ref)
        assert np.abs(np.gradient(p, t, axis=0)[2:-2] - v[2:-2]).max() < 1e-5
        assert np.abs(np.gradient(v, t, axis=0)[2:-2] - a[2:-2]).max() < 1e-5


def test_parallelograms(motion):
    L = motion.linkage
    # crank parallel to rotating arm, right crank parallel to rear arm
    assert np.abs(L.member_angle("left_crank")[0] - L.member_angle("rotating_arm")[0]).max() < 1e-12
    assert np.abs(L.member_angle("right_crank")[0] - L.member_angle("rear_arm")[0]).max() < 1e-12


def test_motor_angles_at_test_pose(robot):
    pm = pose_motion(robot)
    assert np.degrees(pm.motor_angle[0]) == pytest.approx([180.0, 90.0], abs=1e-9)


def test_unreachable_trajectory_names_time(robot):
    big = robot.with_updates(trajectory={**robot.trajectory.model_dump(), "radius": 0.6})
    with pytest.raises(KinematicsError, match=r"at t = [0-9.]+ s"):
        plan_motion(big, np.arange(0, 4.0, 0.05))


def test_joint_range_names_joint(robot):
    far = robot.with_updates(trajectory={**robot.trajectory.model_dump(), "start": [0.2, 0.0, -0.2]})
    with pytest.raises(KinematicsError, match=r"joint [23]"):
        plan_motion(far, np.arange(0, 4.0, 0.05))


def test_linkage_bodies(robot):
    lk = Linkage(robot)
    assert lk.n_bodies == 6      # cranks, pull rod, rear arm, auxiliary rod, bell crank + forearm + wrist
    assert lk.nq == 18


def test_phase_table_equals_exact_solution(robot):
    t = np.arange(0, 5.0, 0.01)
    ex = plan_motion(robot, t, exact=True)
    tb = plan_motion(robot, t, exact=False, omega=robot.trajectory.omega)
    assert np.abs(ex.linkage.q - tb.linkage.q).max() < 1e-11
    assert np.abs(ex.linkage.qdd - tb.linkage.qdd).max() < 1e-9
    assert np.abs(ex.motor_angle - tb.motor_angle).max() < 1e-11
    # another omega: rates scale with omega, accelerations with omega^2
    w = 2.0
    ex2 = plan_motion(robot, t, omega=w, exact=True)
    tb2 = plan_motion(robot, t, omega=w, exact=False)
    assert np.abs(ex2.linkage.qd - tb2.linkage.qd).max() < 1e-11
    assert np.abs(ex2.linkage.qdd - tb2.linkage.qdd).max() < 1e-9


def test_python_api_poses_are_validated(fe_robot):
    from flexchaos.errors import ModelError
    with pytest.raises(ModelError, match=r"pose.theta: needs 5 or 6 joint angles, got 2"):
        fe_robot.modes([0.0, 1.0])
    with pytest.raises(ModelError, match=r"pose"):
        fe_robot.modes([0.0, float("nan"), 0.0, 0.0, 0.0])
    with pytest.raises(ModelError, match=r"unknown \['nope'\]"):
        fe_robot.modes({"nope": 3.0})
    with pytest.raises(ModelError, match=r"pose"):
        fe_robot.modes("upright")


def test_small_driver_motion_uses_the_batched_solve(robot, monkeypatch):
    """Drivers at different angles that each move little must not trigger the sample-by-sample
    continuation (a whole-array range made every robot plan ~3x slower)."""
    lk = Linkage(robot)
    calls = []
    original = lk.solve_position

    def counting(*a, **k):
        calls.append(1)
        return original(*a, **k)

    monkeypatch.setattr(lk, "solve_position", counting)
    plan_motion(robot, np.arange(0, 4.0, 0.01), linkage=lk, exact=True)
    assert len(calls) <= 4          # one start solve per linkage drive, not one per sample
