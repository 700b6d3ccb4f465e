"""The ``exudyn`` backend: the robot as geometrically exact ANCF cable beams in Exudyn 1.13.

A nonlinear, fully coupled model (large rigid motion and elastic deformation in one set of
absolute nodal coordinates), built from the same YAML as the KED ``fe`` backend (see
:mod:`.build`). The motors follow the shared rigid kinematics through prescribed hub angles;
outputs are defined exactly as in ``fe``: the wrist-tip position, tangent angle and their rates
and accelerations minus those of the rigid motion, sampled on the run's grid.

Integrator: Exudyn's implicit index-3 generalized-α (``generalized_alpha``, spectral radius
``spectral_radius``) with ``substeps`` internal steps per output step ``dt``. (Index-3 Newmark
with γ = 1/2, the model's default for ``fe``, has no numerical damping of the constraint
forces and fails within the first steps here; it is not offered.)

The run's time grid, the rigid motion, its subtraction, the divergence check (wrist displacement
against the tool member's length × ``divergence_bound``, rotation against ``divergence_bound``
rad), the provenance and the delivered damping (complex eigenvalues of the constrained system at
the start pose, through the generalized-α step map at the internal step) come from
:class:`~flexchaos.backends.base.Simulator`. The model's ``initial_state: static`` is not a
declared feature: such a model is refused when the backend is created."""

from __future__ import annotations

import math
import time

import numpy as np
import xarray as xr

import exudyn as exu

from ...errors import DivergenceError, SimulationError, UnsupportedFeature
from ...models.motion import pose_motion
from ...models.schema import parse_point
from ...results import contact_variables, modes_dataset, response_dataset
from ..base import DIVERGENCE_BOUND, RunSettings, Simulator
from ..damping import delivered
from ..stations import member_stations
from .build import build_system, clamped_members, friction_refusal, rigid_node_states

_CFG = exu.ConfigurationType
_DISPLACEMENT, _FORCE = exu.OutputVariableType.Displacement, exu.OutputVariableType.Force


#: Largest internal step of a model with clearance joints [s] (option ``contact_step``): an
#: impact of the benchmark's contact lasts about 40 µs; on one revolution of the flexible
#: slider-crank with the benchmark's clearance, 2.5e-6 s (4 internal steps of 1e-5 s) gives 0.583
#: of the time in free flight, 1.25e-6 s 0.524, fe 0.466-0.537 (docs/clearance.md).
CONTACT_STEP = 1.25e-6


class StepClock:
    """The time of a run's steps: the step count times h (what the motor table, the αM·v_rigid
    force, the impact table and the samples are read at), and the run's end after its planned
    number of steps.

    Exudyn's solver time is a running sum of step sizes and drifts off the grid: 4e-12 s after
    4e5 steps of 1.25e-6 s from t = 0, 5e-9 s after 1.6e7, 1.25e-8 s (0.01 h) after 40 s of
    one run, and already after 5 s of a run from t = 100 s (the sum's round-off grows with the
    time). And Exudyn ends a run at its end time: a step that would end after it is cut short
    there (by the sum's lead: the motor then turned a step's angle in a shorter step, a jolt
    that moved the periodic control's journal by 3.5e-8 m at the end of 1.008e7 steps), and a
    sum behind the grid by more than 1e-10 s adds a step of that lag. So ``_solve`` asks Exudyn
    for one step more than planned and the clock ends the run after the planned steps (the
    pre-step function's False: the step is taken, then the run stops); every step is one of the
    plan. A step Exudyn retries shorter (after a failed Newton iteration: the same start, an
    earlier end time) puts the run off its grid: from there on the clock is Exudyn's time and
    the run ends after the step that reaches the planned end. A run starting off the grid k·h,
    or whose steps are not h, has Exudyn's time and its planned steps. A solve the clock was not
    started for (``start``) runs on Exudyn's time and end time."""

    def __init__(self, h: float):
        self.h = float(h)
        self.k, self.left, self.last, self.end = 0, 0, -math.inf, math.inf
        self.grid = self.counting = False
        self.retried = False

    def start(self, t: float, steps: int, duration: float) -> None:
        """A run of ``steps`` equal steps over ``duration`` from ``t``."""
        self.k, self.left, self.last, self.end = round(t / self.h), int(steps), float(t), float(t) + float(duration)
        self.grid = abs(t - self.k * self.h) <= 0.01 * self.h and abs(steps * self.h - duration) <= 0.01 * self.h
        self.counting, self.retried = True, False

    def __call__(self, t: float):
        """Exudyn's end time of the coming step -> (its time on the clock, go on after it)."""
        if t <= self.last and self.counting:        # the same step again, shorter
            self.counting, self.retried = False, True
        self.last = t
        if not self.counting:
            return t, t < self.end - 1e-10 if self.retried else True
        self.k += 1
        self.left -= 1
        return (self.k * self.h if self.grid else t), self.left > 0


