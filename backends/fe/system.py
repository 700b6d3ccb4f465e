"""The fe model of one run as a dynamical system, for model-based Lyapunov exponents.

State: ``[U, U̇, t]`` — the elastic coordinates and rates and the time (the system is
non-autonomous: the pose changes with time, so the time is part of the state, and ``set_state``
moves the run to the stored time). ``advance`` runs the backend's own integrator over the
precomputed pose data. Perturbations live in the (U, U̇) block (``perturbation_basis``)."""

from __future__ import annotations

import numpy as np

from ...errors import SimulationError


class FESystem:
    def __init__(self, sim, settings):
        self.sim = sim
        self.settings = settings
        self.motion, self.phi, self.phid, self.acc = sim.prepare(settings)
        self._cphi, self._sphi = np.ascontiguousarray(np.cos(self.phi)), np.ascontiguousarray(np.sin(self.phi))
        # RK4 substeps from the start pose, once (as a run does), not again at every advance
        self._nsub = sim.rk4_substeps(self.phi[0], self.acc[0], settings.dt)[0] if settings.method == "rk4" else 1
        n, N = sim.n_dof, self.phi.shape[0]
        self.U, self.V, self.A = np.zeros((N, n)), np.zeros((N, n)), np.zeros((N, n))
        U0, V0 = sim.initial_state(self.phi[0], self.acc[0])
        self.k = 0
        self._put(U0, V0)
        M, K, _ = sim.matrices()
        import scipy.linalg as sla
        w1 = float(np.sqrt(max(sla.eigh(K, M, eigvals_only=True, subset_by_index=[0, 0])[0], 1e-12)))
        self._weights = np.r_[np.ones(n), np.full(n, 1.0 / w1), 0.0]
        self._basis = np.vstack([np.eye(2 * n), np.zeros((1, 2 * n))])

    @property
    def time(self) -> float:
        return self.k * self.settings.dt

    def _put(self, U, V):
        self.U[self.k], self.V[self.k] = U, V
        self.A[self.k] = self.sim._accel(self.phi[self.k], self.acc[self.k], U, V)

    def get_state(self) -> np.ndarray:
        return np.r_[self.U[self.k], self.V[self.k], self.time]

    def set_state(self, state) -> None:
        n = self.sim.n_dof
        state = np.asarray(state, float)
        k = int(round(state[-1] / self.settings.dt))
        if not 0 <= k < self.phi.shape[0]:
            raise SimulationError(f"fe: state time {state[-1]} s lies outside the prepared run")
        self.k = k
        self._put(state[:n], state[n:2 * n])

    def state_weights(self) -> np.ndarray:
        """Weights of the distance norm: 1 on displacements, 1/ω1 on rates (same units), 0 on t."""
        return self._weights

    def perturbation_basis(self) -> np.ndarray:
        """Admissible perturbations: any (U, U̇), never the time."""
        return self._basis

    def station_positions(self) -> np.ndarray:
        """Positions of the members' points at the common stations now (see :mod:`.shapes`)."""
        from .shapes import station_positions
        return station_positions(self)

    def advance(self, duration: float) -> None:
        steps = int(round(duration / self.settings.dt))
        if steps < 1 or abs(steps * self.settings.dt - duration) > 1e-9 * max(1.0, duration):
            raise SimulationError(f"fe: advance({duration}) must be a positive multiple of dt = {self.settings.dt}")
        k1 = self.k + steps
        if k1 > self.phi.shape[0] - 1:
            raise SimulationError(f"fe: advance beyond the prepared run (t_end = {self.settings.t_end} s)")
        self._integrate(k1)
        self.k = k1

    def _integrate(self, k1):
        from . import kernels
        s = self.settings
        status = self.sim.run_kernel(s, self.phi, self.phid, self.acc, self._cphi, self._sphi, self._nsub,
                                     self.k, k1, self.U, self.V, self.A)
        if status != kernels.OK:
            raise self.sim.divergence(status, self.U, s)


