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

import math
from dataclasses import dataclass, field, replace
from functools import cached_property

import numpy as np

from ..errors import KinematicsError, ModelError
from .disjoint import DisjointSets
from .lu import lu_factor, lu_solve
from .schema import RobotModel, parse_point

S = np.array([[0.0, -1.0], [1.0, 0.0]])
#: Largest driver change [rad] between the samples on which ``solve_motion`` continues Newton one
#: by one along a far-moving driver; the samples between start from interpolation.
CONTINUATION_STEP = 0.05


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
        q = self.assembly_guess(driver_values, drive) if guess is None else np.array(guess, float)
        for _ in range(max_iter):
            F, J = self._residual_jacobian(q, *self._constraints(drive), driver_values)
            if np.max(np.abs(F)) < tol:
                return q
            self._check_jacobian(J, t)
            q = q - np.linalg.solve(J, F)
        F, _ = self._residual_jacobian(q, *self._constraints(drive), driver_values)
        if np.max(np.abs(F)) > 1e-9:
            raise KinematicsError(f"the linkage cannot be assembled at t = {t:.4g} s "
                                  f"(loop-closure residual {np.max(np.abs(F)):.3g} m after {max_iter} Newton steps)")
        return q

    def _check_jacobian(self, J, t):
        self._check_conditioning(J[None], np.array([t]))

    def residual(self, q, driver_values, drive="motors") -> float:
        F, _ = self._residual_jacobian(q, *self._constraints(drive), driver_values)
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
        tracked = False
        if guess is None or np.ndim(guess) == 1:
            q0 = self.solve_position(values[0], drive, guess, t[0])
            Q = np.tile(q0, (N, 1))
            if N > 1 and np.ptp(values, axis=0).max() > 0.5:   # a driver moves far: continue along it
                Q, tracked = self._continue(q0, t, values, drive)
        else:
            Q = np.array(guess, float).reshape(N, self.nq)
        same = guess is None or np.ndim(guess) == 1       # every row starts from q0: one Jacobian
        for _ in range(60):
            F, J = self._residual_jacobian(Q, points, drivers, values)
            err = np.max(np.abs(F), axis=1)
            todo = ~(err <= 1e-13)                        # NaN stays to do
            if not todo.any():
                break
            if same and (Q == Q[0]).all():
                Q[todo] -= np.linalg.solve(J[0], F[todo].T).T
            else:
                LU, piv, _ = lu_factor(J[todo])
                Q[todo] -= lu_solve(LU, piv, F[todo])
            same = False
        else:
            k = int(np.argmax(err))
            if not err[k] <= 1e-9:
                raise KinematicsError(f"the linkage cannot be assembled at t = {t[k]:.4g} s "
                                      f"(loop-closure residual {err[k]:.3g} m)")
            _, J = self._residual_jacobian(Q, points, drivers, values)
        ang = Q[:, 2::3]
        # a coarse grid (drivers more than CONTINUATION_STEP apart) was tracked through sub-steps, so its
        # large angle changes between samples are the motion, not a jump
        if N > 1 and not tracked and np.max(np.abs(np.diff(ang, axis=0))) > 0.5:
            k = int(np.argmax(np.max(np.abs(np.diff(ang, axis=0)), axis=1))) + 1
            raise KinematicsError(f"the linkage jumps to another assembly mode near t = {t[k]:.4g} s "
                                  f"(refine the time grid or check the motion)")
        LU, piv, logdet = lu_factor(J)                    # one factorisation: the check and both solves
        self._check_conditioning(J, t, logdet)
        nd = len(drivers)
        rhs = np.zeros((N, self.nq))
        rhs[:, self.nq - nd:] = rates
        QD = lu_solve(LU, piv, rhs)
        QDD = lu_solve(LU, piv, self._gamma(Q, QD, points, drivers, accs))
        return LinkageMotion(self, t, Q, QD, QDD, factors=(drive, LU, piv, logdet))

    def _continue(self, q0, t, values, drive):
        """Start guesses along driver histories that move far: Newton continued from sample to
        sample on the samples at most ``CONTINUATION_STEP`` rad apart in every driver (each from
        the secant prediction of the two before), every other sample from the linear
        interpolation between its neighbours there (the batched Newton of ``solve_motion``
        refines all rows; interpolating over 0.05 rad leaves about 1e-4 rad to correct). Samples
        further apart than that are reached through sub-steps of at most ``CONTINUATION_STEP`` (a
        coarse grid of a fast motion stays on its assembly branch). Returns (guesses, whether
        sub-steps were taken)."""
        N = t.size
        step = np.abs(np.diff(values, axis=0)).max(axis=1)
        cum = np.concatenate([[0.0], np.cumsum(step)])
        bins = np.floor(cum / CONTINUATION_STEP)
        keep = np.flatnonzero(np.r_[True, bins[1:] != bins[:-1]])
        if keep[-1] != N - 1:
            keep = np.r_[keep, N - 1]
        Qk = np.empty((keep.size, self.nq))
        Qk[0] = q0
        tracked = False
        for i in range(1, keep.size):
            k = keep[i]
            if i == 1:
                pred = Qk[0]
            else:
                r = (cum[k] - cum[keep[i - 1]]) / max(cum[keep[i - 1]] - cum[keep[i - 2]], 1e-300)
                pred = Qk[i - 1] + r * (Qk[i - 1] - Qk[i - 2])
            j = keep[i - 1]
            n_sub = int(np.ceil(np.abs(values[k] - values[j]).max() / CONTINUATION_STEP - 1e-12))
            if n_sub > 1:                   # far apart: follow the branch through sub-steps
                tracked = True
                q = Qk[i - 1]
                for m in range(1, n_sub):
                    q = self.solve_position(values[j] + (values[k] - values[j]) * m / n_sub, drive, q, t[k])
                pred = q
            Qk[i] = self.solve_position(values[k], drive, pred, t[k])
        if keep.size == N:
            return Qk, tracked
        x = np.arange(N)
        return np.stack([np.interp(x, keep, Qk[:, j]) for j in range(self.nq)], axis=1), tracked

    def _check_conditioning(self, J, t, logdet=None):
        found = worst_conditioned(J, 1e10, logdet)
        if found is not None:
            k, cond = found
            raise KinematicsError(f"the linkage is at a singular (dead-centre) pose at t = {t[k]:.4g} s "
                                  f"(constraint Jacobian condition number {cond:.3g})")

    def redrive(self, motion: "LinkageMotion", drive: str = "motors") -> "LinkageMotion":
        """``motion`` (solved with another drive) checked as the solution for ``drive``: the
        same positions, velocities and accelerations, since the constraints are shared and the
        new drivers' values are read off the motion itself. What :meth:`solve_motion` with
        ``guess=motion.q`` would check is checked (loop closure, conditioning of the new
        constraint Jacobian); its two linear solves, which give the same rates to round-off,
        are skipped."""
        points, drivers = self._constraints(drive)
        values = np.stack([motion.q[:, 3 * b + 2] + off for b, off, _ in drivers], axis=1)
        F, J = self._residual_jacobian(motion.q, points, drivers, values)
        if np.max(np.abs(F)) > 1e-13:
            rates = np.stack([motion.qd[:, 3 * b + 2] for b, _, _ in drivers], axis=1)
            accs = np.stack([motion.qdd[:, 3 * b + 2] for b, _, _ in drivers], axis=1)
            return self.solve_motion(motion.t, values, rates, accs, drive, guess=motion.q)
        self._check_conditioning(J, motion.t, self._redriven_logdet(motion, drive))
        return replace(motion, factors=None)          # the factors are the other drive's

    def _redriven_logdet(self, motion, drive):
        """log|det| of the ``drive`` Jacobian at ``motion``: from the factors of the drive it was
        solved with, if known, by the matrix determinant lemma (the two Jacobians differ only in
        their driver rows, unit rows e_c: J' = J + U Vᵀ with U the driver rows' unit vectors and
        V the differences of their columns, det J' = det J · det(I + Vᵀ J⁻¹ U)), else by a new
        factorisation."""
        _, drivers = self._constraints(drive)
        if motion.factors is None or motion.factors[0] == drive:
            points, _ = self._constraints(drive)
            _, J = self._residual_jacobian(motion.q, points, drivers,
                                           np.stack([motion.q[:, 3 * b + 2] + off for b, off, _ in drivers], axis=1))
            return lu_factor(J)[2]
        old, LU, piv, logdet = motion.factors
        _, old_drivers = self._constraints(old)
        nd, N = len(drivers), motion.q.shape[0]
        rows = self.nq - nd + np.arange(nd)
        c_new = np.array([3 * b + 2 for b, _, _ in drivers])
        c_old = np.array([3 * b + 2 for b, _, _ in old_drivers])
        D = np.tile(np.eye(nd), (N, 1, 1))
        for i, r in enumerate(rows):
            e = np.zeros((N, self.nq))
            e[:, r] = 1.0
            X = lu_solve(LU, piv, e)
            D[:, :, i] += X[:, c_new] - X[:, c_old]
        return logdet + np.linalg.slogdet(D)[1]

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
    #: (drive, LU, pivots, log|det|) of the constraint Jacobians it was solved with, if known
    factors: tuple | None = field(default=None, repr=False, compare=False)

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

    @cached_property
    def _turns(self) -> dict:
        """cos φ_b, sin φ_b, φ̇_b² of each body (computed once: point_local runs per mesh node)."""
        return {}

    def point_local(self, b: int, r):
        q, qd, qdd = self.body(b)
        if b not in self._turns:
            self._turns[b] = (np.cos(q[:, 2]), np.sin(q[:, 2]), qd[:, 2] ** 2)
        c, s, w2 = self._turns[b]
        w, al = qd[:, 2], qdd[:, 2]
        rx = c * r[0] - s * r[1]
        ry = s * r[0] + c * r[1]
        pos, vel, acc = np.empty((3, q.shape[0], 2))
        pos[:, 0], pos[:, 1] = q[:, 0] + rx, q[:, 1] + ry
        vel[:, 0], vel[:, 1] = qd[:, 0] - w * ry, qd[:, 1] + w * rx
        acc[:, 0], acc[:, 1] = qdd[:, 0] - al * ry - w2 * rx, qdd[:, 1] + al * rx - w2 * ry
        return pos, vel, acc