def on_grid(t: float, h: float) -> float:
    """``t`` on the grid of internal steps, k·h, when it is within round-off of a grid point.

    Exudyn's solver time is a running sum of step sizes and drifts off the grid (5e-12 s after
    4e5 steps of 1.25e-6 s); the motor angles computed from it would drift in phase against the
    step count, and a periodic orbit sampled every revolution's steps would not repeat (the
    periodic clearance control, docs/bench.md). The clock is the step count times h, as mujoco's."""
    k = round(t / h)
    return k * h if abs(t - k * h) <= 0.01 * h else t


class Hermite:
    """Cubic Hermite interpolation of columns (one row per time) on a uniform grid from their
    values and rates: the motor angles and the rigid nodal velocities, once per internal step."""

    def __init__(self, t, y, dy):
        self.t0, self.h, self.n = float(t[0]), float(t[1] - t[0]), len(t)
        self.y, self.dy = np.asarray(y, float), np.asarray(dy, float)

    def __call__(self, t):
        i = min(max(int((t - self.t0) / self.h), 0), self.n - 2)
        s = (t - self.t0) / self.h - i
        h, y0, y1, d0, d1 = self.h, self.y[i], self.y[i + 1], self.dy[i], self.dy[i + 1]
        s2, s3 = s * s, s * s * s
        return (2 * s3 - 3 * s2 + 1) * y0 + (s3 - 2 * s2 + s) * h * d0 + (-2 * s3 + 3 * s2) * y1 + (s3 - s2) * h * d1


