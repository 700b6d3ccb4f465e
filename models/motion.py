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


def motion_period(model: RobotModel) -> float | None:
    """The period 2π/|ω| of the model's motion where it repeats (a circle; a motor at constant
    speed), else None (no trajectory, a spin-up)."""
    traj = model.trajectory
    if isinstance(traj, CircleTrajectory) or (isinstance(traj, MotorProfile) and traj.kind == "constant_speed"):
        w = abs(float(traj.omega))
        return 2 * np.pi / w if w > 0 else None
    return None


def plan_motion(model: RobotModel, t, *, radius: float | None = None, omega: float | None = None,
                linkage: Linkage | None = None, exact: bool | None = None) -> RigidMotion:
    """The rigid motion along the model's trajectory (optionally with another radius/omega).

    Circle trajectories are periodic and depend on ω only through the phase ωt (θ̇ ∝ ω, θ̈ ∝ ω²;
    the feedback of Eq. (6) acts only on the round-off of the Newton-corrected positions). Runs
    of more than PHASE_SAMPLES/4 samples (``exact=None``) therefore solve one revolution on a
    phase grid of ``PHASE_SAMPLES`` points and interpolate it periodically (cubic splines of
    the exact samples of positions, rates and accelerations); ``exact=True`` solves at every
    time instead. A motor at constant speed is periodic in its angle ωt the same way (members that
    turn fully gain 2π per revolution: that linear part is kept out of the spline)."""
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
        bodies = lk.redrive(serial, drive="motors")     # the same motion, checked as driven by the motors
        settings = {"trajectory": "circle", "radius": traj.radius if radius is None else radius,
                    "omega": traj.omega if omega is None else omega}
        return RigidMotion(t, bodies, lk.motor_names, ang, rate, acc, jm, settings)
    if isinstance(traj, MotorProfile) and traj.kind == "constant_speed" and \
            (exact is False or (exact is None and t.size > PHASE_SAMPLES // 4)):
        w = traj.omega if omega is None else float(omega)
        if w != 0:
            return _motor_table(model, lk).at(t, w)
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


class PeriodicSpline:
    """Periodic cubic interpolating splines of many columns on one uniform grid over [0, 2π]
    (the spline scipy's ``CubicSpline(bc_type="periodic")`` gives, built and evaluated faster):
    the second derivatives solve the circulant system M_{i−1} + 4M_i + M_{i+1} = 6Δ²y_i/h² by
    FFT; evaluation is one sparse product, four table rows per point, for all columns at once."""

    def __init__(self, y):
        y = np.asarray(y, float)
        self.n = n = y.shape[0] - 1               # intervals; y[n] repeats y[0]
        self.h = h = 2 * np.pi / n
        yp = y[:n]
        rhs = (np.roll(yp, -1, axis=0) - 2 * yp + np.roll(yp, 1, axis=0)) * (6 / h**2)
        eig = 4 + 2 * np.cos(2 * np.pi * np.arange(n) / n)
        m = np.fft.irfft(np.fft.rfft(rhs, axis=0) / eig[: n // 2 + 1, None], n=n, axis=0)
        # rows 0..n: values; rows n+1..2n+1: h²/6 · second derivatives
        self.table = np.concatenate([yp, yp[:1], m * (h * h / 6), m[:1] * (h * h / 6)])

    def __call__(self, x) -> np.ndarray:
        from scipy.sparse import csr_matrix
        n = self.n
        u = np.mod(np.asarray(x, float), 2 * np.pi) / self.h
        i = np.minimum(np.floor(u).astype(np.int64), n - 1)
        tau = u - i
        s = 1.0 - tau
        data = np.stack([s, tau, s**3 - s, tau**3 - tau], axis=1)
        cols = np.stack([i, i + 1, n + 1 + i, n + 2 + i], axis=1)
        W = csr_matrix((data.ravel(), cols.ravel(), np.arange(0, 4 * u.size + 1, 4)),
                       shape=(u.size, self.table.shape[0]))
        return W @ self.table


class _SplinedColumns:
    """Named column blocks (each N × k over one period) splined together: called at phases x, the
    blocks' values there by name."""

    def __init__(self, parts: dict):
        self.spline = PeriodicSpline(np.concatenate(list(parts.values()), axis=1))
        edges = np.cumsum([0] + [v.shape[1] for v in parts.values()])
        self.cols = {k: slice(a, b) for k, a, b in zip(parts, edges[:-1], edges[1:])}

    def __call__(self, x) -> dict:
        Y = self.spline(x)
        return {k: Y[:, c] for k, c in self.cols.items()}


class _PhaseTable:
    """One revolution of a circle trajectory at ω = 1, sampled on a periodic phase grid."""

    def __init__(self, model, radius, lk):
        n = PHASE_SAMPLES
        phase = np.linspace(0.0, 2 * np.pi, n + 1)
        m1 = plan_motion(model, phase, radius=radius, omega=1.0, linkage=lk, exact=True)
        self.model, self.lk, self.radius = model, lk, radius
        self.names = m1.motor_names
        jm, L = m1.joints, m1.linkage
        parts = dict(q=L.q, qd=L.qd, qdd=L.qdd, th=jm.theta, dth=jm.dtheta, ddth=jm.ddtheta, wrist=jm.wrist,
                     ma=m1.motor_angle, mr=m1.motor_rate, mc=m1.motor_acc)
        self.closure = float(max(np.abs(L.q[-1] - L.q[0]).max(), np.abs(jm.theta[-1] - jm.theta[0]).max()))
        if self.closure > 1e-9:
            raise KinematicsError(f"the circle trajectory does not return to its start pose after one revolution "
                                  f"(difference {self.closure:.3g})")
        # periodic: the motion returns to its start after one revolution (the last sample is not used)
        self.spline = _SplinedColumns(parts)

    def at(self, t, w) -> RigidMotion:
        s = self.spline(w * t)
        bodies = LinkageMotion(self.lk, t, s["q"], w * s["qd"], w * w * s["qdd"])
        traj = self.model.trajectory
        p, _, _ = circle_path(traj, t, self.radius, w)
        jm = JointMotion(t, s["th"], w * s["dth"], w * w * s["ddth"], s["wrist"], p)
        settings = {"trajectory": "circle", "radius": self.radius, "omega": w,
                    "kinematics": f"phase table, {PHASE_SAMPLES} samples per revolution"}
        return RigidMotion(t, bodies, self.names, s["ma"], w * s["mr"], w * w * s["mc"], jm, settings)


class _MotorTable:
    """One revolution of a motor turning at constant speed (ω = 1), on a periodic phase grid: the
    linkage's coordinates minus the whole turns each one makes per revolution, splined."""

    def __init__(self, model, lk):
        n = PHASE_SAMPLES
        phase = np.linspace(0.0, 2 * np.pi, n + 1)
        m1 = plan_motion(model, phase, omega=1.0, linkage=lk, exact=True)
        self.model, self.lk, self.names = model, lk, m1.motor_names
        L = m1.linkage
        turns = {}
        for key, y in (("q", L.q), ("ma", m1.motor_angle)):
            d = y[-1] - y[0]
            k = np.round(d / (2 * np.pi))
            k[np.abs(d) < 1e-9] = 0.0
            miss = float(np.abs(d - 2 * np.pi * k).max())
            if miss > 1e-9:
                raise KinematicsError(f"the motor's revolution does not bring the linkage back to its start pose "
                                      f"(difference {miss:.3g})")
            turns[key] = k
        self.turns = turns
        parts = dict(q=L.q - np.outer(phase, turns["q"]), qd=L.qd, qdd=L.qdd,
                     ma=m1.motor_angle - np.outer(phase, turns["ma"]), mr=m1.motor_rate, mc=m1.motor_acc)
        self.spline = _SplinedColumns(parts)

    def at(self, t, w) -> RigidMotion:
        x = w * np.asarray(t, float)
        s = self.spline(x)
        q = s["q"] + np.outer(x, self.turns["q"])
        ma = s["ma"] + np.outer(x, self.turns["ma"])
        bodies = LinkageMotion(self.lk, t, q, w * s["qd"], w * w * s["qdd"])
        traj = self.model.trajectory
        settings = {"trajectory": "motor", "motor": traj.motor, "kind": traj.kind, "omega": w,
                    "kinematics": f"phase table, {PHASE_SAMPLES} samples per revolution"}
        return RigidMotion(t, bodies, self.names, ma, w * s["mr"], w * w * s["mc"], None, settings)


_TABLES: dict = {}


def _table(key, make):
    """One phase table per key (model hash and radius, or the motor), built on first use."""
    if key not in _TABLES:
        if len(_TABLES) > 32:
            _TABLES.clear()
        _TABLES[key] = make()
    return _TABLES[key]


def _phase_table(model, radius, lk) -> _PhaseTable:
    return _table((model.hash, float(radius)), lambda: _PhaseTable(model, radius, lk))


def _motor_table(model, lk) -> _MotorTable:
    return _table((model.hash, "motor"), lambda: _MotorTable(model, lk))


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


__all__ = ["RigidMotion", "plan_motion", "motion_period", "pose_motion", "resolve_pose", "PLANE_AXES"]
