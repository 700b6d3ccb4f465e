"""Planar closed-chain kinematics of the linkage: poses, velocities, accelerations of every body.

Members joined by ``rigid`` joints form one rigid *body*. Body b has coordinates
(x_b, y_b, φ_b): the plane position of its frame origin (the start of its first member) and the
angle of its frame (along that member). Constraints: pins and ground pins make two points
coincide; a slider keeps a point on a ground line (one equation); drivers fix absolute member angles — the motors (``drive="motors"``) or the serial
links of the DH chain (``drive="serial"``, used to find the motor angles from θ). The system is
square for a well-posed mechanism; it is solved by Newton (positions) and two linear solves
(velocities, accelerations): Φ_q q̇ = −Φ_t, Φ_q q̈ = γ.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..errors import KinematicsError, ModelError
from .disjoint import DisjointSets
from .schema import RobotModel, parse_point

S = np.array([[0.0, -1.0], [1.0, 0.0]])


def rot(phi):
    c, s = np.cos(phi), np.sin(phi)
    return np.array([[c, -s], [s, c]])


def unit(phi):
    return np.array([np.cos(phi), np.sin(phi)])


@dataclass(frozen=True)
class MemberLayout:
    body: int
    origin: np.ndarray   # member start in body coordinates
    angle: float         # member axis angle in body coordinates
    length: float

    def local(self, s: float) -> np.ndarray:
        return self.origin + s * self.length * unit(self.angle)


class Linkage:
    """The planar closed chain of a model."""

    def __init__(self, model: RobotModel):
        self.model = model
        self.members = {m.name: m for m in model.members}
        self.ground = {k: np.array(v, float) for k, v in model.linkage.ground_points.items()}
        self._build_bodies()
        self.nq = 3 * self.n_bodies
        self.motors = [j for j in model.linkage.joints if j.type == "motor"]
        self.motor_names = [j.name for j in self.motors]

    # ------------------------------------------------------------------ bodies
    def _build_bodies(self):
        names = [m.name for m in self.model.members]
        sets = DisjointSets(names)
        find = sets.find
        for j in self.model.linkage.joints:
            if j.type == "rigid":
                sets.union(parse_point(j.a)[0], parse_point(j.b)[0])
        roots = []
        for n in names:
            r = find(n)
            if r not in roots:
                roots.append(r)
        self.n_bodies = len(roots)
        self.body_members = [[n for n in names if find(n) == r] for r in roots]
        layout: dict[str, MemberLayout] = {}
        for b, r in enumerate(roots):
            first = self.body_members[b][0]
            layout[first] = MemberLayout(b, np.zeros(2), 0.0, self.members[first].length)
            changed = True
            while changed:
                changed = False
                for i, j in enumerate(self.model.linkage.joints):
                    if j.type != "rigid":
                        continue
                    (ma, sa), (mb, sb) = parse_point(j.a), parse_point(j.b)
                    if find(ma) != r:
                        continue
                    ang = np.radians(j.angle_deg)
                    if ma in layout and mb not in layout:
                        la = layout[ma]
                        angle_b = la.angle + ang
                        p = la.local(sa)
                        lb = self.members[mb].length
                        layout[mb] = MemberLayout(b, p - sb * lb * unit(angle_b), angle_b, lb)
                        changed = True
                    elif mb in layout and ma not in layout:
                        lb_ = layout[mb]
                        angle_a = lb_.angle - ang
                        p = lb_.local(sb)
                        la_len = self.members[ma].length
                        layout[ma] = MemberLayout(b, p - sa * la_len * unit(angle_a), angle_a, la_len)
                        changed = True
                    elif ma in layout and mb in layout:
                        la, lb_ = layout[ma], layout[mb]
                        d_ang = (lb_.angle - la.angle - ang + np.pi) % (2 * np.pi) - np.pi
                        if abs(d_ang) > 1e-9 or np.linalg.norm(la.local(sa) - lb_.local(sb)) > 1e-9:
                            raise ModelError([(f"linkage.joints[{i}]", f"rigid joint {j.name!r} closes a rigid loop inconsistently")])
        self.layout = layout
        self.body_of = {n: layout[n].body for n in names}

    def local_point(self, ref: str):
        member, s = parse_point(ref)
        lay = self.layout[member]
        return lay.body, lay.local(s)

    def member_angle_offset(self, member: str) -> float:
        return self.layout[member].angle

    # ------------------------------------------------------------------ constraints
    def _constraints(self, drive: str):
        """Lists of point constraints (body_a, ra, body_b or -1, rb or ground, normal) and angle
        drivers (body, offset, key) where key names the driver (motor name or serial link index).
        ``normal`` is None for two coincident points (two equations) and the unit normal of the
        line for a slider (one equation: normal · (point − ground) = 0)."""
        points, drivers = [], []
        for j in self.model.linkage.joints:
            if j.type in ("pin",):
                ba, ra = self.local_point(j.a)
                bb, rb = self.local_point(j.b)
                if ba == bb:
                    raise ModelError([("linkage.joints", f"pin {j.name!r} joins two points of one rigid body")])
                points.append((ba, ra, bb, rb, None))
            elif j.type == "slider":
                ba, ra = self.local_point(j.a)
                ax = np.radians(j.axis_deg)
                points.append((ba, ra, -1, self.ground[j.ground], np.array([-np.sin(ax), np.cos(ax)])))
            elif j.type in ("ground_pin", "motor"):
                ba, ra = self.local_point(j.a)
                points.append((ba, ra, -1, self.ground[j.ground], None))
                if j.type == "motor" and drive == "motors":
                    member = parse_point(j.a)[0]
                    drivers.append((ba, self.layout[member].angle, j.name))
        if drive == "serial":
            for i, link in enumerate(self.model.serial.links):
                drivers.append((self.body_of[link.member], self.layout[link.member].angle, i))
        n_eq = sum(2 if p[4] is None else 1 for p in points) + len(drivers)
        if n_eq != self.nq:
            raise ModelError([("linkage", f"the linkage has {self.nq} body coordinates but {n_eq} constraint "
                                          f"equations with drive={drive!r}: the mechanism is not exactly determined "
                                          f"({self.nq - n_eq:+d} degrees of freedom left)")])
        return points, drivers

    def _residual_jacobian(self, q, points, drivers, driver_values):
        """Residual Φ and Jacobian Φ_q; ``q`` may be one state (nq,) or a batch (N, nq)."""
        q = np.asarray(q, float)
        single = q.ndim == 1
        q = np.atleast_2d(q)
        vals = np.atleast_2d(np.asarray(driver_values, float))
        N, nq = q.shape
        F = np.zeros((N, nq))
        J = np.zeros((N, nq, nq))
        row = 0
        for ba, ra, bb, rb, nrm in points:
            if nrm is not None:     # slider: n · (x_a + R r_a − ground) = 0
                phi = q[:, 3 * ba + 2]
                c, s = np.cos(phi), np.sin(phi)
                rx, ry = c * ra[0] - s * ra[1], s * ra[0] + c * ra[1]
                F[:, row] = nrm[0] * (q[:, 3 * ba] + rx - rb[0]) + nrm[1] * (q[:, 3 * ba + 1] + ry - rb[1])
                J[:, row, 3 * ba], J[:, row, 3 * ba + 1] = nrm[0], nrm[1]
                J[:, row, 3 * ba + 2] = -nrm[0] * ry + nrm[1] * rx
                row += 1
                continue
            for body, r, sign in ((ba, ra, 1.0), (bb, rb, -1.0)):
                if body < 0:
                    F[:, row:row + 2] -= r
                    continue
                phi = q[:, 3 * body + 2]
                c, s = np.cos(phi), np.sin(phi)
                rx, ry = c * r[0] - s * r[1], s * r[0] + c * r[1]
                F[:, row] += sign * (q[:, 3 * body] + rx)
                F[:, row + 1] += sign * (q[:, 3 * body + 1] + ry)
                J[:, row, 3 * body] += sign
                J[:, row + 1, 3 * body + 1] += sign
                J[:, row, 3 * body + 2] += -sign * ry
                J[:, row + 1, 3 * body + 2] += sign * rx
            row += 2
        for i, (b, off, _) in enumerate(drivers):
            F[:, row] = q[:, 3 * b + 2] + off - vals[:, i]
            J[:, row, 3 * b + 2] = 1.0
            row += 1
        return (F[0], J[0]) if single else (F, J)

    def _gamma(self, q, qd, points, drivers, driver_acc):
        """Right-hand side of the acceleration equations, batched over the first axis."""
        q, qd = np.atleast_2d(q), np.atleast_2d(qd)
        g = np.zeros(q.shape)
        row = 0
        for ba, ra, bb, rb, nrm in points:
            if nrm is not None:
                phi, w2 = q[:, 3 * ba + 2], qd[:, 3 * ba + 2] ** 2
                c, s = np.cos(phi), np.sin(phi)
                g[:, row] = w2 * (nrm[0] * (c * ra[0] - s * ra[1]) + nrm[1] * (s * ra[0] + c * ra[1]))
                row += 1
                continue
            for body, r, sign in ((ba, ra, 1.0), (bb, rb, -1.0)):
                if body < 0:
                    continue
                phi, w2 = q[:, 3 * body + 2], qd[:, 3 * body + 2] ** 2
                c, s = np.cos(phi), np.sin(phi)
                g[:, row] += sign * w2 * (c * r[0] - s * r[1])
                g[:, row + 1] += sign * w2 * (s * r[0] + c * r[1])
            row += 2
        g[:, row:] = np.atleast_2d(driver_acc).reshape(q.shape[0], -1)
        return g

    # ------------------------------------------------------------------ assembly guess
    def assembly_guess(self, driver_values, drive: str) -> np.ndarray:
        """Initial coordinates: body angles from the drivers, or the member angles of the
        model's assembly hint, or zero; positions by walking the joints from the ground."""
        q = np.zeros(self.nq)
        known = {}
        hint = getattr(self.model.linkage, "assembly_deg", None) or {}
        for name, ang in hint.items():
            b = self.body_of[name]
            known.setdefault(b, np.radians(ang) - self.layout[name].angle)
        _, drivers = self._constraints(drive)
        for (b, off, _), val in zip(drivers, driver_values):
            known[b] = val - off
        for b in range(self.n_bodies):
            q[3 * b + 2] = known.get(b, 0.0)
        placed = set()
        points, _ = self._constraints(drive)
        for _ in range(self.n_bodies + 1):
            for ba, ra, bb, rb, nrm in points:
                if nrm is not None:
                    continue
                if bb < 0 and ba not in placed:
                    q[3 * ba:3 * ba + 2] = rb - rot(q[3 * ba + 2]) @ ra
                    placed.add(ba)
                elif bb >= 0:
                    if ba in placed and bb not in placed:
                        world = q[3 * ba:3 * ba + 2] + rot(q[3 * ba + 2]) @ ra
                        q[3 * bb:3 * bb + 2] = world - rot(q[3 * bb + 2]) @ rb
                        placed.add(bb)
                    elif bb in placed and ba not in placed:
                        world = q[3 * bb:3 * bb + 2] + rot(q[3 * bb + 2]) @ rb
                        q[3 * ba:3 * ba + 2] = world - rot(q[3 * ba + 2]) @ ra
                        placed.add(ba)
        return q

    # ------------------------------------------------------------------ solves
    def solve_position(self, driver_values, drive="motors", guess=None, t=0.0, tol=1e-13, max_iter=50):
        points, drivers = self._constraints(drive)
        q = self.assembly_guess(driver_values, drive) if guess is None else np.array(guess, float)
        for _ in range(max_iter):
            F, J = self._residual_jacobian(q, points, drivers, driver_values)
            if np.max(np.abs(F)) < tol:
                return q
            self._check_jacobian(J, t)
            q = q - np.linalg.solve(J, F)
        F, _ = self._residual_jacobian(q, points, drivers, driver_values)
        if np.max(np.abs(F)) > 1e-9:
            raise KinematicsError(f"the linkage cannot be assembled at t = {t:.4g} s "
                                  f"(loop-closure residual {np.max(np.abs(F)):.3g} m after {max_iter} Newton steps)")
        return q

    def _check_jacobian(self, J, t):
        cond = np.linalg.cond(J) if np.all(np.isfinite(J)) else np.inf   # cond's SVD fails on NaN/inf
        if not np.isfinite(cond) or cond > 1e10:
            raise KinematicsError(f"the linkage is at a singular (dead-centre) pose at t = {t:.4g} s "
                                  f"(constraint Jacobian condition number {cond:.3g})")

    def residual(self, q, driver_values, drive="motors") -> float:
        points, drivers = self._constraints(drive)
        F, _ = self._residual_jacobian(q, points, drivers, driver_values)
        return float(np.max(np.abs(F)))

    def solve_motion(self, t, values, rates, accs, drive="motors", guess=None) -> "LinkageMotion":
        """Positions, velocities and accelerations of all bodies along driver histories
        (N × n_drivers). Newton runs on the whole batch of times at once, started from
        ``guess`` (N × nq or nq) or from the solution at the first time (continued from sample
        to sample when the drivers move by more than 0.5 rad); a branch jump between
        neighbouring samples is an error."""
        t = np.asarray(t, float)
        N = t.size
        values, rates, accs = (np.asarray(a, float).reshape(N, -1) for a in (values, rates, accs))
        points, drivers = self._constraints(drive)
        if guess is None or np.ndim(guess) == 1:
            q0 = self.solve_position(values[0], drive, guess, t[0])
            Q = np.tile(q0, (N, 1))
            if N > 1 and np.ptp(values, axis=0).max() > 0.5:   # a driver moves far: continue sample to sample
                for k in range(1, N):
                    pred = Q[k - 1] if k == 1 else 2 * Q[k - 1] - Q[k - 2]
                    Q[k] = self.solve_position(values[k], drive, pred, t[k])
        else:
            Q = np.array(guess, float).reshape(N, self.nq)
        for _ in range(60):
            F, J = self._residual_jacobian(Q, points, drivers, values)
            err = np.max(np.abs(F), axis=1)
            todo = err > 1e-13
            if not todo.any():
                break
            Q[todo] -= np.linalg.solve(J[todo], F[todo][..., None])[..., 0]
        else:
            k = int(np.argmax(err))
            if err[k] > 1e-9:
                raise KinematicsError(f"the linkage cannot be assembled at t = {t[k]:.4g} s "
                                      f"(loop-closure residual {err[k]:.3g} m)")
        ang = Q[:, 2::3]
        if N > 1 and np.max(np.abs(np.diff(ang, axis=0))) > 0.5:
            k = int(np.argmax(np.max(np.abs(np.diff(ang, axis=0)), axis=1))) + 1
            raise KinematicsError(f"the linkage jumps to another assembly mode near t = {t[k]:.4g} s "
                                  f"(refine the time grid or check the motion)")
        _, J = self._residual_jacobian(Q, points, drivers, values)
        finite = np.isfinite(J).all(axis=(1, 2))         # cond's SVD fails on NaN/inf
        cond = np.full(N, np.inf)
        if finite.any():
            cond[finite] = np.linalg.cond(J[finite])
        if not np.all(np.isfinite(cond)) or cond.max() > 1e10:
            k = int(np.argmax(np.where(np.isfinite(cond), cond, np.inf)))
            raise KinematicsError(f"the linkage is at a singular (dead-centre) pose at t = {t[k]:.4g} s "
                                  f"(constraint Jacobian condition number {cond[k]:.3g})")
        nd = len(drivers)
        rhs = np.zeros((N, self.nq))
        rhs[:, self.nq - nd:] = rates
        QD = np.linalg.solve(J, rhs[..., None])[..., 0]
        QDD = np.linalg.solve(J, self._gamma(Q, QD, points, drivers, accs)[..., None])[..., 0]
        return LinkageMotion(self, t, Q, QD, QDD)

    def motor_angles(self, motion: "LinkageMotion"):
        """Absolute motor angles (N × n_motors) and their rates and accelerations."""
        cols = []
        for j in self.motors:
            member = parse_point(j.a)[0]
            cols.append(motion.member_angle(member))
        ang = np.stack([c[0] for c in cols], axis=1)
        rate = np.stack([c[1] for c in cols], axis=1)
        acc = np.stack([c[2] for c in cols], axis=1)
        return ang, rate, acc