class ExudynSimulator(Simulator):
    """Options: ``refine`` (elements per meshing hint, default 2: the cubic ANCF element needs
    about twice the elements of the quintic KED element), ``substeps`` (internal steps per
    output step, default 4), ``spectral_radius`` (generalized-α ρ∞, default 0.9),
    ``newton_tolerance`` (relative and absolute Newton tolerance, default 1e-6),
    ``relative_mass_damping`` (the αM part damps velocities relative to the rigid motion,
    default True; False damps absolute velocities), ``divergence_bound`` (default 1: wrist
    displacement against the tool member's length × bound, rotation against bound rad),
    ``contact_step`` [s] (largest internal step with clearance joints, default ``CONTACT_STEP``),
    ``contact_function`` (the clearance connectors' force: ``"python"``, the Python user function
    of ``backends/contact.py``'s law, the default; ``"symbolic"``, the same law in Exudyn's
    symbolic expressions, evaluated in C++: docs/exudyn.md, "Clearance joints")."""

    name = "exudyn"
    engines = ("exudyn",)
    methods = ("generalized_alpha",)
    features = frozenset({"slider", "rigid_members", "clearance_joints"})

    def __init__(self, model, *, refine: int = 2, substeps: int = 4, spectral_radius: float = 0.9,
                 newton_tolerance: float = 1e-6, relative_mass_damping: bool = True,
                 divergence_bound: float = DIVERGENCE_BOUND, contact_step: float = CONTACT_STEP,
                 contact_function: str = "python"):
        super().__init__(model, refine=refine, substeps=substeps, spectral_radius=spectral_radius,
                         newton_tolerance=newton_tolerance, relative_mass_damping=relative_mass_damping,
                         **({"divergence_bound": float(divergence_bound)} if divergence_bound != DIVERGENCE_BOUND else {}),
                         **({"contact_step": float(contact_step)} if model.clearance_joints() else {}),
                         **({"contact_function": contact_function} if contact_function != "python" else {}))
        why = friction_refusal(model)      # up front, as the base class refuses undeclared features
        if why:
            raise UnsupportedFeature(f"backend 'exudyn' cannot build model {model.name!r}: {why}")
        if contact_function not in ("python", "symbolic"):
            raise SimulationError(f"exudyn: contact_function must be 'python' or 'symbolic', got {contact_function!r}")
        self.contact_function = contact_function
        if not (math.isfinite(float(contact_step)) and float(contact_step) > 0):
            raise SimulationError(f"exudyn: contact_step must be a positive number, got {contact_step}")
        self.contact_step = float(contact_step) if model.clearance_joints() else None
        if int(refine) < 1 or int(substeps) < 1:
            raise SimulationError(f"exudyn: refine and substeps must be >= 1, got {refine}, {substeps}")
        if not (0.0 <= float(spectral_radius) <= 1.0):
            raise SimulationError(f"exudyn: spectral_radius must be in [0, 1], got {spectral_radius}")
        self.refine, self.substeps = int(refine), int(substeps)
        self.rho_inf, self.tol = float(spectral_radius), float(newton_tolerance)
        self.relative_mass_damping = bool(relative_mass_damping)
        if not (math.isfinite(float(divergence_bound)) and float(divergence_bound) > 0):
            raise SimulationError(f"exudyn: divergence_bound must be a positive number, got {divergence_bound}")
        clamped = clamped_members(model)
        free = {m.name for m in model.members if m.rigid and m.name not in clamped}
        bad = [j for j in model.linkage.joints if j.type == "rigid" and {parse_point(r)[0] for r in (j.a, j.b)} & free]
        if bad:
            raise UnsupportedFeature(
                f"backend 'exudyn' cannot build model {model.name!r}: rigid joint "
                + ", ".join(f"{j.name!r} ({j.a} - {j.b})" for j in bad) + " welds an unclamped rigid member (a rigid "
                "member without a motor is a rigid body with pins and sliders; a weld to it is not built)")
        self.alpha, self.beta = model.damping.coefficients()
        self.stations = member_stations(model, self.refine)

    def internal_step(self, settings: RunSettings) -> float:
        """dt/``substeps``, and with clearance joints at most ``contact_step`` (a whole number of
        internal steps per output step)."""
        n = self.substeps
        if self.contact_step is not None:
            n = max(n, math.ceil(settings.dt / self.contact_step - 1e-9))
        return settings.dt / n

    # ------------------------------------------------------------------ modes
    def modes(self, pose=None, n: int = 6) -> xr.Dataset:
        pm = pose_motion(self.model, pose, self.linkage)
        sysm = build_system(self.model, self.linkage, pm, refine=self.refine)
        n_ode2 = sysm.mbs.systemData.ODE2Size()
        n = int(min(max(n, 1), n_ode2))
        w2, vec = sysm.mbs.ComputeODE2Eigenvalues(computeComplexEigenvalues=False, useAbsoluteValues=True)
        w = np.sqrt(np.abs(np.asarray(w2)[:n]))
        zeta = self.rayleigh_zeta(w)
        settings = {**self.options, "n_ode2": n_ode2, "n_elements": sysm.n_elements,
                    "eigen_solver": "ComputeODE2Eigenvalues (dense, constraint nullspace projection)"}
        from .shapes import station_shapes
        return modes_dataset(w / (2 * np.pi), backend=self.name, model=self.model,
                             pose=pm.settings["pose"], settings=settings, engines=self.engines,
                             damping_ratio=zeta, shapes=np.asarray(vec)[:, :n],
                             station_shapes=station_shapes(self.model, sysm, np.asarray(vec)[:, :n]))

    def modal_damping(self, pose=None, n: int = 3):
        """(ω, ζ) of the first modes from Exudyn's complex eigenvalues (first-order system with
        the damping terms, constraints included) at ``pose``."""
        pm = pose_motion(self.model, pose, self.linkage)
        sysm = build_system(self.model, self.linkage, pm, refine=self.refine, alpha=self.alpha, beta=self.beta)
        lam, _ = sysm.mbs.ComputeODE2Eigenvalues(computeComplexEigenvalues=True, useAbsoluteValues=False)
        lam = np.asarray(lam, complex)
        lam = lam[(lam.imag > 1e-6 * np.abs(lam)) & (np.abs(lam) > 1e-6)]
        lam = lam[np.argsort(np.abs(lam))][:n]
        return np.abs(lam), -lam.real / np.abs(lam)

    def integrator_damping(self, settings: RunSettings, w, zeta):
        h = self.internal_step(settings)
        wd, zd = delivered("generalized_alpha", w, zeta, h, rho_inf=self.rho_inf)
        return wd, zd, f"generalized-alpha, rho_inf = {self.rho_inf}, h = {h:.6g} s"

    # ------------------------------------------------------------------ building a run
    def prepare(self, settings: RunSettings):
        """Rigid motion on a planning grid (the output grid, refined to at most 0.01 s) and the
        built system with the motors following it.

        Everything time-dependent is set once per internal step, by Exudyn's pre-step user
        function, to its value at the end of the coming step (where the implicit solver enforces
        the equations): the motor angles as the hub connectors' ``offset`` (a table-driven
        coordinate constraint: no Python in the Newton loop) and the αM·v_rigid force."""
        k = max(1, math.ceil(settings.dt / 0.01 - 1e-9))
        t_plan = np.arange(settings.n_steps * k + 1) * (settings.dt / k)
        motion = self.plan(settings, t=t_plan)
        flex = [m.name for m in self.model.members if not m.rigid]
        relative = self.alpha > 0 and self.relative_mass_damping and bool(flex)   # no beams: no beam damping
        rigid_velocity = None
        if relative:
            states = rigid_node_states(self.model, self.linkage, motion.linkage, self.stations)
            v = np.concatenate([states[m][1] for m in flex], axis=1).reshape(t_plan.size, -1)
            a = np.concatenate([states[m][2] for m in flex], axis=1).reshape(t_plan.size, -1)
            rigid_velocity = Hermite(t_plan, v, a)
        sysm = build_system(self.model, self.linkage, motion, refine=self.refine, motor_offsets="table",
                            alpha=self.alpha, beta=self.beta, rigid_velocity=rigid_velocity,
                            contact_function=self.contact_function)
        # one table of what changes with time: the motor angles, then the force αM·v_rigid
        # (interpolated as αM times the table of v_rigid, which is the same cubic: no product per step)
        y, dy = motion.motor_angle, motion.motor_rate
        if relative:
            D = sysm.damping_matrix
            y, dy = np.c_[y, v @ D.T], np.c_[dy, a @ D.T]
        table, n_m = Hermite(t_plan, y, dy), len(motion.motor_names)
        mbs, obj = sysm.mbs, sysm.damping_object
        connectors = [(sysm.motor_angle_connectors[name] + (i,)) for i, name in enumerate(motion.motor_names)]

        h = self.internal_step(settings)

        def at(t):
            row = table(t)
            for c, th0, i in connectors:
                mbs.SetObjectParameter(c, "offset", float(row[i]) - th0)
            if relative:
                mbs.SetObjectParameter(obj, "forceVector", row[n_m:])

        def set_time(t):            # a restart at t (its initial accelerations)
            at(on_grid(t, h))

        # Exudyn calls the pre-step function with the end time of the coming step (on the step
        # count's clock, StepClock); the hooks also commit the clearance contacts' impact memory
        # (from the state at the step's start)
        sysm.hooks.append(lambda mbs_, t: at(t))
        sysm.clock = StepClock(h)
        sysm.install_hooks()
        for c in sysm.contacts:
            c.h = self.internal_step(settings)
        sysm.set_time = set_time     # for restarts at another time (initial accelerations)
        return motion, k, sysm

    def solver_settings(self, settings: RunSettings, t_start: float = 0.0, duration: float | None = None):
        duration = settings.duration - t_start if duration is None else duration
        h = self.internal_step(settings)
        s = exu.SimulationSettings()
        ti = s.timeIntegration
        ti.startTime, ti.endTime = t_start, t_start + duration
        ti.numberOfSteps = max(1, int(round(duration / h)))
        ti.verboseMode = 0
        ti.minimumStepSize = h * 1e-3
        ti.newton.relativeTolerance = self.tol
        ti.newton.absoluteTolerance = self.tol
        ti.newton.useModifiedNewton = True
        ti.newton.maximumSolutionNorm = 1e8
        ga = ti.generalizedAlpha
        ga.spectralRadius = self.rho_inf
        ga.useIndex2Constraints = False
        s.solution.file.write = False
        s.solution.sensors.active = False      # outputs are sampled by step count (StepSampler), not by sensors
        s.show.statistics = False
        s.linearSolver.solverType = exu.LinearSolverType.EigenSparse
        return s

    def _solve(self, sysm, s, t_from: float):
        """Run Exudyn's solver with settings ``s`` from ``t_from``, on the system's step clock."""
        mbs, ti = sysm.mbs, s.timeIntegration
        n, duration = ti.numberOfSteps, ti.endTime - ti.startTime
        sysm.clock.start(t_from, n, duration)
        ti.numberOfSteps, ti.endTime = n + 1, ti.startTime + duration * (n + 1) / n    # the clock ends it after n
        exu.config.printToConsole = False   # Exudyn's console messages; failures become our errors below
        try:
            ok = mbs.SolveDynamic(s, solverType=exu.DynamicSolverType.GeneralizedAlpha, updateInitialValues=True)
        except Exception as exc:   # Exudyn raises SolverError/RuntimeError on solver failure
            ok, why = False, f" ({exc})"
        else:
            why = ""
        finally:
            exu.config.printToConsole = True
        t = float(mbs.systemData.GetTime(_CFG.Current))
        if not ok:
            raise DivergenceError(f"exudyn: the time integration failed at t = {t:.6g} s (Newton did not converge "
                                  f"even at the minimum step; the response blew up or the step is too long){why}", t=t)
        return t

    # ------------------------------------------------------------------ time integration
    def _simulate(self, settings: RunSettings, progress: bool) -> xr.Dataset:
        from ...progress import phase
        with phase(f"exudyn: building the system ({self.model.name}, refine {self.refine})", enabled=progress):
            motion, k, sysm = self.prepare(settings)
        mbs = sysm.mbs
        tip = self._tool_node(sysm)
        # the tool node's coordinates, rates and accelerations, and the contacts: e = r_journal −
        # r_bearing and the connector force (the law's, at the converged state: the user function
        # with the step's approach velocity), at every output step by step count (StepSampler)
        outputs = [(mbs.GetNodeOutput, tip, ov) for ov in (exu.OutputVariableType.Coordinates,
                                                           exu.OutputVariableType.Coordinates_t,
                                                           exu.OutputVariableType.Coordinates_tt)]
        outputs += [(mbs.GetObjectOutput, c.connector, ov) for c in sysm.contacts for ov in (_DISPLACEMENT, _FORCE)]
        per_step = int(round(settings.dt / self.internal_step(settings)))
        sampler = StepSampler(outputs, per_step, settings.n_steps + 1, first=True)
        sysm.hooks.insert(0, sampler)
        sysm.install_hooks()
        s = self.solver_settings(settings)
        long_run = progress and settings.n_steps > 500      # a few seconds of wall time or more
        bar = self.progress(settings, settings.n_steps, enabled=long_run)
        if long_run:
            self._watch(sysm, settings, bar)
        try:
            self._solve(sysm, s, 0.0)
            bar.finish()             # the watch updates at most every 0.2 s: its last came before the end
        finally:
            bar.close()
        data = sampler.finish(settings.n_steps * per_step)
        return self.response(settings, motion, k, sysm, data)

    def _tool_node(self, sysm) -> int:
        """The node whose outputs give the tool point: its beam node, or an unclamped rigid tool
        member's body node (the point follows from the body's pose)."""
        if self.tool_member in sysm.rigid_bodies:
            return sysm.rigid_bodies[self.tool_member][0]
        return sysm.node_of(self.tool)

    def _watch(self, sysm, settings, bar):
        """Progress from Exudyn's pre-step user function (at most every 0.2 s of wall time),
        beside the other hooks (the motor angles and the αM·v_rigid force, the contacts' commit)."""
        dt = settings.dt
        last = [0.0]

        def progress(mbs, t):
            now = time.perf_counter()
            if now - last[0] > 0.2:
                last[0] = now
                bar.update_to(int(t / dt + 1e-9))
        sysm.hooks.append(progress)
        sysm.install_hooks()

    def response(self, settings, motion, k, sysm, data) -> xr.Dataset:
        t = settings.time
        extra, contact_info = None, {}
        if sysm.contacts:
            rec = {k: np.zeros((t.size, len(sysm.contacts))) for k in ("ex", "ey", "delta", "fn")}
            for i, c in enumerate(sysm.contacts):
                e, f = data[3 + 2 * i][:, :2], data[4 + 2 * i][:, :2]
                rec["ex"][:, i], rec["ey"][:, i] = e[:, 0], e[:, 1]
                rec["delta"][:, i] = np.hypot(e[:, 0], e[:, 1]) - c.law.radial
                rec["fn"][:, i] = np.hypot(f[:, 0], f[:, 1])      # frictionless: the force is normal
            extra = contact_variables(rec, [c.joint for c in sysm.contacts],
                                      sorted((row for c in sysm.contacts for row in c.impacts), key=lambda r: r[1]),
                                      settings.t_end)
            how = ("a symbolic springForceUserFunction (backends/contact.py's normal_law in exudyn.symbolic, "
                   "evaluated in C++)" if self.contact_function == "symbolic" else
                   "a Python springForceUserFunction (backends/contact.py normal_law)")
            contact_info = {"contact": f"ObjectConnectorCartesianSpringDamper with {how}, approach velocity committed "
                                       "before every step",
                            "contact_user_function_calls": int(sum(c.calls for c in sysm.contacts)),
                            "jacobian": "numerical (Exudyn's, for the user function)"}
        tip = self._tool_node(sysm)
        ref = np.asarray(sysm.mbs.GetNodeParameter(tip, "referenceCoordinates"), float)
        q = ref + data[0]
        v, a = data[1], data[2]
        if self.tool_member in sysm.rigid_bodies:
            # the tool point of a rigid body: r = R(φ) (x, 0) from its centre of mass
            member, s_t = parse_point(self.tool)
            x = s_t * self.model.member(member).length - sysm.rigid_bodies[member][2]
            phi, w, al = q[:, 2], v[:, 2], a[:, 2]
            rx, ry = x * np.cos(phi), x * np.sin(phi)
            pos = q[:, :2] + np.c_[rx, ry]
            vel = v[:, :2] + np.c_[-w * ry, w * rx]
            acc = a[:, :2] + np.c_[-al * ry - w**2 * rx, al * rx - w**2 * ry]
            data_out = self.elastic_response(motion, np.c_[pos, phi], np.c_[vel, w], np.c_[acc, al], every=k)
        else:
            sx, sy, sxd, syd, sxdd, sydd = q[:, 2], q[:, 3], v[:, 2], v[:, 3], a[:, 2], a[:, 3]
            n2 = sx**2 + sy**2
            cross_d = sx * syd - sy * sxd
            ang_rate = cross_d / n2
            ang_acc = (sx * sydd - sy * sxdd) / n2 - 2 * (sx * sxd + sy * syd) * cross_d / n2**2
            data_out = self.elastic_response(motion, np.c_[q[:, :2], np.arctan2(sy, sx)], np.c_[v[:, :2], ang_rate],
                                             np.c_[a[:, :2], ang_acc], every=k)
        self.check_divergence(t, data_out)
        s = self.provenance(settings, motion, solver="Exudyn SolveDynamic, index-3 generalized-alpha",
                            spectral_radius=self.rho_inf, internal_step=self.internal_step(settings),
                            newton_relative_tolerance=self.tol, newton_absolute_tolerance=self.tol,
                            modified_newton=True, linear_solver="EigenSparse",
                            prescribed_motion="hub angle connectors' offsets and the alpha*M*v_rigid force set once per "
                                              "internal step at its end time (cubic Hermite table of the planning grid)",
                            n_ode2=sysm.mbs.systemData.ODE2Size(), n_elements=sysm.n_elements,
                            accelerations="Exudyn ODE2 accelerations (Coordinates_tt) of the generalized-alpha solution",
                            **contact_info)
        return response_dataset(t, data_out, backend=self.name, model=self.model, settings=s, engines=self.engines,
                                extra=extra)

    # ------------------------------------------------------------------ Lyapunov support
    def dynamical_system(self, *, radius=None, omega=None, t_end=None, dt=None, method=None):
        settings = self.run_settings(radius=radius, omega=omega, t_end=t_end, dt=dt, method=method)
        motion, _, sysm = self.prepare(settings)
        # the lowest elastic frequency (with clearance joints the free journals add zero modes); a
        # model of rigid members only has none: the motor's speed stands for it, as in fe and mujoco
        if all(m.rigid for m in self.model.members):
            w1 = float(getattr(self.model.trajectory, "omega", 1.0) or 1.0)
        else:
            f = self.modes(n=2 + 2 * len(sysm.contacts)).frequency_hz.values
            w1 = 2 * np.pi * float(f[f > 1e-3 * f.max()].min())
        return ExudynSystem(self, settings, sysm, w1)


