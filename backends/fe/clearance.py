"""fe with clearance joints: the two sides of a clearance pin are separate coordinates joined by
the contact force of :mod:`flexchaos.backends.contact`, so Eq. (23) becomes nonlinear:

    M(t)Ü + C(t)U̇ + K(t)U = F(t) + F_c(U, U̇)

The journal's relative position is ``e = U_journal − U_bearing`` (the nominal pins coincide: the
rigid motion is the ideal mechanism's); on a slider the bearing is the block, one coordinate along
the axis carrying the block's mass. Integrator: Newmark-β (the model's β, γ) with Newton
iterations on the contact force and its Jacobian in every step (backtracking on the residual:
friction's kink at a slip reversal makes full steps cycle); a step in which a contact is
on (at its start or end), or whose Newton iterations do not converge, is repeated in 8, then 64
substeps (the matrices interpolated linearly in time between the grid poses): that resolves the
start of each impact, its approach velocity and the contact oscillation (a contact of linearised
stiffness k_c = ∂F_n/∂δ on a mass m needs dt/8 well below 1/sqrt(k_c/m)). Inside the substeps
the event test is off (they are the resolution). The contact quantities of every clearance joint go into the
response (``contact_ex``, ``contact_ey``, ``contact_delta``, ``contact_fn``)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ... import results
from ...errors import SimulationError
from ..contact import ContactLaw, approach_velocity
from . import kernels

SUBSTEPS = (8, 64)         # substeps of a grid step with a contact event or a failed Newton solve
NEWTON_MAX = 25


@dataclass
class Contact:
    """One clearance joint in fe coordinates (−1: a fixed coordinate, zero)."""
    joint: str
    law: ContactLaw
    journal: np.ndarray            # (2,) translation coordinates of the journal node
    bearing: np.ndarray            # (2,) of the bearing node ((−1, −1) on a slider)
    block: int                     # the slider block's coordinate (−1 on a pin)
    axis: np.ndarray               # (2,) the slider axis (unit)
    block_mass: float
    journal_rot: int               # elastic rotation coordinate of the journal node (or −1)
    bearing_rot: int
    journal_member: str
    bearing_member: str | None
    journal_node: int
    journal_body: int = -1         # the journal's member as a rigid body (Mesh.rigid_bodies index), or −1
    journal_point: str = ""
    bearing_body: int = -1         # the bearing's likewise (pins only)
    bearing_point: str | None = None

    def selector(self, n: int) -> np.ndarray:
        """S (2, n) with e = S U."""
        S = np.zeros((2, n))
        for c in range(2):
            if self.journal[c] >= 0:
                S[c, self.journal[c]] += 1.0
            if self.bearing[c] >= 0:
                S[c, self.bearing[c]] -= 1.0
            if self.block >= 0:
                S[c, self.block] -= self.axis[c]
        return S

    def rotations(self, n: int) -> np.ndarray:
        """R (2, n) with the elastic (ω_journal, ω_bearing) = R U̇."""
        R = np.zeros((2, n))
        if self.journal_rot >= 0:
            R[0, self.journal_rot] = 1.0
        if self.bearing_rot >= 0:
            R[1, self.bearing_rot] = 1.0
        return R


class ContactModel:
    """The contact forces of all clearance joints of a mesh, in generalized coordinates.

    e = S(t) U, ė = S(t) U̇ + Ṡ(t) U: S is constant but for a side on a rigid body, whose rotation
    Θ moves the point by Θ k × r(t) (r from the body's reference point, turning with the body);
    ``att`` (nc, 2, N, 4) keeps (r_x, r_y, ṙ_x, ṙ_y) of the journal and the bearing side,
    ``att_dof`` (nc, 2) their Θ coordinates (−1: not on a rigid body)."""

    def __init__(self, sim, motion):
        mesh = sim.mesh
        self.n = n = mesh.n_dof
        self.contacts = mesh.contacts
        self.S = [c.selector(n) for c in self.contacts]
        self.R = [c.rotations(n) for c in self.contacts]
        N = motion.t.size
        self.att = np.zeros((len(self.contacts), 2, N, 4))
        self.att_dof = -np.ones((len(self.contacts), 2), np.int64)
        for i, c in enumerate(self.contacts):
            for side, (body, point) in enumerate(((c.journal_body, c.journal_point), (c.bearing_body, c.bearing_point))):
                if body < 0:
                    continue
                rb = mesh.rigid_bodies[body]
                p, v, _ = motion.linkage.point(point)
                p0, v0, _ = motion.linkage.point(rb.ref)
                self.att[i, side, :, :2], self.att[i, side, :, 2:] = p - p0, v - v0
                self.att_dof[i, side] = rb.dofs[2]
        self.rigid = bool((self.att_dof >= 0).any())
        # nominal angular velocities of the journal's and the bearing's members on the grid
        self.omega_nominal = []
        for c in self.contacts:
            wj = motion.linkage.member_angle(c.journal_member)[1]
            wb = motion.linkage.member_angle(c.bearing_member)[1] if c.bearing_member else np.zeros_like(wj)
            self.omega_nominal.append(np.stack([wj, wb], axis=1))

    def selectors(self, k):
        """S and Ṡ (nc, 2, n) at grid index k."""
        from .clearance_kernel import selectors
        S, Sd = np.empty((len(self.S), 2, self.n)), np.empty((len(self.S), 2, self.n))
        selectors(np.ascontiguousarray(np.stack(self.S)), self.att_dof, self.att, k, 1.0, S, Sd)
        return S, Sd

    def state(self, U, V):
        """(δ, δ̇) of every contact."""
        out = []
        for c, S in zip(self.contacts, self.S):
            e, ed = S @ U, S @ V
            d = float(np.hypot(*e))
            out.append((d - c.law.radial, float(e @ ed / d) if d > 0 else 0.0))
        return out

    def forces(self, U, V, approach, omega_nom, k=None):
        """F_c, ∂F_c/∂U, ∂F_c/∂U̇ and the per-contact details at (U, U̇); at grid index ``k`` with
        the selectors there (needed with rigid bodies), else with the constant ones."""
        n = self.n
        f = np.zeros(n)
        dU = np.zeros((n, n))
        dV = np.zeros((n, n))
        details = []
        if k is not None and self.rigid:
            Ss, Sds = self.selectors(k)
        else:
            Ss, Sds = self.S, [None] * len(self.S)
        for i, (c, S, Sd, R) in enumerate(zip(self.contacts, Ss, Sds, self.R)):
            w = omega_nom[i] + R @ V
            edot = S @ V if Sd is None else S @ V + Sd @ U
            p = c.law.pin(S @ U, edot, approach[i], w[0], w[1])
            details.append(p)
            if not p.in_contact:
                continue
            f += S.T @ p.force + R.T @ p.torque
            dU += S.T @ p.dforce_de @ S + R.T @ p.dtorque_de @ S
            if Sd is not None:
                dU += S.T @ p.dforce_dedot @ Sd + R.T @ p.dtorque_dedot @ Sd
            dV += S.T @ (p.dforce_dedot @ S + p.dforce_domega @ R) + R.T @ (p.dtorque_dedot @ S + p.dtorque_domega @ R)
        return f, dU, dV, details


def rigid_data(mesh, motion):
    """The free rigid bodies' (``Mesh.rigid_bodies``) data for ``clearance_kernel.add_rigid``:
    coordinates (nb, 3), mass and centroidal inertia (nb, 2), and on the grid (nb, N, 5) the
    centre of mass from the reference point r_c, its nominal acceleration a_c and the angular
    acceleration φ̈."""
    bodies = mesh.rigid_bodies
    N = motion.t.size
    dofs = np.array([b.dofs for b in bodies], np.int64).reshape(-1, 3)
    const = np.array([(b.mass, b.inertia) for b in bodies], float).reshape(-1, 2)
    data = np.zeros((len(bodies), N, 5))
    for i, b in enumerate(bodies):
        pc, _, ac = motion.linkage.point(f"{b.member}@{b.centroid!r}")
        p0, _, _ = motion.linkage.point(b.ref)
        data[i, :, :2], data[i, :, 2:4] = pc - p0, ac
        data[i, :, 4] = motion.linkage.member_angle(b.member)[2]
    return dofs, const, data


def add_rigid_pose(mesh, motion, k, g, M, F):
    """M, F += the free rigid bodies' mass and nominal inertia and gravity loads at grid index k."""
    if mesh.rigid_bodies:
        from .clearance_kernel import add_rigid
        add_rigid(*rigid_data(mesh, motion), k, float(g[0]), float(g[1]), M, F)


def add_blocks(mesh, acc, g, M, F):
    """The slider blocks' mass and loads: m on the block coordinate, m (g − a_nominal)·axis."""
    for c in mesh.contacts:
        if c.block >= 0:
            M[c.block, c.block] += c.block_mass
            a = acc[c.journal_node, :2]
            F[c.block] += c.block_mass * float((np.asarray(g) - a) @ c.axis)


class ContactRun:
    """Newmark-β with Newton iterations on the contact forces over one run's grid: the simulation's
    integrator and the dynamical system's (:class:`.system.ClearanceSystem`). The state at a grid
    index is (U, U̇, Ü) and the impacts' approach velocities (the contact law's memory)."""

    def __init__(self, sim, settings, motion, phi, acc, compiled: bool = True, locate: bool | None = None):
        self.sim, self.settings, self.phi, self.acc = sim, settings, phi, acc
        self.cm = ContactModel(sim, motion)
        self.nc = len(self.cm.contacts)
        self.rigid = rigid_data(sim.mesh, motion)
        self.tol_u = 1e-6 * min(c.law.radial for c in self.cm.contacts)   # Newton: increments below 1e-6 c
        self.tol_delta = 1e-6 * min(c.law.radial for c in self.cm.contacts)   # located starts: |δ| below 1e-6 c
        self.stats = {"substepped_steps": 0, "newton_iterations": 0, "impacts": 0}
        self.compiled = bool(compiled)
        self.locate = self.compiled if locate is None else bool(locate)
        if self.locate and not self.compiled:
            raise ValueError("ContactRun: located contact starts need the compiled loop")
        if self.cm.rigid and not self.compiled:
            raise ValueError("ContactRun: clearance joints on rigid bodies need the compiled loop")
        self._imp = np.full((max(64, phi.shape[0] * self.nc // 20), 6), np.nan)
        self._nimp = 0
        self._open = np.full(self.nc, -1, np.int64)
        if self.compiled:
            cs, mesh = self.cm.contacts, sim.mesh
            self._cphi, self._sphi = np.ascontiguousarray(np.cos(phi)), np.ascontiguousarray(np.sin(phi))
            self._acc = np.ascontiguousarray(acc)
            self._contact_args = (
                np.ascontiguousarray(np.stack(self.cm.S)), np.ascontiguousarray(np.stack(self.cm.R)),
                np.array([c.block for c in cs], np.int64), np.array([c.axis for c in cs], float),
                np.array([c.block_mass for c in cs], float), np.array([c.journal_node for c in cs], np.int64),
                np.ascontiguousarray(np.stack(self.cm.omega_nominal)),
                np.array([c.law.parameters() for c in cs], float), self.cm.att_dof, np.ascontiguousarray(self.cm.att),
                *self.rigid, self.tol_u, np.array(SUBSTEPS, np.int64), NEWTON_MAX)
            self._mesh_args = sim._args()

    def matrices(self, k):
        from .clearance_kernel import add_rigid
        sim = self.sim
        M, K, F = kernels.assemble_pose(sim.mesh, np.cos(self.phi[k]), np.sin(self.phi[k]), self.acc[k], sim.g,
                                        sim.geometric)
        add_blocks(sim.mesh, self.acc[k], sim.g, M, F)
        add_rigid(*self.rigid, k, float(sim.g[0]), float(sim.g[1]), M, F)
        return M, K, F

    def omega(self, k):
        return [w[k] for w in self.cm.omega_nominal]

    def accel(self, k, u, v, approach):
        """Ü from the equation of motion at grid index k."""
        M, K, F = self.matrices(k)
        fc, _, _, _ = self.cm.forces(u, v, approach, self.omega(k), k)
        return np.linalg.solve(M, F + fc - (self.sim.alpha * M + self.sim.beta * K) @ v - K @ u)

    def details(self, k, u, v, approach):
        return self.cm.forces(u, v, approach, self.omega(k), k)[3]

    def newton(self, M, K, F, u0, v0, a0, h, appr, om):
        """One Newmark step of length h from (u0, v0, a0) with the matrices M, K, F at its end:
        (u1, v1, a1, approach, event) or None when Newton fails."""
        cm, stats, tol_u = self.cm, self.stats, self.tol_u
        nb, ng = self.sim.model.solver.newmark_beta, self.sim.model.solver.newmark_gamma
        C = self.sim.alpha * M + self.sim.beta * K
        st0 = cm.state(u0, v0)

        def residual(a1):
            u1 = u0 + h * v0 + h * h * ((0.5 - nb) * a0 + nb * a1)
            v1 = v0 + h * ((1.0 - ng) * a0 + ng * a1)
            st1 = cm.state(u1, v1)
            trial = np.array([approach_velocity(s0[0], s1[0], s0[1], s1[1], ap) for s0, s1, ap in zip(st0, st1, appr)])
            f, dU, dV, _ = cm.forces(u1, v1, trial, om)
            return M @ a1 + C @ v1 + K @ u1 - F - f, dU, dV, st1, trial

        a1 = a0.copy()
        r, dU, dV, st1, trial = residual(a1)
        for it in range(NEWTON_MAX):
            J = M + ng * h * (C - dV) + nb * h * h * (K - dU)
            da = np.linalg.solve(J, -r)
            stats["newton_iterations"] += 1
            if not np.all(np.isfinite(da)):
                return None
            if nb * h * h * np.max(np.abs(da)) <= tol_u:
                a1 = a1 + da
                r, dU, dV, st1, trial = residual(a1)
                # an impact starts or ends, or a contact is on: resolve the step in substeps
                event = any(s0[0] > 0 or s1[0] > 0 for s0, s1 in zip(st0, st1))
                return (u0 + h * v0 + h * h * ((0.5 - nb) * a0 + nb * a1), v0 + h * ((1.0 - ng) * a0 + ng * a1),
                        a1, trial, event)
            # backtracking on the residual: the friction law's kink at slip reversal (and the
            # no-adhesion cut) would otherwise make full Newton steps cycle across it
            lam, norm0 = 1.0, np.linalg.norm(r)
            while True:
                out = residual(a1 + lam * da)
                if np.linalg.norm(out[0]) < norm0 or lam < 1e-6:
                    break
                lam *= 0.5
            a1 = a1 + lam * da
            r, dU, dV, st1, trial = out
        return None

    def run(self, k0, k1, U, V, A, approach, rec=None, bar=None):
        """Integrate from grid index k0 (rows k0 of U, V, A given, with the approach velocities
        ``approach``) to k1, in place, recording the contacts into ``rec`` (4, N, nc: ex, ey, δ, F_n)
        if given; returns the approach velocities at k1."""
        if self.compiled:
            return self._run_compiled(k0, k1, U, V, A, approach, rec, bar)
        sim, cm, stats, dt = self.sim, self.cm, self.stats, self.settings.dt
        approach = np.array(approach, float)
        M0, K0, F0 = self.matrices(k0)
        for k in range(k0 + 1, k1 + 1):
            M1, K1, F1 = self.matrices(k)
            om1 = self.omega(k)
            out = self.newton(M1, K1, F1, U[k - 1], V[k - 1], A[k - 1], dt, approach, om1)
            if out is None or out[4]:
                stats["substepped_steps"] += 1
                for m in SUBSTEPS:
                    u, v, a, ap = U[k - 1], V[k - 1], A[k - 1], approach
                    ok, hits = True, 0
                    for j in range(1, m + 1):
                        tau = j / m
                        Mj, Kj, Fj = (M0 + tau * (M1 - M0), K0 + tau * (K1 - K0), F0 + tau * (F1 - F0))
                        omj = [w[k - 1] + tau * (w[k] - w[k - 1]) for w in cm.omega_nominal]
                        sub = self.newton(Mj, Kj, Fj, u, v, a, dt / m, ap, omj)
                        if sub is None:
                            ok = False
                            break
                        hits += sum(1 for x, y in zip(ap, sub[3]) if x == 0.0 and y > 0.0)
                        u, v, a, ap = sub[:4]
                    if ok:
                        stats["impacts"] += hits           # the impacts of the substeps that stand
                        out = (u, v, a, ap, False)
                        break
                else:
                    raise SimulationError(f"fe: the contact step at t = {k * dt:.6g} s did not converge in "
                                          f"{SUBSTEPS[-1]} substeps of {dt / SUBSTEPS[-1]:.3g} s (Newton on the contact force)")
            else:
                stats["impacts"] += sum(1 for x, y in zip(approach, out[3]) if x == 0.0 and y > 0.0)
            U[k], V[k], A[k], approach = out[:4]
            if not np.all(np.abs(U[k]) < sim.bounds):
                raise sim.divergence(k, U, self.settings)
            if rec is not None:
                _record(rec, k, cm, U[k], self.details(k, U[k], V[k], approach))
            M0, K0, F0 = M1, K1, F1
            if bar is not None and k % 1000 == 0:
                bar.update(1000)
        return approach

    def _run_compiled(self, k0, k1, U, V, A, approach, rec, bar):
        from . import clearance_kernel as ck
        sim, s = self.sim, self.settings
        sv = sim.model.solver
        approach = np.array(approach, float)
        record = rec is not None
        rec_arr = rec if record else np.zeros((4, 1, self.nc))
        chunk = 5000
        k = k0
        while k < k1:
            kk = min(k1, k + chunk)
            saved = approach.copy(), self._open.copy(), self._nimp, self._imp[self._open[self._open >= 0]].copy()
            while True:
                stats = np.array([0, 0, 0, self._nimp], np.int64)
                status, where = ck.contact_newmark(
                    *self._mesh_args, self._cphi, self._sphi, self._acc, float(sim.g[0]), float(sim.g[1]),
                    sim.alpha, sim.beta, s.dt, sv.newmark_beta, sv.newmark_gamma, sim.bounds, *self._contact_args,
                    k, kk, U, V, A, approach, rec_arr, record, stats, self.locate, self.tol_delta, self._imp, self._open)
                if status != ck.FULL:
                    break
                # the impact table is full: grow it and run the chunk again from its start
                self._imp = np.concatenate([self._imp, np.full_like(self._imp, np.nan)])
                approach[:] = saved[0]
                self._open[:] = saved[1]
                self._imp[self._open[self._open >= 0]] = saved[3]
                self._nimp = saved[2]
            self._nimp = int(stats[3])
            for key, x in zip(("substepped_steps", "newton_iterations", "impacts"), stats[:3]):
                self.stats[key] += int(x)
            if status == ck.DIVERGED:
                raise sim.divergence(where, U, s)
            if status == ck.NOT_CONVERGED:
                raise SimulationError(f"fe: the contact step at t = {where * s.dt:.6g} s did not converge in "
                                      f"{SUBSTEPS[-1]} substeps of {s.dt / SUBSTEPS[-1]:.3g} s (Newton on the contact force)")
            if status == ck.INDEFINITE:
                raise SimulationError(f"fe: the stiffness matrix is not positive definite at t = {where * s.dt:.6g} s "
                                      "(geometric stiffness with a free journal)")
            if bar is not None:
                bar.update(kk - k)
            k = kk
        return approach

    def impacts(self) -> np.ndarray:
        """The impacts recorded so far by the compiled loop, one row each: (joint index, start time
        [s], approach velocity v⁻ [m/s], peak normal force [N], end time [s] (NaN: still on), peak
        penetration [m])."""
        return self._imp[:self._nimp].copy()

    def forget_impacts(self):
        """Drop the impact table (a dynamical system jumping between states keeps none)."""
        self._nimp = 0
        self._open[:] = -1


def integrate(sim, settings, motion, phi, acc, progress=False, compiled=True, locate=None):
    """Newmark-β with Newton iterations on the contact forces over the run's grid, from rest;
    returns U, V, A (N × n), the contact record (4, N, nc: ex, ey, δ, F_n), the impacts
    (``ContactRun.impacts``; None from the Python loop) and info. ``compiled``: the numba kernel
    (default, with located contact starts unless ``locate=False``) or the Python loop (the
    reference, without location)."""
    N, n = phi.shape[0], sim.n_dof
    run = ContactRun(sim, settings, motion, phi, acc, compiled=compiled, locate=locate)
    nc = run.nc
    U, V, A = np.zeros((N, n)), np.zeros((N, n)), np.zeros((N, n))
    rec = np.zeros((4, N, nc))
    approach = np.zeros(nc)
    A[0] = run.accel(0, U[0], V[0], approach)
    _record(rec, 0, run.cm, U[0], run.details(0, U[0], V[0], approach))
    bar = sim.progress(settings, N - 1, enabled=progress and N > 10000)
    run.run(0, N - 1, U, V, A, approach, rec=rec, bar=bar)
    bar.finish()                # the Python loop reports every 1000 steps
    bar.close()
    info = {"method": settings.method,
            "contact_integrator": "newmark + newton, substeps " + "/".join(map(str, SUBSTEPS))
            + (", located contact starts" if run.locate else ""),
            "contact_loop": "compiled" if compiled else "python", **run.stats}
    return U, V, A, rec, (run.impacts() if compiled else None), info


def _record(rec, k, cm, u, details):
    for i, (S, p) in enumerate(zip(cm.selectors(k)[0] if cm.rigid else cm.S, details)):
        rec[0, k, i], rec[1, k, i] = S @ u
        rec[2, k, i] = p.delta
        rec[3, k, i] = p.normal


def contact_variables(rec, contacts, impacts=None, t_end=None) -> dict:
    """The contact record and the impacts as response variables (:func:`flexchaos.results.contact_variables`,
    the variables every backend writes)."""
    return results.contact_variables(rec, [c.joint for c in contacts], impacts, t_end)
