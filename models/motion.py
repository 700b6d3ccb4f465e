"""The rigid motion every backend follows: trajectory -> IK (Eq. 6) -> motor angles -> linkage.

``plan_motion`` gives, on a time grid, the DH joint motion, the motor angles (what the
frame-mounted motors must do) and the motion of every body of the closed chain solved from the
motor angles. ``pose_motion`` gives the same at a frozen pose with zero rates (for modes)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Optional

import numpy as np

from ..errors import KinematicsError
from .kinematics import PLANE_AXES, JointMotion, SerialArm
from .linkage import Linkage, LinkageMotion
from .schema import CircleTrajectory, MotorProfile, Pose, RobotModel
from .trajectory import circle_path, motor_profile


@dataclass(frozen=True)
class RigidMotion:
    t: np.ndarray
    linkage: LinkageMotion                 # bodies, solved from the motor angles
    motor_names: list
    motor_angle: np.ndarray                # N × n_motors, absolute [rad]
    motor_rate: np.ndarray
    motor_acc: np.ndarray
    joints: Optional[JointMotion] = None   # DH joint motion (circle trajectories)
    settings: dict = None

    @property
    def tool_ref(self) -> str:
        m = self.linkage.linkage.model
        if m.serial is not None:
            return m.serial.tool
        last = m.members[-1].name
        return f"{last}.end"

    def tool(self):
        """Rigid tool (wrist tip) position, velocity, acceleration in the plane (each N × 2)."""
        return self.linkage.point(self.tool_ref)


def _serial_drivers(model: RobotModel, jm_theta, jm_dtheta, jm_ddtheta):
    vals, rates, accs = [], [], []
    for link in model.serial.links:
        idx = [j - 1 for j in link.joints]
        vals.append(jm_theta[:, idx].sum(1) + np.radians(link.offset_deg))
        rates.append(jm_dtheta[:, idx].sum(1))
        accs.append(jm_ddtheta[:, idx].sum(1))
    return np.stack(vals, 1), np.stack(rates, 1), np.stack(accs, 1)


def plan_motion(model: RobotModel, t, *, radius: float | None = None, omega: float | None = None,
                linkage: Linkage | None = None) -> RigidMotion:
    """The rigid motion along the model's trajectory (optionally with another radius/omega)."""
    t = np.asarray(t, float)
    lk = linkage or Linkage(model)
    traj = model.trajectory
    if traj is None:
        raise KinematicsError(f"model {model.name!r} defines no trajectory")
    if isinstance(traj, CircleTrajectory):
        arm = SerialArm(model)
        p, dp, ddp = circle_path(traj, t, radius, omega)
        jm = arm.follow(t, p, dp, ddp)
        vals, rates, accs = _serial_drivers(model, jm.theta, jm.dtheta, jm.ddtheta)
        serial = lk.solve_motion(t, vals, rates, accs, drive="serial")
        ang, rate, acc = lk.motor_angles(serial)
        bodies = lk.solve_motion(t, ang, rate, acc, drive="motors", guess=serial.q)
        settings = {"trajectory": "circle", "radius": traj.radius if radius is None else radius,
                    "omega": traj.omega if omega is None else omega}
        return RigidMotion(t, bodies, lk.motor_names, ang, rate, acc, jm, settings)
    if isinstance(traj, MotorProfile):
        rest = _pose_motor_angles(model, model.test_pose.pose, lk)
        ang = np.tile(rest, (t.size, 1))
        rate, acc = np.zeros_like(ang), np.zeros_like(ang)
        k = lk.motor_names.index(traj.motor)
        a, r, c = motor_profile(traj, t, omega)
        ang[:, k] += a
        rate[:, k], acc[:, k] = r, c
        bodies = lk.solve_motion(t, ang, rate, acc, drive="motors")
        settings = {"trajectory": "motor", "motor": traj.motor, "kind": traj.kind,
                    "omega": traj.omega if omega is None else omega}
        return RigidMotion(t, bodies, lk.motor_names, ang, rate, acc, None, settings)
    raise KinematicsError(f"unsupported trajectory type {type(traj).__name__}")


def resolve_pose(model: RobotModel, pose) -> Pose:
    """``None``/``"test"`` -> the test pose; a list of floats -> θ; a dict -> motor angles [deg]."""
    if pose is None or (isinstance(pose, str) and pose == "test"):
        return model.test_pose.pose
    if isinstance(pose, Pose):
        return pose
    if isinstance(pose, dict):
        return Pose(**pose) if ("theta" in pose or "motors_deg" in pose) else Pose(motors_deg=pose)
    return Pose(theta=list(map(float, pose)))


def _pose_motor_angles(model, pose: Pose, lk: Linkage) -> np.ndarray:
    if pose.motors_deg is not None:
        return np.radians([pose.motors_deg[n] for n in lk.motor_names])
    arm = SerialArm(model)
    th = arm.full_theta(pose.theta)[None, :]
    arm._check_ranges(th[0], 0.0)
    vals, _, _ = _serial_drivers(model, th, np.zeros_like(th), np.zeros_like(th))
    q = lk.solve_position(vals[0], drive="serial")
    motion = LinkageMotion(lk, np.zeros(1), q[None, :], np.zeros((1, lk.nq)), np.zeros((1, lk.nq)))
    return lk.motor_angles(motion)[0][0]


def pose_motion(model: RobotModel, pose=None, linkage: Linkage | None = None) -> RigidMotion:
    """A frozen pose (motors locked, zero rates) as a one-sample :class:`RigidMotion`."""
    lk = linkage or Linkage(model)
    p = resolve_pose(model, pose)
    ang = _pose_motor_angles(model, p, lk)[None, :]
    z = np.zeros_like(ang)
    bodies = lk.solve_motion(np.zeros(1), ang, z, z, drive="motors")
    return RigidMotion(np.zeros(1), bodies, lk.motor_names, ang, z, z, None, {"pose": p.model_dump(exclude_none=True)})


__all__ = ["RigidMotion", "plan_motion", "pose_motion", "resolve_pose", "PLANE_AXES"]