class ExudynSystem:
    """One run as a dynamical system (:class:`flexchaos.analysis.benettin.DynamicalSystem`).

    State x = [q, q̇, m, t]: all ODE2 coordinates (ANCF nodal displacements and slopes, motor hubs,
    slider blocks), their rates, the clearance joints' impact memory m (per joint: approach
    velocity, penetration and its rate at the last step's start; weight 0, never perturbed) and
    the time (the system is not autonomous: the motors follow the run's motion; the time has
    weight 0 and is never perturbed). ``advance``
    restarts Exudyn's generalized-α from the stored state (Lagrange multipliers and
    accelerations are recomputed at each restart). The distance weights are 1 for positions and
    1/ω1 for rates; admissible perturbations lie in the nullspace of the constraint Jacobian."""

    def __init__(self, sim: ExudynSimulator, settings: RunSettings, sysm, omega1: float):
        self.sim, self.settings, self.sysm, self.omega1 = sim, settings, sysm, omega1
        self.h = sim.internal_step(settings)     # the clock: self.time stays on the grid k·h (on_grid)
        self.mbs, self.sd = sysm.mbs, sysm.mbs.systemData
        self.n = self.sd.ODE2Size()
        self.nm = 3 * len(sysm.contacts)
        self.time = 0.0
        # the blow-up check bounds every coordinate and rate but the rigid nodes' angles and their
        # rates (a motor hub or a free rigid body turns without bound: 5000 rpm pass 1000 rad in 1.9 s)
        angles = [int(self.sd.GetNodeLTGODE2(n)[2]) for n in
                  list(sysm.hub_nodes.values()) + [b[0] for b in sysm.rigid_bodies.values()]]
        self._bounded = np.ones(2 * self.n, bool)
        self._bounded[angles] = False
        self._bounded[[self.n + i for i in angles]] = False

    def get_state(self) -> np.ndarray:
        memory = [v for c in self.sysm.contacts for v in (c.approach, c.delta, c.rate)]
        return np.concatenate([self.sd.GetODE2Coordinates(_CFG.Initial), self.sd.GetODE2Coordinates_t(_CFG.Initial),
                               memory, [self.time]])

    def set_state(self, x) -> None:
        x = np.asarray(x, float)
        self.sd.SetODE2Coordinates(x[:self.n], configuration=_CFG.Initial)
        self.sd.SetODE2Coordinates_t(x[self.n:2 * self.n], configuration=_CFG.Initial)
        for i, c in enumerate(self.sysm.contacts):
            c.restore(*x[2 * self.n + 3 * i: 2 * self.n + 3 * i + 3])
        self.time = float(x[-1])

    def advance(self, duration: float) -> None:
        s = self.sim.solver_settings(self.settings, t_start=self.time, duration=float(duration))
        self.sysm.set_time(self.time)
        t = self.sim._solve(self.sysm, s, self.time)
        self.time = t if self.sysm.clock.retried else on_grid(self.time + float(duration), self.h)
        self._check()

    def _check(self) -> None:
        x = self.get_state()[:2 * self.n]
        if not np.all(np.isfinite(x)) or np.abs(x[self._bounded]).max(initial=0.0) > 1e3:
            raise DivergenceError(f"exudyn: the state blew up at t = {self.time:.6g} s", t=self.time)

    def sample(self, duration: float, every: int) -> dict:
        """Advance by ``duration`` as one solver run (as ``advance``) and sample the contact
        variables after every ``every`` output steps (``dt`` of the run), as ``simulate`` records
        them: a strided response for records too long for one. The samples are taken by step
        count (:class:`StepSampler`), not by Exudyn's sensor write period, whose write times
        drift against the grid on long runs (docs/exudyn.md, "The samples").
        Returns ``t`` (m,), ``ex``, ``ey``, ``delta``, ``fn`` (m, joints) and ``impacts``, the rows
        (:data:`flexchaos.results.IMPACT_VARS`) of the impacts that started in the span."""
        dt, every = self.settings.dt, int(every)
        steps = int(round(duration / dt))
        cs = self.sysm.contacts
        if not cs:
            raise SimulationError("exudyn: sample() needs clearance joints (it samples their contact variables)")
        if steps < 1 or abs(steps * dt - duration) > 1e-9 * max(1.0, duration) or every < 1 or steps % every:
            raise SimulationError(f"exudyn: sample({duration}, every={every}) needs a whole number of samples of "
                                  f"{every} output steps of {dt:g} s")
        m = steps // every
        per_step = int(round(dt / self.h))                   # internal steps per output step
        for c in cs:
            c._open = -1                          # impacts are recorded from their start in the span
        n0 = [len(c.impacts) for c in cs]
        s = self.sim.solver_settings(self.settings, t_start=self.time, duration=steps * dt)
        mbs = self.mbs
        sampler = StepSampler([(mbs.GetObjectOutput, c.connector, ov) for c in cs for ov in (_DISPLACEMENT, _FORCE)],
                              every * per_step, m)
        self.sysm.hooks.insert(0, sampler)      # before the contacts' commit: the force of the step just taken
        self.sysm.install_hooks()
        try:
            self.sysm.set_time(self.time)
            self.sim._solve(self.sysm, s, self.time)
            data = sampler.finish(steps * per_step)
        finally:
            self.sysm.hooks.remove(sampler)
            self.sysm.install_hooks()
        t = self.time + every * dt * np.arange(1, m + 1)
        t = np.array([on_grid(v, self.h) for v in t])          # the sample times on the step count's clock
        self.time = on_grid(self.time + steps * dt, self.h)
        e = np.stack([d[:, :2] for d in data[0::2]], axis=1)           # (m, joints, 2)
        f = np.stack([d[:, :2] for d in data[1::2]], axis=1)
        out = {"t": t, "ex": e[:, :, 0], "ey": e[:, :, 1],
               "delta": np.hypot(e[:, :, 0], e[:, :, 1]) - np.array([c.law.radial for c in cs]),
               "fn": np.hypot(f[:, :, 0], f[:, :, 1])}
        rows = [row for c, k in zip(cs, n0) for row in c.impacts[k:]]
        out["impacts"] = np.array(sorted(rows, key=lambda r: r[1]), float).reshape(-1, 6)
        self._check()
        return out

    def state_weights(self) -> np.ndarray:
        return np.concatenate([np.ones(self.n), np.full(self.n, 1.0 / self.omega1), np.zeros(self.nm + 1)])

    def approach_velocities(self) -> np.ndarray:
        """(nc,): every clearance joint's impact memory now, the approach velocity v⁻ [m/s] of its
        contact under way (0 in free flight): the history state that sets the contact's damping."""
        return np.array([c.approach for c in self.sysm.contacts], float)

    def offset(self) -> np.ndarray:
        """(nc, 2): every clearance joint's journal centre relative to its bearing centre now, e
        [m] (``contact_ex``, ``contact_ey`` of a response), for records sampled from the system."""
        out = []
        for c in self.sysm.contacts:
            m0, m1 = self.mbs.GetObject(c.connector)["markerNumbers"]       # bearing, journal
            p0, p1 = (np.asarray(self.mbs.GetMarkerOutput(m, exu.OutputVariableType.Position,
                                                          configuration=_CFG.Initial)) for m in (m0, m1))
            out.append((p1 - p0)[:2])
        return np.array(out).reshape(-1, 2)

    def station_positions(self) -> np.ndarray:
        """Positions of the members' points at the common stations now (see :mod:`.shapes`)."""
        from .shapes import station_positions
        return station_positions(self.sim.model, self.sysm, self.sd.GetODE2Coordinates(_CFG.Initial))

    def perturbation_basis(self) -> np.ndarray:
        """Columns spanning {(δq, δq̇, 0, 0): C_q δq = 0, C_q δq̇ = 0} at the stored state."""
        *_, N = self.mbs.ComputeLinearizedSystem(returnConstraintJacobian=True, returnConstraintNullspace=True)
        N = np.asarray(N)
        if N.shape[0] != self.n:
            N = N.T
        z = np.zeros_like(N)
        return np.block([[N, z], [z, N], [np.zeros((self.nm + 1, 2 * N.shape[1]))]])


