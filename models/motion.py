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


PHASE_SAMPLES = 4096     # samples per revolution of the phase table (interpolation error ~1e-12 m)


def plan_motion(model: RobotModel, t, *, radius: float | None = None, omega: float | None = None,
                linkage: Linkage | None = None, exact: bool | None = None) -> RigidMotion:
    """The rigid motion along the model's trajectory (optionally with another radius/omega).

    Circle trajectories are periodic and depend on ω only through the phase ωt (θ̇ ∝ ω, θ̈ ∝ ω²;
    the feedback of Eq. (6) acts only on the round-off of the Newton-corrected positions). Runs
    of more than PHASE_SAMPLES/4 samples (``exact=None``) therefore solve one revolution on a
    phase grid of ``PHASE_SAMPLES`` points and interpolate it periodically (cubic splines of
    the exact samples of positions, rates and accelerations); ``exact=True`` solves at every
    time instead."""
    t = np.asarray(t, float)
    lk = linkage or Linkage(model)
    traj = model.trajectory
    if traj is None:
        raise KinematicsError(f"model {model.name!r} defines no trajectory")
    if isinstance(traj, CircleTrajectory) and (exact is False or (exact is None and t.size > PHASE_SAMPLES // 4)):
        R = traj.radius if radius is None else float(radius)
        w = traj.omega if omega is None else float(omega)
        return _phase_table(model, R, lk).at(t, w)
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


class _PhaseTable:
    """One revolution of a circle trajectory at ω = 1, sampled on a periodic phase grid."""

    def __init__(self, model, radius, lk):
        from scipy.interpolate import CubicSpline
        n = PHASE_SAMPLES
        phase = np.linspace(0.0, 2 * np.pi, n + 1)
        m1 = plan_motion(model, phase, radius=radius, omega=1.0, linkage=lk, exact=True)
        self.model, self.lk, self.radius = model, lk, radius
        self.names = m1.motor_names

        def spline(y):
            y = np.array(y, float)
            y[-1] = y[0]               # periodic: the motion returns to its start after one revolution
            return CubicSpline(phase, y, axis=0, bc_type="periodic")

        jm, L = m1.joints, m1.linkage
        self.s = {k: spline(v) for k, v in dict(
            q=L.q, qd=L.qd, qdd=L.qdd, th=jm.theta, dth=jm.dtheta, ddth=jm.ddtheta, wrist=jm.wrist,
            ma=m1.motor_angle, mr=m1.motor_rate, mc=m1.motor_acc).items()}
        self.closure = float(max(np.abs(L.q[-1] - L.q[0]).max(), np.abs(jm.theta[-1] - jm.theta[0]).max()))
        if self.closure > 1e-9:
            raise KinematicsError(f"the circle trajectory does not return to its start pose after one revolution "
                                  f"(difference {self.closure:.3g})")

    def at(self, t, w) -> RigidMotion:
        ph = np.mod(w * t, 2 * np.pi)
        s = self.s
        bodies = LinkageMotion(self.lk, t, s["q"](ph), w * s["qd"](ph), w * w * s["qdd"](ph))
        traj = self.model.trajectory
        p, _, _ = circle_path(traj, t, self.radius, w)
        jm = JointMotion(t, s["th"](ph), w * s["dth"](ph), w * w * s["ddth"](ph), s["wrist"](ph), p)
        settings = {"trajectory": "circle", "radius": self.radius, "omega": w,
                    "kinematics": f"phase table, {PHASE_SAMPLES} samples per revolution"}
        return RigidMotion(t, bodies, self.names, s["ma"](ph), w * s["mr"](ph), w * w * s["mc"](ph), jm, settings)


_TABLES: dict = {}


def _phase_table(model, radius, lk) -> _PhaseTable:
    key = (model.hash, float(radius))
    if key not in _TABLES:
        if len(_TABLES) > 32:
            _TABLES.clear()
        _TABLES[key] = _PhaseTable(model, radius, lk)
    return _TABLES[key]


def resolve_pose(model: RobotModel, pose) -> Pose:
    """``None``/``"test"`` -> the test pose; a list of floats -> θ; a dict -> motor angles [deg].
    Validated like the model's own poses (count, motor names, finite numbers): a bad pose is a
    :class:`~flexchaos.errors.ModelError` naming ``pose``."""
    from pydantic import ValidationError

    from ..errors import ModelError
    from .loader import _problems
    from .schema import _LocatedError
    if pose is None or (isinstance(pose, str) and pose == "test"):
        return model.test_pose.pose
    try:
        if isinstance(pose, Pose):
            p = pose
        elif isinstance(pose, dict):
            p = Pose(**pose) if ("theta" in pose or "motors_deg" in pose) else Pose(motors_deg=pose)
        elif isinstance(pose, str):
            raise ModelError([("pose", f"must be 'test', joint angles or motor angles, got {pose!r}")])
        else:
            p = Pose(theta=list(pose))
        model._check_pose(p, ["pose"])
    except ValidationError as exc:
        raise ModelError([(f"pose.{k}" if k else "pose", m) for k, m in _problems(exc)]) from None
    except _LocatedError as exc:
        raise ModelError([(".".join(map(str, exc.loc)), str(exc))]) from None
    return p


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