@dataclass(frozen=True)
class LinkageMotion:
    """Body coordinates q = (x_b, y_b, φ_b) and their rates over time (each N × 3·n_bodies)."""

    linkage: Linkage
    t: np.ndarray
    q: np.ndarray
    qd: np.ndarray
    qdd: np.ndarray

    def body(self, b):
        sl = slice(3 * b, 3 * b + 3)
        return self.q[:, sl], self.qd[:, sl], self.qdd[:, sl]

    def member_angle(self, member: str):
        b = self.linkage.body_of[member]
        off = self.linkage.layout[member].angle
        q, qd, qdd = self.body(b)
        return q[:, 2] + off, qd[:, 2], qdd[:, 2]

    def point(self, ref: str):
        """World position, velocity and acceleration (each N × 2) of a member point."""
        b, r = self.linkage.local_point(ref)
        return self.point_local(b, r)

    def point_local(self, b: int, r):
        q, qd, qdd = self.body(b)
        phi, w, al = q[:, 2], qd[:, 2], qdd[:, 2]
        c, s = np.cos(phi), np.sin(phi)
        rx = c * r[0] - s * r[1]
        ry = s * r[0] + c * r[1]
        pos = q[:, :2] + np.stack([rx, ry], 1)
        vel = qd[:, :2] + w[:, None] * np.stack([-ry, rx], 1)
        acc = qdd[:, :2] + al[:, None] * np.stack([-ry, rx], 1) - (w**2)[:, None] * np.stack([rx, ry], 1)
        return pos, vel, acc