class ClearanceSystem(FESystem):
    """The fe model with clearance joints as a dynamical system.

    State: ``[U, U̇, v⁻, t]`` — the elastic coordinates (the journals' and blocks' included) and
    rates, the approach velocity of every clearance joint's current impact (the contact law's
    memory: 0 in free flight) and the time. ``advance`` runs the clearance integrator
    (:class:`.clearance.ContactRun`: Newmark + Newton, substeps near contacts), the one
    ``simulate`` runs, from Ü given by the equation of motion at the start (so one advance from
    rest is ``simulate`` to round-off, and an advance from a set state is that from the same
    state reached by advancing). Perturbations live in the (U, U̇) block: v⁻ and t are carried, not
    perturbed, and weigh 0 in the distance (a perturbed trajectory that starts an impact at a
    different time gets its own v⁻ from its own crossing).

    The run's grid is prepared in windows of ``window`` steps (pose data for every step would
    take about 1 kB per step: long chaos runs), the next one planned from the step where an
    advance leaves the current one; the linkage's pose where two windows meet must agree (else
    the planning changed assembly branch: refused)."""

    window = 20_000

    def __init__(self, sim, settings, window: int | None = None):
        self.sim = sim
        self.settings = settings
        if window is not None:
            self.window = int(window)
        self.N = len(settings.time)
        self.nc = nc = len(sim.mesh.contacts)
        n = sim.n_dof
        self.w0 = self.w1 = None
        self._open(0)
        self.k = 0
        self.approach = np.zeros(nc)
        self._put(np.zeros(n), np.zeros(n), self.approach)
        # rates weigh 1/ω1 with ω1 the lowest elastic frequency at the test pose; the open joints'
        # free modes (zero frequency: the journal in its clearance) are not elastic ones; with no
        # elastic mode at all (rigid members only) the motor's speed stands for it
        import scipy.linalg as sla
        M, K, _ = sim.matrices()
        w2 = sla.eigh(K, M, eigvals_only=True)
        elastic = w2[w2 > 1e-8 * w2.max()] if w2.max() > 0 else w2[:0]
        w1 = float(np.sqrt(elastic.min())) if elastic.size else float(getattr(sim.model.trajectory, "omega", 1.0) or 1.0)
        self._weights = np.r_[np.ones(n), np.full(n, 1.0 / w1), np.zeros(nc + 1)]
        self._basis = np.vstack([np.eye(2 * n), np.zeros((nc + 1, 2 * n))])

    def _open(self, k0):
        """Prepare the window of grid steps k0 .. k0 + window (carrying the state at k0 over)."""
        from .clearance import ContactRun
        sim, s = self.sim, self.settings
        k1 = min(self.N - 1, k0 + self.window)
        motion = sim.plan(s, t=np.arange(k0, k1 + 1) * s.dt)
        carry = None
        if self.w0 is not None and self.w0 <= k0 <= self.w1:
            q_old = self.motion.linkage.q[k0 - self.w0]
            if np.abs(motion.linkage.q[0] - q_old).max() > 1e-8:
                raise SimulationError(f"fe: the linkage's pose at t = {k0 * s.dt:.6g} s differs between two planning "
                                      "windows (another assembly branch); the run cannot continue")
            i = k0 - self.w0
            carry = self.U[i].copy(), self.V[i].copy()
        self.motion = motion
        self.phi, self.phid, self.acc = sim._kin(motion)[:3]
        self.run = ContactRun(sim, s, motion, self.phi, self.acc)
        n, L = sim.n_dof, k1 - k0 + 1
        self.U, self.V, self.A = np.zeros((L, n)), np.zeros((L, n)), np.zeros((L, n))
        self.w0, self.w1 = k0, k1
        if carry is not None:
            self.U[0], self.V[0] = carry

    def _put(self, U, V, approach):
        self.run.forget_impacts()                   # no impact table across jumps between states
        i = self.k - self.w0
        self.U[i], self.V[i] = U, V
        self.approach = np.array(approach, float)
        self.A[i] = self.run.accel(i, self.U[i], self.V[i], self.approach)

    def get_state(self) -> np.ndarray:
        i = self.k - self.w0
        return np.r_[self.U[i], self.V[i], self.approach, self.time]

    def set_state(self, state) -> None:
        n, nc = self.sim.n_dof, self.nc
        state = np.asarray(state, float)
        if state.shape != (2 * n + nc + 1,):
            raise SimulationError(f"fe: a clearance system's state has {2 * n + nc + 1} entries "
                                  f"[U, U̇, approach velocities, t], got {state.shape}")
        k = int(round(state[-1] / self.settings.dt))
        if not 0 <= k < self.N:
            raise SimulationError(f"fe: state time {state[-1]} s lies outside the prepared run")
        if not self.w0 <= k <= self.w1:
            self._open(k)
        self.k = k
        self._put(state[:n], state[n:2 * n], state[2 * n:2 * n + nc])

    def perturbation_basis(self) -> np.ndarray:
        """Admissible perturbations: any (U, U̇), never the approach velocities or the time."""
        return self._basis

    def contact(self):
        """(penetration δ, normal force F_n) of every clearance joint now."""
        i = self.k - self.w0
        det = self.run.details(i, self.U[i], self.V[i], self.approach)
        return np.array([p.delta for p in det]), np.array([p.normal for p in det])

    def approach_velocities(self) -> np.ndarray:
        """(nc,): every clearance joint's impact memory now, the approach velocity v⁻ [m/s] of its
        contact under way (0 in free flight): the history state that sets the contact's damping."""
        return np.array(self.approach, float)

    def offset(self) -> np.ndarray:
        """(nc, 2): every clearance joint's journal centre relative to its bearing centre now, e
        [m] (``contact_ex``, ``contact_ey`` of a response), for records sampled from the system
        over runs too long for one response."""
        i = self.k - self.w0
        cm = self.run.cm
        S = cm.selectors(i)[0] if cm.rigid else np.stack(cm.S)
        return S @ self.U[i]

    def station_positions(self) -> np.ndarray:
        from types import SimpleNamespace

        from .shapes import station_positions
        return station_positions(SimpleNamespace(sim=self.sim, k=self.k - self.w0, phi=self.phi, U=self.U,
                                                 motion=self.motion))

    def _end(self, duration: float) -> int:
        """The grid index ``duration`` after now (a whole number of steps within the prepared run)."""
        steps = int(round(duration / self.settings.dt))
        if steps < 1 or abs(steps * self.settings.dt - duration) > 1e-9 * max(1.0, duration):
            raise SimulationError(f"fe: advance({duration}) must be a positive multiple of dt = {self.settings.dt}")
        k1 = self.k + steps
        if k1 > self.N - 1:
            raise SimulationError(f"fe: advance beyond the prepared run (t_end = {self.settings.t_end} s)")
        return k1

    def advance(self, duration: float) -> None:
        k1 = self._end(duration)
        # Ü at the start from the equation of motion, as set_state does, so that an advance from a
        # state is the same whether or not the state was set (Newton leaves Ü consistent only to
        # its tolerance)
        self._put(*self.get_state_parts())
        self._run_to(k1)

    def _run_to(self, k1, impacts=None):
        """The clearance integrator from now to grid index k1, opening windows on the way
        (``impacts``: a list that collects the impact table of every window left)."""
        while self.k < k1:
            if self.k >= self.w1:
                approach = self.approach
                if impacts is not None:
                    impacts.append(self._impacts())
                self._open(self.k)
                self.approach = approach
                self.A[0] = self.run.accel(0, self.U[0], self.V[0], self.approach)
            kk = min(k1, self.w1)
            self.approach = self.run.run(self.k - self.w0, kk - self.w0, self.U, self.V, self.A, self.approach)
            self.k = kk

    def _impacts(self):
        """The current window's impact table, its times (grid-relative there) in the run's time."""
        imp = self.run.impacts()
        imp[:, [1, 4]] += self.w0 * self.settings.dt
        return imp

    def sample(self, duration: float, every: int) -> dict:
        """Advance by ``duration`` as one uninterrupted run (the integration of ``simulate``, not
        a chain of advances: Ü is not re-evaluated between samples) and sample the contact
        variables after every ``every`` grid steps: a strided response for records too long for
        one (``simulate`` keeps every step). Returns ``t`` (m,), ``ex``, ``ey``, ``delta``, ``fn``
        (m, joints) at the samples and ``impacts``, the impact table's rows
        (:data:`flexchaos.results.IMPACT_VARS`) of the impacts that started in the span (one under
        way where a planning window ends is closed there: its end is NaN, its peak that of its
        part in the window)."""
        k1, every = self._end(duration), int(every)
        if every < 1 or (k1 - self.k) % every:
            raise SimulationError(f"fe: sample every {every} steps must divide the {k1 - self.k} steps of the span")
        m, nc = (k1 - self.k) // every, self.nc
        out = {"t": np.zeros(m), **{key: np.zeros((m, nc)) for key in ("ex", "ey", "delta", "fn")}}
        impacts = []
        self._put(*self.get_state_parts())       # as advance does; forgets the impact table
        for j in range(m):
            self._run_to(self.k + every, impacts)
            e = self.offset()
            delta, fn = self.contact()
            out["t"][j], out["ex"][j], out["ey"][j], out["delta"][j], out["fn"][j] = self.time, e[:, 0], e[:, 1], delta, fn
        impacts.append(self._impacts())
        self.run.forget_impacts()
        out["impacts"] = np.concatenate(impacts) if impacts else np.zeros((0, 6))
        return out

    def get_state_parts(self):
        i = self.k - self.w0
        return self.U[i], self.V[i], self.approach
