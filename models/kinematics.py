"""Rigid kinematics of the serial (DH) chain with pinocchio, and the IK of Eq. (6).

The chain of Table 1 is built in code: joint i is a revolute-z joint placed at
``Tz(d_{i-1}) Tx(a_{i-1}) Rx(α_{i-1})`` on joint i-1, so that the forward kinematics is the DH
product of Eqs. (1)-(2). The planar task (the arm moves in the plane given by the linkage) solves
the active joints for the wrist position by Newton at each time, then applies Eq. (6):
θ̇ = J⁻¹ṗ, θ̈ = J⁻¹(p̈ − J̇θ̇ + kv e₂ + kp e₁) with e₁ = p_d − p(θ), e₂ = ṗ_d − Jθ̇."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from ..errors import KinematicsError
from .schema import RobotModel

PLANE_AXES = {"xz": (0, 2), "xy": (0, 1)}


def dh_transform(theta, d, a, alpha):
    """Eq. (1): Rot(z, θ) Trans(0, 0, d) Trans(a, 0, 0) Rot(x, α) as a 4×4 matrix."""
    c, s, ca, sa = np.cos(theta), np.sin(theta), np.cos(alpha), np.sin(alpha)
    return np.array([[c, -ca * s, sa * s, a * c],
                     [s, ca * c, -sa * c, a * s],
                     [0.0, sa, ca, d],
                     [0.0, 0.0, 0.0, 1.0]])


def dh_forward(model: RobotModel, theta) -> np.ndarray:
    """Eq. (2): the product of Eq. (1) matrices (numpy, independent of pinocchio)."""
    T = np.eye(4)
    for th, row in zip(theta, model.serial.dh):
        T = T @ dh_transform(th, row.d, row.a, row.alpha)
    return T


@dataclass(frozen=True)
class JointMotion:
    """θ(t), θ̇(t), θ̈(t) for all DH joints (N × n), the wrist target and the achieved wrist."""

    t: np.ndarray
    theta: np.ndarray
    dtheta: np.ndarray
    ddtheta: np.ndarray
    wrist: np.ndarray          # achieved wrist position, global (N × 3)
    target: np.ndarray         # Eq. (24) target, global (N × 3)

    @property
    def tracking_error(self) -> float:
        return float(np.max(np.linalg.norm(self.wrist - self.target, axis=1)))


class SerialArm:
    """The DH chain of a model as a pinocchio model, with the planar IK of Eq. (6)."""

    def __init__(self, model: RobotModel):
        if model.serial is None:
            raise KinematicsError(f"model {model.name!r} has no serial chain")
        self.model = model
        self.serial = model.serial
        self.n = len(self.serial.dh)
        self.pin_model = pin.Model()
        parent, placement = 0, pin.SE3.Identity()
        for i, row in enumerate(self.serial.dh):
            jid = self.pin_model.addJoint(parent, pin.JointModelRZ(), placement, f"joint{i + 1}")
            self.pin_model.appendBodyToJoint(jid, pin.Inertia.Zero(), pin.SE3.Identity())
            placement = pin.SE3(pin.utils.rotate("x", row.alpha), np.array([row.a, 0.0, row.d]))
            parent = jid
        self.tool_frame = self.pin_model.addFrame(
            pin.Frame("tool", parent, 0, placement, pin.FrameType.OP_FRAME))
        self.data = self.pin_model.createData()
        self.axes = list(PLANE_AXES[model.linkage.plane])
        self.active = [j - 1 for j in self.serial.active]
        self.fixed = {j - 1: np.radians(v) for j, v in self.serial.fixed_deg.items()}
        self.ranges = np.radians(np.array([r.range_deg for r in self.serial.dh]))
        if len(self.active) != len(self.axes):
            raise KinematicsError(f"the planar task needs {len(self.axes)} active joints, got {len(self.active)}")

    # -------------------------------------------------------------- basic quantities
    def full_theta(self, theta) -> np.ndarray:
        """Pad a pose (n−1 or n angles) to n angles; missing trailing joints take their fixed value."""
        th = np.zeros(self.n)
        theta = np.asarray(theta, float)
        th[: theta.size] = theta
        for j, v in self.fixed.items():
            if j >= theta.size:
                th[j] = v
        return th

    def forward(self, theta) -> np.ndarray:
        """Tool placement (4×4) from pinocchio."""
        pin.framesForwardKinematics(self.pin_model, self.data, self.full_theta(theta))
        return self.data.oMf[self.tool_frame].homogeneous.copy()

    def position(self, theta) -> np.ndarray:
        return self.forward(theta)[:3, 3]

    def jacobian(self, theta) -> np.ndarray:
        """Translational frame Jacobian (3 × n) in world-aligned axes."""
        q = self.full_theta(theta)
        J = pin.computeFrameJacobian(self.pin_model, self.data, q, self.tool_frame,
                                     pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return J[:3].copy()

    def jdot_qdot(self, theta, dtheta) -> np.ndarray:
        """J̇θ̇: the tool's classical acceleration with zero joint acceleration (3,)."""
        q, v = self.full_theta(theta), np.asarray(dtheta, float)
        pin.forwardKinematics(self.pin_model, self.data, q, v, np.zeros(self.n))
        pin.updateFramePlacements(self.pin_model, self.data)
        acc = pin.getFrameClassicalAcceleration(self.pin_model, self.data, self.tool_frame,
                                                pin.ReferenceFrame.LOCAL_WORLD_ALIGNED)
        return acc.linear.copy()

    # -------------------------------------------------------------- IK along a path
    def _check_ranges(self, th, t):
        lo, hi = self.ranges[:, 0], self.ranges[:, 1]
        bad = np.nonzero((th < lo - 1e-12) | (th > hi + 1e-12))[0]
        if bad.size:
            j = int(bad[0])
            raise KinematicsError(
                f"joint {j + 1} leaves its range [{np.degrees(lo[j]):.0f}, {np.degrees(hi[j]):.0f}] deg "
                f"at t = {t:.4g} s (theta{j + 1} = {np.degrees(th[j]):.3f} deg)")

    def solve_position(self, target, guess, t=0.0) -> np.ndarray:
        """Newton on the active joints so that the tool's plane position equals ``target``."""
        ik = self.model.ik
        th = self.full_theta(guess)
        a, ax = self.active, self.axes
        for _ in range(ik.max_iterations):
            e = target[ax] - self.position(th)[ax]
            if np.linalg.norm(e) < ik.tolerance:
                break
            J = self.jacobian(th)[np.ix_(ax, a)]
            self._check_singular(J, t)
            th[a] += np.linalg.solve(J, e)
        else:
            e = target[ax] - self.position(th)[ax]
            if np.linalg.norm(e) > 1e3 * ik.tolerance:
                raise KinematicsError(
                    f"the wrist target ({', '.join(f'{v:.4f}' for v in target)}) m at t = {t:.4g} s is "
                    f"outside the workspace (Newton did not converge; residual {np.linalg.norm(e):.3g} m)")
        return th

    def _check_singular(self, J, t):
        cond = np.linalg.cond(J) if np.all(np.isfinite(J)) else np.inf   # cond's SVD fails on NaN/inf
        if not np.isfinite(cond) or cond > self.model.ik.max_condition:
            raise KinematicsError(f"singular Jacobian at t = {t:.4g} s (condition number {cond:.3g} exceeds "
                                  f"ik.max_condition = {self.model.ik.max_condition:.3g})")

    def follow(self, t, p, dp, ddp, guess=None) -> JointMotion:
        """Joint motion following the global target path (p, ṗ, p̈) with the law of Eq. (6)."""
        ik = self.model.ik
        t = np.asarray(t, float)
        N = t.size
        th_all = np.zeros((N, self.n))
        dth_all = np.zeros((N, self.n))
        ddth_all = np.zeros((N, self.n))
        wrist = np.zeros((N, 3))
        a, ax = self.active, self.axes
        th = self.full_theta(self._test_theta() if guess is None else guess)
        for k in range(N):
            th = self.solve_position(p[k], th, t[k])
            self._check_ranges(th, t[k])
            J3 = self.jacobian(th)
            J = J3[np.ix_(ax, a)]
            self._check_singular(J, t[k])
            dth = np.zeros(self.n)
            dth[a] = np.linalg.solve(J, dp[k, ax])
            pos = self.position(th)
            e1 = p[k, ax] - pos[ax]
            e2 = dp[k, ax] - (J3 @ dth)[ax]
            ddth = np.zeros(self.n)
            ddth[a] = np.linalg.solve(J, ddp[k, ax] - self.jdot_qdot(th, dth)[ax] + ik.kv * e2 + ik.kp * e1)
            th_all[k], dth_all[k], ddth_all[k], wrist[k] = th, dth, ddth, pos
        return JointMotion(t, th_all, dth_all, ddth_all, wrist, np.asarray(p, float))

    def _test_theta(self):
        pose = self.model.test_pose.pose
        return pose.theta if pose.theta is not None else np.zeros(self.n)