class StepSampler:
    """Outputs of one solver run at every ``stride``-th internal step, by step count: a pre-step
    hook (Exudyn calls it before every step, when the state is the converged state of the step
    before; installed before the contacts' commit, so a connector's force is the user
    function's with the memory of the step just taken, as a sensor at the step's end reads it)
    and :meth:`finish` for the run's last state. ``outputs``: (read, item, output variable)
    with ``read`` ``mbs.GetNodeOutput`` or ``mbs.GetObjectOutput``; ``first``: the run's start
    state is a sample too (``simulate``'s t = 0).

    Exudyn's sensors write at the first step whose time reaches a write target that starts at
    the run's start time and grows by the write period at every write (a running sum, not reset
    to the write's time; the step's time is a running sum of step sizes too). A period a hair
    shorter than the sample interval (1 − 1e-7 of it, so that round-off never made a sample
    late) let the target fall behind the grid by 1e-7 of the elapsed time, a whole internal step
    after 1e7 steps (12.5 s at the contact step 1.25e-6 s): from there on every sample was the
    step before its grid time. Counting steps has no such limit. A step Exudyn retries (a
    smaller step after a failed Newton iteration) is called again with an earlier end time
    from the same state and is not counted; a run that took another number of steps than
    planned is refused (its samples would be off the grid)."""

    def __init__(self, outputs, stride: int, m: int, first: bool = False):
        self.outputs, self.stride, self.first = list(outputs), int(stride), bool(first)
        self.data = [None] * len(self.outputs)
        self.m, self.steps, self.taken, self.last = int(m), 0, 0, -math.inf

    def __call__(self, mbs, t):
        if t <= self.last:                   # the same step again, shorter: the same state
            return
        self.last = t
        if self.steps % self.stride == 0 and (self.steps or self.first):
            self._take()
        self.steps += 1

    def _take(self):
        i = self.taken
        if i < self.m:
            for j, (read, item, ov) in enumerate(self.outputs):
                v = read(item, ov)
                if self.data[j] is None:
                    self.data[j] = np.zeros((self.m, len(v)))
                self.data[j][i] = v
        self.taken += 1

    def finish(self, planned: int) -> list:
        """After the run: its last state is the last sample; every planned step taken once.
        Returns one array (samples, values) per output."""
        if self.steps != planned:
            raise SimulationError(f"exudyn: the solver took {self.steps} steps where {planned} of h were planned "
                                  "(it shortened a step after a failed Newton iteration): the samples would be off "
                                  "the grid")
        self._take()
        if self.taken != self.m:
            raise SimulationError(f"exudyn: {self.taken} samples taken, {self.m} expected")
        return self.data