def worst_conditioned(J, limit: float, logdet=None):
    """(index, 2-norm condition number) of the worst-conditioned matrix in the stack ``J``
    (N × n × n) if any exceeds ``limit`` or is not finite, else None.

    A cheap screen clears most matrices without an SVD: κ₂(J) < (2/|det J|)(‖J‖_F/√n)^n
    (Guggenheimer, Edelman and Johnson, College Math. J. 26, 1995); only the matrices the
    bound does not clear get their exact condition number (``numpy.linalg.cond``). ``logdet``:
    log|det J| if known (e.g. from :func:`.lu.lu_factor`)."""
    n = J.shape[-1]
    finite = np.isfinite(J).all(axis=(1, 2))
    with np.errstate(all="ignore"):
        if logdet is None:
            logdet = np.linalg.slogdet(np.where(finite[:, None, None], J, 0.0))[1]
        fro = np.sqrt(np.einsum("kij,kij->k", J, J))
        log_bound = math.log(2.0) - logdet + n * np.log(fro / math.sqrt(n))
    suspect = np.nonzero(~(finite & (log_bound < math.log(limit))))[0]
    if suspect.size == 0:
        return None
    cond = np.full(suspect.size, np.inf)
    ok = finite[suspect]
    if ok.any():
        cond[ok] = np.linalg.cond(J[suspect[ok]])       # cond's SVD fails on NaN/inf
    cond = np.where(np.isfinite(cond), cond, np.inf)
    i = int(np.argmax(cond))
    return (int(suspect[i]), float(cond[i])) if not cond[i] <= limit else None
