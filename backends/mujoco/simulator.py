"""The ``mujoco`` backend: the robot as a MuJoCo 4 flexible approximation (see docs/mujoco.md).

Default approximation: every flexible member a chain of rigid pieces with hinge springs from EI
(:mod:`.build`). Frequencies at a frozen pose come from the linearised step map
(``mjd_transitionFD`` at h = 1e-6, s = log(z)/h). Simulations follow the shared rigid motion with
stiff motor servos; the output is the wrist tip's motion relative to that rigid motion, defined
as in the ``fe`` backend."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import xarray as xr
from scipy.interpolate import CubicHermiteSpline

from ...errors import DivergenceError, SimulationError, UnsupportedFeature
from ...models.linkage import Linkage
from ...models.loader import validate_model
from ...models.motion import plan_motion, pose_motion
from ...results import contact_variables, modes_dataset, response_dataset
from ..base import RunSettings, Simulator
from ..contact import PIN_OUT, ContactLaw, approach_velocity, pin_law
from .build import build_chain
from .rod import build_rod

#: Internal step of each approximation and integrator when the ``timestep`` option is not given
#: [s]: the first step tried; :meth:`MujocoSimulator.run` halves it until the delivered damping
#: meets ``DAMPING_TOLERANCE``. Chain ``discrete``: 5e-4 s, because the numerical damping
#: (β_num = h) is compensated exactly, partly by explicit anti-damping, so the step is set by
#: accuracy (f1 ωh = 0.02) and not by the damping. Rod ``discrete``: 1e-4 s (the flex elasticity
#: is internal to MuJoCo, so the excess h − β cannot be cancelled explicitly). implicitfast and
#: euler: springs and loop constraints explicit, stable only for h < 2/ω_max (4.7e-5 s, refine 4)
#: and h <~ loop_tc / 2.
DEFAULT_STEP = {"chain": {"discrete": 5e-4, "implicitfast": 5e-6}, "rod": {"discrete": 1e-4, "euler": 2e-6}}
#: Delivered modal damping (the run's own step map at the start pose) of the first
#: ``DAMPING_MODES`` modes must lie within ``rel``·ζ_model + ``abs`` of the model's Rayleigh value
#: ζ_model = α/2ω + βω/2. ``abs`` = 1e-4 allows the finite-difference noise of the measurement and
#: lets undamped models run (an amplitude change of 6 % over 100 periods).
DAMPING_TOLERANCE = {"rel": 0.05, "abs": 1e-4}
DAMPING_MODES = 3
#: Largest period error of the integrator at those modes (1 %: the chain's own discretisation
#: error of f1 at the default refine is 1.5 %).
FREQUENCY_TOLERANCE = 0.01
#: Smallest internal step the automatic halving goes to [s]; below it the run is refused.
MIN_STEP = 1e-6
#: Step of ``modal_damping`` [s]: small enough that the integrator's period error is negligible,
#: large enough for the damped eigenvalues' moduli to stand out of the finite-difference noise.
MODAL_STEP = 1e-5
#: Central-difference perturbation of the damping measurement [rad, m, rad/s, m/s]. Not smaller:
#: on chains without loop constraints (the family's serial arms) the ``discrete`` step answers
#: perturbations of 1e-7 (and, on a 6 mm rod, 1e-6) with the unperturbed solver solution, and the
#: step map shows little or no damping (``mjd_transitionFD`` at 1e-7 too). 1e-5 agrees with
#: 1e-7 on the robot's chain and rod (6 digits) and with 1e-4 on the serial arms; 1e-4 is already
#: nonlinear on the rod.
FD_EPS = 1e-5
#: Rotation [rad] of the highest measured mode over the measured map: one step at small h turns
#: it so little that its damping, ζ·ωh, is below the differences' noise (~1e-5, the constraint
#: solver's tolerance over FD_EPS); the map of several steps then turns it by about 0.5 rad
#: (below π: no aliasing of the measured modes), at most MAP_MAX_STEPS steps.
MAP_TURN, MAP_MAX_STEPS = 0.5, 5000
#: Internal steps per block of precomputed controls in a run.
BLOCK_STEPS = 4000
LINEARISATION_STEP = 1e-6
#: Pieces per meshing-hint element of each approximation when ``refine`` is not given. The rod
#: needs 8: its lumped masses (no rotary inertia) make the higher modes converge slower, and the
#: cantilever's third mode meets 1.5 % only from 32 pieces (-0.92 %; 24 pieces: -1.59 %).
DEFAULT_REFINE = {"chain": 4, "rod": 8}
#: Integrators of each approximation (the first is the default). MuJoCo's flex rods refuse
#: implicit and implicitfast; explicit Euler is stable only for h <~ 2/ω_max (a few µs).
METHODS = {"chain": ("discrete", "implicitfast"), "rod": ("discrete", "euler")}
#: The state of a run for twin trajectories: the full physics state plus the solver's warm start
#: (without it a restored run differs from an uninterrupted one at round-off level).
STATE = int(mujoco.mjtState.mjSTATE_FULLPHYSICS) | int(mujoco.mjtState.mjSTATE_WARMSTART) | \
    int(mujoco.mjtState.mjSTATE_USERDATA)        # userdata: the clearance contacts' impact memory
#: Internal step of a model with clearance joints [s] (option ``contact_step``). The contact force
#: is applied explicitly (from the state at the start of the step), so the step must resolve the
#: contact: the benchmark's contact (6.95e10 N/m^1.5, 15 µm penetration, a 0.033 kg block) has
#: a linearised stiffness of 1.5 K δ^0.5 = 4e8 N/m, ω = 1.1e5 rad/s, and an impact lasts about
#: 40 µs; 1e-6 s gives ωh = 0.11 and about 40 steps per impact (fe resolves its contacts at
#: dt/8 = 1.25e-6 s of the 1e-5 s grid).
CONTACT_STEP = 1e-6


def _wrap(a):
    return (a + np.pi) % (2 * np.pi) - np.pi


class MujocoSimulator(Simulator):
    """Options: ``approximation`` ("chain", the default, or "rod": 1-D flex discrete elastic
    rods, see :mod:`.rod`), ``refine`` (pieces per meshing-hint element, default 4 for the chain,
    8 for the rod), ``timestep`` [s] (internal step; default 1e-4 for ``discrete``, 5e-6 for
    ``implicitfast``, 2e-6 for ``euler`` (rod only)), ``loop_tc`` [s] (solref time constant of the
    loop-closing equality constraints of the chain and of the rod's edge-length constraints,
    default 1e-5), ``servo_kp`` [N m/rad] (motor position servo, default 1e8),
    ``compensate_numerical_damping`` (default True: the ``discrete`` integrator damps like a
    stiffness-proportional β_num = h, which is taken off the joint damping βk; where h > β the
    chain cancels the rest, (h − β)K(q̇ − q̇_rigid), by an explicit force; every run measures the
    damping it delivers and halves the step until it is within ``DAMPING_TOLERANCE`` of the
    model's, or refuses),
    ``modes_gravity`` (default False: frequencies without gravity preload, as ``fe``),
    ``axial`` (default False: rigid pieces, axially rigid members; True: chain only, every piece
    also slides along the member on a spring from EA, for mechanisms whose output moves by the
    members' axial stretch, such as a four-bar's coupler-rocker pin; about 4× the run time),
    ``divergence_bound`` [m or rad] (default 1.0), ``contact_step`` [s] (largest internal step of
    a model with clearance joints, default ``CONTACT_STEP``)."""

    name = "mujoco"
    engines = ("mujoco",)
    methods = ("discrete", "implicitfast")
    features = frozenset({"slider", "rigid_members", "clearance_joints"})  # rigid members, clearances: chain only

    def __init__(self, model, *, approximation: str = "chain", refine: int | None = None, timestep: float | None = None,
                 loop_tc: float = 1e-5, servo_kp: float = 1e8, compensate_numerical_damping: bool = True,
                 modes_gravity: bool = False, divergence_bound: float = 1.0, contact_step: float = CONTACT_STEP,
                 axial: bool = False):
        super().__init__(model, approximation=approximation, refine=refine, timestep=timestep, loop_tc=loop_tc,
                         servo_kp=servo_kp, compensate_numerical_damping=compensate_numerical_damping,
                         modes_gravity=modes_gravity, axial=axial,
                         **({"contact_step": float(contact_step)} if model.clearance_joints() else {}))
        if axial and approximation != "chain":
            raise SimulationError("mujoco: axial=True is built for the chain approximation only (the rod's edge "
                                  "lengths are constraints)")
        self.axial = bool(axial)
        if approximation not in DEFAULT_REFINE:
            raise SimulationError(f"mujoco: unknown approximation {approximation!r} (available: 'chain', 'rod')")
        if approximation == "rod" and any(m.rigid for m in model.members):
            raise SimulationError(f"mujoco: the rod approximation does not build rigid members yet "
                                  f"({', '.join(m.name for m in model.members if m.rigid)}); use approximation='chain'")
        if approximation == "rod" and model.clearance_joints():
            raise UnsupportedFeature(f"mujoco: the rod approximation does not build clearance joints "
                                     f"({', '.join(j.name for j in model.clearance_joints())}); use approximation='chain'")
        if not (math.isfinite(float(contact_step)) and float(contact_step) > 0):
            raise SimulationError(f"mujoco: contact_step must be a positive number, got {contact_step}")
        self.contact_step = float(contact_step) if model.clearance_joints() else None
        self.approximation = approximation
        self.methods = METHODS[approximation]
        if refine is None:
            refine = DEFAULT_REFINE[approximation]
            self.options["refine"] = refine
        if int(refine) < 1:
            raise SimulationError(f"mujoco: refine must be >= 1, got {refine}")
        for label, v in (("loop_tc", loop_tc), ("servo_kp", servo_kp)) + ((("timestep", timestep),) if timestep else ()):
            if not (math.isfinite(float(v)) and float(v) > 0):
                raise SimulationError(f"mujoco: {label} must be a positive number, got {v}")
        self.refine, self.loop_tc, self.servo_kp = int(refine), float(loop_tc), float(servo_kp)
        self.timestep = None if timestep is None else float(timestep)
        self.compensate = bool(compensate_numerical_damping)
        self.modes_gravity = bool(modes_gravity)
        self.bound = float(divergence_bound)
        self.linkage = Linkage(model)
        self.alpha, self.beta = model.damping.coefficients()

    # ------------------------------------------------------------------ building
    def build(self, motion, *, timestep: float = LINEARISATION_STEP, method: str = "discrete", beta: float | None = None,
              ideal: bool = False):
        """The MuJoCo model assembled at sample 0 of ``motion`` (a :class:`RigidMotion`);
        ``ideal``: with every clearance joint closed (the ideal mechanism)."""
        builder = build_rod if self.approximation == "rod" else build_chain
        model = self.model
        if ideal and model.clearance_joints():
            data = model.model_dump(mode="json")
            for j in data["linkage"]["joints"]:
                j.pop("clearance", None)
            model = validate_model(data, source=f"{model.name} (clearance joints closed)")
        extra = {"axial": self.axial} if self.approximation == "chain" else {}
        return builder(model, motion, refine=self.refine, timestep=timestep, integrator=method,
                       loop_tc=self.loop_tc, servo_kp=self.servo_kp, beta=self.beta if beta is None else beta,
                       **extra)

    def joint_beta(self, method: str, h: float) -> float:
        """Joint damping coefficient β_joint (damping = β_joint·k): the model's β, less the
        integrator's own β_num = h under ``discrete`` when compensation is on (never below 0)."""
        if method == "discrete" and self.compensate:
            return max(self.beta - h, 0.0)
        return self.beta

    def explicit_beta(self, method: str, h: float) -> float:
        """γ of the explicit anti-damping force γK(q̇ − q̇_rigid) that cancels the part of the
        ``discrete`` integrator's β_num = h the joint damping cannot take off (h > β): chain
        only, since its stiffness K is the diagonal of its hinge springs. With it a mode of the
        linear chain gets the step map det = (1 + hγω²)/(1 + hβ_jω² + h²ω²), i.e. exactly no
        numerical damping for an undamped model and stability at any h (γ ≤ h)."""
        if method == "discrete" and self.compensate and self.approximation == "chain":
            return max(h - self.beta, 0.0)
        return 0.0

    def internal_step(self, method: str, dt: float, contact: bool = True) -> float:
        """The first internal step tried (a whole fraction of dt); with clearance joints (and
        ``contact``) at most ``contact_step``."""
        h = self.timestep or DEFAULT_STEP[self.approximation][method]
        if contact and self.contact_step is not None:
            h = min(h, self.contact_step)
        return dt / max(1, math.ceil(dt / h - 1e-9))

    # ------------------------------------------------------------------ modes
    def modes(self, pose=None, n: int = 6) -> xr.Dataset:
        pm = pose_motion(self.model, pose, self.linkage)
        b = self.build(pm, beta=0.0)
        m = b.model
        if not self.modes_gravity:
            m.opt.gravity[:] = 0.0
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        A = np.zeros((2 * m.nv + m.na, 2 * m.nv + m.na))
        mujoco.mjd_transitionFD(m, d, 1e-7, True, A, None, None, None)
        lam, vec = np.linalg.eig(A)
        s = np.log(lam.astype(complex)) / m.opt.timestep
        w = np.abs(s)
        keep = (s.imag > 0) & (-s.real < 0.3 * w)         # drops the (critically damped) constraint and servo modes
        order = np.argsort(w[keep])[: max(int(n), 1)]
        w, vec = w[keep][order], vec[:, keep][:, order]
        shapes = vec[: m.nv].real / np.maximum(np.abs(vec[: m.nv].real).max(axis=0), 1e-300)
        zeta = self.alpha / (2 * w) + self.beta * w / 2
        settings = {**self.options, "nv": m.nv, "linearisation_step": m.opt.timestep,
                    "method": "mjd_transitionFD, s = log(z)/h", "loops": b.loops}
        from .shapes import station_shapes
        return modes_dataset(w / (2 * np.pi), backend=self.name, model=self.model, pose=pm.settings["pose"],
                             settings=settings, engines=self.engines, damping_ratio=zeta, shapes=shapes,
                             station_shapes=station_shapes(self.model, b, d, vec[: m.nv]))

    # ------------------------------------------------------------------ time integration
    def run(self, settings: RunSettings) -> "Run":
        """The run at the first internal step h (``timestep`` or the default) at which the
        integrator is faithful at the first ``DAMPING_MODES`` modes of the start pose: its
        delivered damping (:meth:`Run.delivered_damping`) within ``DAMPING_TOLERANCE`` of the
        model's, and its period error, estimated from the step maps at h and h/2 (second order:
        (4/3)(f_h − f_h/2)), within ``FREQUENCY_TOLERANCE``. The step is halved until both hold;
        a given ``timestep`` that misses them, or a step below ``MIN_STEP``, is refused."""
        motion = plan_motion(self.model, settings.time, radius=settings.radius, omega=settings.omega,
                             linkage=self.linkage)
        runs: dict = {}

        # With clearance joints the check is made on the ideal mechanism (the joints closed) at the
        # ideal run's own steps, and the run then steps at the contact step if that is shorter:
        # at the start pose the open joints leave free coordinates whose step map the differences
        # do not resolve (measured on the slider-crank: zeta -1e-4..-9e-4 at FD_EPS,
        # -1e-2..-9e-2 at FD_EPS/10, against 1e-5 with the joints closed), the contacts are not
        # linear anyway, and the compensated discrete step's damping error falls with h (ideal
        # slider-crank, mode 3: zeta 1.44e-5, 1.36e-5, 1.33e-5 at h = 5e-6, 2e-6, 1e-6 s); a
        # check at the contact step itself would cost up to 2 x 2nv x 5000 steps
        ideal = self.contact_step is not None
        runs: dict = {}

        def measured(n_sub):
            if n_sub not in runs:
                h = settings.dt / n_sub
                b = self.build(motion, timestep=h, method=settings.method, beta=self.joint_beta(settings.method, h),
                               ideal=ideal)
                r = Run(self, b, motion, settings, h)
                runs[n_sub] = (r, r.delivered_damping())
            return runs[n_sub]

        def contact_run(r, damping):
            if not ideal:
                r.damping = damping
                return r
            n_c = max(round(settings.dt / r.h), math.ceil(settings.dt / self.contact_step - 1e-9))
            h = settings.dt / n_c
            b = self.build(motion, timestep=h, method=settings.method, beta=self.joint_beta(settings.method, h))
            rc = Run(self, b, motion, settings, h)
            rc.damping = {**damping, "source": damping["source"] + f"; of the ideal mechanism (clearance joints "
                          f"closed) at {r.h:g} s; the run steps at the contact step {h:g} s"}
            return rc

        n = round(settings.dt / self.internal_step(settings.method, settings.dt, contact=False))
        tried = []
        while True:
            r, dd = measured(n)
            _, half = measured(2 * n)
            f, f2 = np.array(dd["frequency_hz"]), np.array(half["frequency_hz"])
            with np.errstate(all="ignore"):
                ferr = 4 / 3 * (f - f2) / f2 if f.size == f2.size else np.full(f.size, np.inf)
            tried.append(r.h)
            if not dd["frequency_hz"] and all(m.rigid for m in self.model.members):
                # all members rigid: no elastic mode for the step to be faithful to
                return contact_run(r, {**dd, "within_tolerance": True, "steps_tried": tried,
                                       "note": "all members rigid: no elastic modes to measure"})
            if dd["within_tolerance"] and (np.abs(ferr) <= FREQUENCY_TOLERANCE).all():
                return contact_run(r, {**dd, "frequency_error": [round(float(x), 5) for x in ferr],
                                       "frequency_tolerance": FREQUENCY_TOLERANCE, "steps_tried": tried})
            if self.timestep is not None or settings.dt / (2 * n) < MIN_STEP:
                raise SimulationError(self._unfaithful(settings, r.h, dd, ferr))
            n *= 2

    def _unfaithful(self, settings, h, dd, ferr) -> str:
        """Why a run at internal step h is refused, with the numbers."""
        why = ("the given timestep" if self.timestep is not None else
               f"halving the step down to {h:.3g} s (the floor is {MIN_STEP:g} s)")
        excess = np.array(dd["excess"])
        if excess.size and (excess > 1).any():
            i = int(np.argmax(excess))
            what = (f"a damping ratio of {dd['zeta_delivered'][i]:.4g} at mode {i + 1} ({dd['frequency_hz'][i]:.4g} Hz) "
                    f"of the start pose, where the model asks {dd['zeta_model'][i]:.4g} (Rayleigh alpha = "
                    f"{self.alpha:.4g} 1/s, beta = {self.beta:.4g} s; tolerance {DAMPING_TOLERANCE['rel']:.0%} + "
                    f"{DAMPING_TOLERANCE['abs']:g})")
        elif dd["spectral_radius"] > 1.0 + 1e-9:
            what = f"an unstable step map (spectral radius {dd['spectral_radius']:.8g})"
        else:
            i = int(np.argmax(np.abs(ferr)))
            what = (f"a period error of {ferr[i]:+.2%} at mode {i + 1} ({dd['frequency_hz'][i]:.4g} Hz; tolerance "
                    f"{FREQUENCY_TOLERANCE:.0%})")
        rod = "" if self.approximation == "chain" else " (the rod cannot cancel the integrator's numerical damping)"
        return (f"mujoco: the {settings.method} integrator at an internal step of {h:.3g} s delivers {what}{rod}; "
                f"{why} does not meet it")

    def modal_damping(self, pose=None, n: int = DAMPING_MODES):
        """(ω [rad/s], ζ) of the first ``n`` modes at ``pose`` from MuJoCo's own damped step map
        at h = MODAL_STEP (``discrete``, numerical damping compensated; :func:`step_map_damping`)."""
        pm = pose_motion(self.model, pose, self.linkage)
        h = MODAL_STEP
        b = self.build(pm, timestep=h, method="discrete", beta=self.joint_beta("discrete", h))
        gk = self.explicit_beta("discrete", h) * b.stiffness if self.approximation == "chain" else None
        dd = step_map_damping(b.model, h, self.alpha, self.beta, gk if gk is not None and gk.any() else None, n)
        return 2 * np.pi * np.array(dd["frequency_hz"]), np.array(dd["zeta_delivered"])

    def delivered_damping(self, settings: RunSettings, n: int = DAMPING_MODES) -> dict:
        """What a run with these settings delivers (the measurement :meth:`run` makes to choose
        its step; see :meth:`Run.delivered_damping`)."""
        dd = dict(self.run(settings).damping)
        dd["frequency_delivered_hz"] = dd["frequency_hz"]
        return dd

    def _simulate(self, settings: RunSettings, progress: bool) -> xr.Dataset:
        from ...progress import phase
        with phase("mujoco: building the model and choosing the internal step (delivered damping)", enabled=progress):
            r = self.run(settings)
        out = r.integrate(progress)
        motion = r.motion
        pos, vel, acc = motion.tool()
        ang, rate, aacc = motion.linkage.member_angle(r.built.tool_member)
        data = {"x": out[:, 0] - pos[:, 0], "y": out[:, 1] - pos[:, 1], "rz": _wrap(out[:, 2] - ang),
                "vx": out[:, 3] - vel[:, 0], "vy": out[:, 4] - vel[:, 1], "vrz": out[:, 5] - rate,
                "ax": out[:, 6] - acc[:, 0], "ay": out[:, 7] - acc[:, 1], "arz": out[:, 8] - aacc,
                "rigid_x": pos[:, 0], "rigid_y": pos[:, 1]}
        extra = None
        if r.contacts is not None:
            c = out[:, 9:].reshape(out.shape[0], -1, 4)
            extra = contact_variables({k: c[:, :, i] for i, k in enumerate(("ex", "ey", "delta", "fn"))},
                                      r.contacts.names, r.contacts.impacts, settings.t_end)
        return response_dataset(settings.time, data, backend=self.name, model=self.model,
                                settings={**settings.as_dict(), **(motion.settings or {}), **r.info()},
                                engines=self.engines, extra=extra)

    def dynamical_system(self, *, radius=None, omega=None, t_end=None, dt=None, method=None):
        """The run as a dynamical system (state: ``mj_getState`` with ``mjSTATE_FULLPHYSICS``)."""
        return MujocoSystem(self.run(self.run_settings(radius=radius, omega=omega, t_end=t_end, dt=dt, method=method)))


class Run:
    """One MuJoCo run along a rigid motion: the servo references, the damping relative to the
    rigid motion, stepping and sampling of the wrist tip."""

    def __init__(self, sim: MujocoSimulator, built, motion, settings: RunSettings, h: float):
        self.sim, self.built, self.motion, self.settings, self.h = sim, built, motion, settings, h
        m = self.m = built.model
        m.opt.disableflags |= int(mujoco.mjtDisableBit.mjDSBL_AUTORESET)
        self.d = mujoco.MjData(m)
        t = motion.t
        qd, qdd = built.rigid_qvel(motion.linkage)
        self.theta = CubicHermiteSpline(t, motion.motor_angle, motion.motor_rate)
        self.theta_rate = CubicHermiteSpline(t, motion.motor_rate, motion.motor_acc)
        self.rigid_qvel = CubicHermiteSpline(t, qd, qdd)
        self.theta0 = motion.motor_angle[0].copy()
        self.lead = h if settings.method == "discrete" else 0.0   # discrete: servo implicit, aim at t+h
        self.alpha = sim.alpha
        self.gamma = sim.explicit_beta(settings.method, h)
        self._gk = self.gamma * built.stiffness if self.gamma else None   # γK (K: the diagonal hinge springs)
        self.damping = None                                              # set by MujocoSimulator.run
        self.tool_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool")
        self.prev_site = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, "tool_prev")   # rod only
        self.n_sub = int(round(settings.dt / h))
        self._mv = np.zeros(m.nv)
        self._jac = [np.zeros((3, m.nv)) for _ in range(4)]
        self.contacts = Contacts(m, built.contacts) if getattr(built, "contacts", None) else None   # chain only
        self.reset()

    def reset(self):
        d = self.d
        mujoco.mj_resetData(self.m, d)
        d.qvel[:] = self.rigid_qvel(0.0)      # rigid motion at t = 0, elastic coordinates at rest
        mujoco.mj_forward(self.m, d)
        if self.contacts is not None:
            self.contacts.start(self.m, d)

    def _controls(self, times):
        """Controls (servo references, aimed at t + lead) and rigid generalised velocities at
        ``times`` (one row per time), evaluated once for a block of steps."""
        b = self.built
        ctrl = np.zeros((times.size, self.m.nu))
        ctrl[:, b.pos_act] = self.theta(times + self.lead) - self.theta0
        ctrl[:, b.vel_act] = self.theta_rate(times + self.lead)
        return ctrl, self.rigid_qvel(times)

    def _apply(self, ctrl, qvel_rigid, step: bool = False):
        """Controls, the mass-proportional damping −α M (q̇ − q̇_rigid), the explicit
        anti-damping γK(q̇ − q̇_rigid) and the clearance contacts' forces for the current state
        (needs M and the kinematics at the current state: after ``mj_step1`` or ``mj_forward``;
        ``step``: at the start of a step, which moves the contacts' impact memory on)."""
        d = self.d
        d.ctrl[:] = ctrl
        rel = d.qvel - qvel_rigid
        if self.alpha:
            mujoco.mj_mulM(self.m, d, self._mv, rel)
            if self._gk is not None:
                d.qfrc_applied[:] = self._gk * rel - self.alpha * self._mv
            else:
                d.qfrc_applied[:] = -self.alpha * self._mv
        elif self._gk is not None:
            d.qfrc_applied[:] = self._gk * rel
        if self.contacts is not None:
            if not self.alpha and self._gk is None:
                d.qfrc_applied[:] = 0.0
            self.contacts.apply(self.m, d, step)

    def delivered_damping(self, n: int = DAMPING_MODES) -> dict:
        """The damping this run delivers at its first ``n`` modes at the start pose (its own
        internal step, see :func:`step_map_damping`)."""
        return step_map_damping(self.m, self.h, self.alpha, self.sim.beta, self._gk, n)

    def advance(self, n_steps: int, sample_every: int = 0):
        """``n_steps`` internal steps from the current time; with ``sample_every`` > 0, the
        wrist sampled (:meth:`sample`) after every ``sample_every`` steps, returned as rows."""
        m, d, h = self.m, self.d, self.h
        # the clock is the step count times h: MuJoCo's d.time accumulates round-off (5e-12 s
        # after 1.2e6 steps of 1e-6 s, and growing), and the servo references computed from it
        # would drift in phase against the step count, so that a periodic orbit sampled every
        # revolution's steps would not repeat (docs/bench.md, the periodic clearance control)
        k0 = round(d.time / h)
        times = (k0 + np.arange(n_steps + 1)) * h
        if times[-1] > self.motion.t[-1] + 0.5 * h:
            raise SimulationError(f"mujoco: cannot advance past the end of the planned motion (t = {self.motion.t[-1]:g} s)")
        ctrl, qvr = self._controls(times)
        rows = []
        messages = []
        counts = d.warning.number.copy()               # a repeated warning reaches the handler only once
        previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(messages.append)   # engine warnings become our error (no MUJOCO_LOG.TXT)
        step1, step2, apply = mujoco.mj_step1, mujoco.mj_step2, self._apply
        try:
            d.time = times[0]
            for i in range(n_steps):
                step1(m, d)                # positions and velocities: M at the current state
                apply(ctrl[i], qvr[i], True)
                step2(m, d)
                d.time = times[i + 1]      # not d.time + h (see above)
                if messages:
                    break
                if sample_every and (i + 1) % sample_every == 0:
                    rows.append(self.sample(ctrl[i + 1], qvr[i + 1]))
        finally:
            mujoco.set_mju_user_warning(previous)
        repeated = [mujoco.mjtWarning(k).name for k in np.nonzero(d.warning.number > counts)[0]]
        if messages or repeated or not np.isfinite(d.qvel).all():
            why = messages[0].strip() if messages else (f"engine warning {repeated[0]}" if repeated else "non-finite velocities")
            raise DivergenceError(f"mujoco: the simulation blew up at t = {d.time:.6g} s ({why}; internal step "
                                  f"{self.h:g} s, method {self.settings.method}); nothing was written", t=float(d.time))
        return rows

    def sample(self, ctrl=None, qvel_rigid=None) -> np.ndarray:
        """Tool position, angle; their rates; their accelerations (9 numbers) at the current state
        (``ctrl``, ``qvel_rigid``: the controls and rigid velocities now, if already known)."""
        m, d, b = self.m, self.d, self.built
        if ctrl is None:
            ctrl, qvel_rigid = (x[0] for x in self._controls(np.array([d.time])))
        # qacc of a step is its (v⁺ − v)/h: the last step's and the next one's, averaged, are the
        # central difference (v_{k+1} − v_{k−1})/2h at the sample (one-sided, it lags by h/2)
        qacc_last = d.qacc.copy()
        mujoco.mj_forward(m, d)
        self._apply(ctrl, qvel_rigid)
        mujoco.mj_forwardSkip(m, d, int(mujoco.mjtStage.mjSTAGE_VEL), 0)   # the forces changed, not q or v
        qacc = 0.5 * (qacc_last + d.qacc)
        if self.contacts is not None:
            return np.r_[self._sample_tool(qacc), self.contacts.last.ravel()]
        return self._sample_tool(qacc)

    def _sample_tool(self, qacc) -> np.ndarray:
        m, d, b = self.m, self.d, self.built
        jp, jr, jpd, jrd = self._jac
        mujoco.mj_jacSite(m, d, jp, jr, self.tool_site)
        p, v = d.site_xpos[self.tool_site], jp @ d.qvel
        if b.kind == "rod":
            # the tip edge (previous vertex -> tool vertex): the rod's tangent at the tip;
            # point bodies have no rotation, so v and a are the slide rates themselves
            mujoco.mj_jacSite(m, d, jpd, jrd, self.prev_site)
            a = jp @ qacc + self._point_jdot(jp, self.tool_site)
            pp, vp = d.site_xpos[self.prev_site], jpd @ d.qvel
            ap = jpd @ qacc + self._point_jdot(jpd, self.prev_site)
            e, ed, edd = (p - pp)[:2], (v - vp)[:2], (a - ap)[:2]
            e2 = e @ e
            cross = e[0] * ed[1] - e[1] * ed[0]
            w = cross / e2
            al = (e[0] * edd[1] - e[1] * edd[0]) / e2 - 2 * (e @ ed) * cross / e2**2
            return np.array([p[0], p[1], math.atan2(e[1], e[0]), v[0], v[1], w, a[0], a[1], al])
        mujoco.mj_jacDot(m, d, jpd, jrd, d.site_xpos[self.tool_site], b.tool_body)
        R = d.xmat[b.tool_body].reshape(3, 3)
        a = jp @ qacc + jpd @ d.qvel
        phi = math.atan2(R[1, 0], R[0, 0])
        w, al = jr[2] @ d.qvel, jr[2] @ qacc + jrd[2] @ d.qvel
        other, offset = getattr(b, "tool_pair", (-1, 0.0))
        if other >= 0:        # the mean of the two pieces at the station (Built.tool_pair)
            jp2, jr2 = np.zeros((3, m.nv)), np.zeros((3, m.nv))
            jpd2, jrd2 = np.zeros((3, m.nv)), np.zeros((3, m.nv))
            mujoco.mj_jacBody(m, d, jp2, jr2, other)
            mujoco.mj_jacDot(m, d, jpd2, jrd2, d.xpos[other], other)
            R2 = d.xmat[other].reshape(3, 3)
            phi += 0.5 * _wrap(math.atan2(R2[1, 0], R2[0, 0]) - offset - phi)
            w = 0.5 * (w + jr2[2] @ d.qvel)
            al = 0.5 * (al + jr2[2] @ qacc + jrd2[2] @ d.qvel)
        return np.array([p[0], p[1], phi, v[0], v[1], w, a[0], a[1], al])

    def _point_jdot(self, jp, site):
        """J̇ q̇ of a site (the velocity-product part of its acceleration)."""
        m, d = self.m, self.d
        jpd, jrd = np.zeros((3, m.nv)), np.zeros((3, m.nv))
        body = int(m.site_bodyid[site])
        mujoco.mj_jacDot(m, d, jpd, jrd, d.site_xpos[site], body)
        return jpd @ d.qvel

    def integrate(self, progress=False) -> np.ndarray:
        N = self.settings.n_steps + 1
        out = np.zeros((N, 9 + (4 * len(self.contacts.names) if self.contacts is not None else 0)))
        out[0] = self.sample()
        # a bar on a terminal only, phase lines otherwise (the base class's progress)
        bar = self.sim.progress(self.settings, N - 1, enabled=progress and N > 2000, unit="sample")
        ref = self.motion.linkage.point(self.built.tool_ref)[0]
        block = max(1, BLOCK_STEPS // self.n_sub)        # output samples per block of controls
        k = 1
        try:
            while k < N:
                n = min(block, N - k)
                out[k:k + n] = self.advance(n * self.n_sub, sample_every=self.n_sub)
                bad = (~np.isfinite(out[k:k + n]).all(axis=1)
                       | (np.abs(out[k:k + n, :2] - ref[k:k + n]).max(axis=1) > self.sim.bound))
                if bad.any():
                    t_bad = float(self.motion.t[k + int(np.argmax(bad))])
                    raise DivergenceError(f"mujoco: the wrist left the rigid path by more than {self.sim.bound:g} m "
                                          f"at t = {t_bad:.6g} s; nothing was written", t=t_bad)
                k += n
                bar.update(n)
        finally:
            bar.close()
        return out

    def info(self) -> dict:
        b, m = self.built, self.m
        return {**self.sim.options, "integrator": self.settings.method, "internal_step": self.h,
                "substeps": self.n_sub, "nv": m.nv, "n_pieces": b.n_pieces, "approximation": b.kind,
                "loops_closed_at": b.loops, "rayleigh_alpha": self.alpha, "rayleigh_beta": self.sim.beta,
                "joint_damping_beta": self.sim.joint_beta(self.settings.method, self.h),
                "explicit_damping_beta": self.gamma,
                "mass_damping": "qfrc_applied = -alpha M (qvel - qvel_rigid)"
                                + (" + explicit_damping_beta K (qvel - qvel_rigid)" if self.gamma else ""),
                "damping_delivered": self.damping,
                "servo_lead": self.lead, "accelerations": "J qacc + Jdot qvel at the samples, qacc the mean of the last and the next step's (v+ - v)/h",
                "initial_state": "rest (undeformed, rigid velocities)", "axially_rigid": not self.sim.axial,
                "axial_stiffness": ("a slide spring per piece, EA over the distance between piece centres"
                                    if self.sim.axial else
                                    "not modelled: " + ("the edge lengths are held by constraints" if b.kind == "rod"
                                                        else "the pieces are rigid") + ", the members' EA is not used "
                                                                                      "(docs/mujoco.md)"),
                **({"tool_rotation": "the mean of the two pieces' angles at the tool station (Built.tool_pair)"}
                   if getattr(b, "tool_pair", (-1,))[0] >= 0 else {}),
                **({"contact": "backends/contact.py ContactLaw.pin between the journal's and the bearing's sites, "
                               "applied explicitly (mj_applyFT into qfrc_applied from the state at the start of "
                               "each step); impact memory in userdata",
                    "contact_step": self.sim.contact_step} if self.contacts is not None else {}),
                **({"rod": "1-D flex, circle section, lumped vertex masses; pins and loops by shared vertex bodies",
                    "stiffness_damping": "flex damping = joint_damping_beta (stiffness-proportional)",
                    "edge_constraint_tc": self.sim.loop_tc} if b.kind == "rod" else {})}


class Contacts:
    """The clearance joints of a run: backends/contact.py's force (``pin_law``) between each
    joint's journal site and bearing site, applied with its moments (friction) through
    ``mj_applyFT``.

    The impact memory (per joint: the approach velocity, and the penetration and its rate at the
    last step's start) lives in ``d.userdata``, so ``mj_getState``/``mj_setState`` carry it and
    a restored run continues bit for bit. ``last`` (joints × 4: e_x, e_y, δ, F_n) is what the
    last :meth:`apply` computed, for the samples."""

    def __init__(self, m, contacts):
        site = lambda n: mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_SITE, n)
        self.names = [c[0] for c in contacts]
        self.laws = [ContactLaw.from_clearance(c[1]) for c in contacts]
        self.params = [law.parameters() for law in self.laws]
        self._out = [0.0] * PIN_OUT
        self.sites = [(site(c[2]), site(c[3])) for c in contacts]
        self.bodies = [(int(m.site_bodyid[a]), int(m.site_bodyid[b])) for a, b in self.sites]
        if m.nuserdata < 3 * len(contacts):
            raise SimulationError(f"mujoco: the model has {m.nuserdata} userdata slots, the contacts need {3 * len(contacts)}")
        self.last = np.zeros((len(contacts), 4))
        self.impacts = []                  # rows of results.IMPACT_VARS (the run's record, from start())
        self._open = [-1] * len(contacts)  # the row of each joint's impact under way
        self._va, self._vb = np.zeros(6), np.zeros(6)
        self._f, self._t = np.zeros(3), np.zeros(3)

    def _kinematics(self, m, d, i):
        a, b = self.sites[i]
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, a, self._va, 0)
        mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_SITE, b, self._vb, 0)
        e = d.site_xpos[a][:2] - d.site_xpos[b][:2]
        ed = self._va[3:5] - self._vb[3:5]
        dist = math.hypot(e[0], e[1])
        rate = float(e @ ed) / dist if dist > 0 else 0.0
        return e, ed, dist - self.laws[i].radial, rate

    def start(self, m, d):
        """The memory at the start of a run: no impact, the current penetration and rate."""
        self.impacts, self._open = [], [-1] * len(self.names)
        for i in range(len(self.names)):
            _, _, delta, rate = self._kinematics(m, d, i)
            d.userdata[3 * i: 3 * i + 3] = (0.0, delta, rate)
        self.apply(m, d, False)

    def apply(self, m, d, step: bool):
        for i, law in enumerate(self.laws):
            e, ed, delta, rate = self._kinematics(m, d, i)
            k = 3 * i
            # the approach velocity for the state now (as after a step from the memory's state);
            # at the start of a step it becomes the memory
            approach = approach_velocity(d.userdata[k + 1], delta, d.userdata[k + 2], rate, d.userdata[k])
            if step:
                self._impact(i, d.userdata[k + 1], delta, approach, float(d.time), m.opt.timestep)
                d.userdata[k: k + 3] = (approach, delta, rate)
            fn = 0.0
            if delta > 0.0:
                o = self._out
                pin_law(float(e[0]), float(e[1]), float(ed[0]), float(ed[1]), float(approach), float(self._va[2]),
                        float(self._vb[2]), *self.params[i], o)
                fn = o[2]
                a, b = self.sites[i]
                ba, bb = self.bodies[i]
                self._f[0], self._f[1], self._t[2] = o[4], o[5], o[6]
                mujoco.mj_applyFT(m, d, self._f, self._t, d.site_xpos[a], ba, d.qfrc_applied)
                self._f[0], self._f[1], self._t[2] = -o[4], -o[5], o[7]
                mujoco.mj_applyFT(m, d, self._f, self._t, d.site_xpos[b], bb, d.qfrc_applied)
            self.last[i] = (e[0], e[1], delta, fn)
            if step and self._open[i] >= 0:
                row = self.impacts[self._open[i]]
                row[3], row[5] = max(row[3], fn), max(row[5], delta)

    def _impact(self, i, delta_old, delta, approach, t, h):
        """The impact table: a row opens where δ crosses 0 upwards (start and end times
        interpolated linearly in δ over the last step, v⁻ the approach velocity), closes where
        it falls back."""
        if delta > 0.0 >= delta_old:
            t0 = t - h + h * (-delta_old / (delta - delta_old))
            self._open[i] = len(self.impacts)
            self.impacts.append([float(i), t0, float(approach), 0.0, math.nan, 0.0])
        elif delta <= 0.0 < delta_old and self._open[i] >= 0:
            self.impacts[self._open[i]][4] = t - h + h * (delta_old / (delta_old - delta))
            self._open[i] = -1


def step_map_damping(m, h: float, alpha: float, beta: float, gk=None, n: int = DAMPING_MODES) -> dict:
    """Modal damping delivered by the internal step of ``m`` (its integrator and step h, joint
    damping as built; ``mj_step1``, the applied forces −αM q̇ + γK q̇ (``gk`` = γK), ``mj_step2``)
    at its assembled pose, at rest, motors held, gravity off: the map of K steps by central
    differences, its eigenvalues z, s = log(z)/(Kh), ζ = −Re s/|s| at ω = |s| for the first ``n``
    oscillating modes (the overdamped constraint and servo modes dropped), beside the model's
    Rayleigh ζ = α/2ω + βω/2. K = 1, or, when one step turns mode n by less than
    ``MAP_TURN`` rad (small h: the damping would drown in the differences' noise), the steps that
    turn it by about that much."""
    with np.errstate(all="ignore"):              # an unstable map gives inf/NaN: refused below
        return _damping_of_maps(m, h, alpha, beta, gk, n)


def _damping_of_maps(m, h, alpha, beta, gk, n):
    z1 = _step_map(m, h, alpha, gk, 1)
    s1 = np.log(z1) / h
    w1 = np.abs(s1)
    keep = (s1.imag > 0) & (-s1.real < 0.3 * w1)        # drops the overdamped constraint and servo modes
    sel = s1[keep][np.argsort(w1[keep])[:n]]
    radius = float(np.abs(z1).max())
    K = 1
    if sel.size and abs(sel[-1]) * h < MAP_TURN:
        K = int(min(MAP_MAX_STEPS, MAP_TURN // (abs(sel[-1]) * h)))
    if K > 1:
        # the K-step map's eigenvalue of each selected mode: the one nearest exp(s1·Kh) (higher
        # modes alias over K steps; the selected ones turn by at most MAP_TURN < π)
        zK = _step_map(m, h, alpha, gk, K)
        sel = np.array([np.log(zK[np.argmin(np.abs(zK - np.exp(si * K * h)))]) / (K * h) for si in sel])
    w, zeta = np.abs(sel), -sel.real / np.maximum(np.abs(sel), 1e-300)
    model = alpha / (2 * w) + beta * w / 2
    tol = DAMPING_TOLERANCE["rel"] * model + DAMPING_TOLERANCE["abs"]
    excess = np.abs(zeta - model) / tol
    return {"frequency_hz": [round(float(x), 6) for x in w / (2 * np.pi)],
            "zeta_model": [round(float(x), 7) for x in model],
            "zeta_delivered": [round(float(x), 7) for x in zeta],
            "excess": [round(float(x), 4) for x in excess],
            "spectral_radius": radius,
            "within_tolerance": bool(excess.size == n and (excess <= 1.0).all() and radius <= 1.0 + 1e-9),
            "tolerance": dict(DAMPING_TOLERANCE),
            "source": f"eigenvalues of the map of {K} internal step(s) (h = {h:g} s) at the start pose, "
                      f"central differences, motors held, gravity off"}


def _step_map(m, h, alpha, gk, K):
    """The eigenvalues of the K-step map (see :func:`step_map_damping`)."""
    d = mujoco.MjData(m)
    gravity = m.opt.gravity.copy()
    m.opt.gravity[:] = 0.0
    mv = np.zeros(m.nv)

    def step():
        mujoco.mj_step1(m, d)
        if alpha:
            mujoco.mj_mulM(m, d, mv, d.qvel)
        d.qfrc_applied[:] = -alpha * mv + (gk * d.qvel if gk is not None else 0.0)
        mujoco.mj_step2(m, d)

    messages = []
    previous = mujoco.get_mju_user_warning()
    mujoco.set_mju_user_warning(messages.append)       # no MUJOCO_LOG.TXT: a warning means unstable
    try:
        mujoco.mj_resetData(m, d)                     # the assembled pose, at rest, ctrl 0: motors held
        mujoco.mj_forward(m, d)
        x0 = np.zeros(mujoco.mj_stateSize(m, STATE))
        mujoco.mj_getState(m, d, x0, STATE)
        nv = m.nv
        A = np.zeros((2 * nv, 2 * nv))
        out = {}
        for i in range(2 * nv):
            for sign in (1.0, -1.0):
                mujoco.mj_setState(m, d, x0, STATE)
                if i < nv:
                    dq = np.zeros(nv)
                    dq[i] = sign * FD_EPS
                    mujoco.mj_integratePos(m, d.qpos, dq, 1.0)
                else:
                    d.qvel[i - nv] += sign * FD_EPS
                for _ in range(K):
                    step()
                out[sign] = (d.qpos.copy(), d.qvel.copy())
            dq = np.zeros(nv)
            mujoco.mj_differentiatePos(m, dq, 1.0, out[-1.0][0], out[1.0][0])
            A[:nv, i] = dq / (2 * FD_EPS)
            A[nv:, i] = (out[1.0][1] - out[-1.0][1]) / (2 * FD_EPS)
    finally:
        m.opt.gravity[:] = gravity
        mujoco.set_mju_user_warning(previous)
    if messages or not np.isfinite(A).all():
        return np.array([np.inf + 0j])                # the step blew up: an unstable map
    return np.linalg.eigvals(A).astype(complex)


class MujocoSystem:
    """A run as a dynamical system for Benettin's method (see ``Simulator.dynamical_system``)."""

    def __init__(self, run: Run):
        self.run = run
        m = run.m
        self.size = mujoco.mj_stateSize(m, STATE)
        off = mujoco.mj_stateSize(m, int(mujoco.mjtState.mjSTATE_TIME))
        self.qpos = slice(off, off + m.nq)
        self.qvel = slice(off + m.nq, off + m.nq + m.nv)

    @property
    def time(self) -> float:
        return float(self.run.d.time)

    def get_state(self) -> np.ndarray:
        x = np.zeros(self.size)
        mujoco.mj_getState(self.run.m, self.run.d, x, STATE)
        return x

    def set_state(self, x) -> None:
        mujoco.mj_setState(self.run.m, self.run.d, np.asarray(x, float), STATE)
        mujoco.mj_forward(self.run.m, self.run.d)

    def advance(self, duration: float) -> None:
        n = int(round(duration / self.run.h))
        if abs(n * self.run.h - duration) > 1e-9 * max(1.0, duration):
            raise SimulationError(f"mujoco: advance({duration}) is not a multiple of the internal step {self.run.h:g} s")
        while n > 0:
            k = min(n, 1000)
            self.run.advance(k)
            n -= k

    def sample(self, duration: float, every: int) -> dict:
        """Advance by ``duration`` and sample the contact variables after every ``every`` output
        steps (``dt`` of the run, ``n_sub`` internal steps each): the samples of ``simulate`` at
        those steps (the same stepping and sampling), for records too long for one response.
        Returns ``t`` (m,), ``ex``, ``ey``, ``delta``, ``fn`` (m, joints) and ``impacts``, the rows
        (:data:`flexchaos.results.IMPACT_VARS`) of the impacts that started in the span."""
        r = self.run
        c = r.contacts
        if c is None:
            raise SimulationError("mujoco: sample() needs clearance joints (it samples their contact variables)")
        dt = r.settings.dt
        steps = int(round(duration / dt))
        every = int(every)
        if steps < 1 or abs(steps * dt - duration) > 1e-9 * max(1.0, duration) or every < 1 or steps % every:
            raise SimulationError(f"mujoco: sample({duration}, every={every}) needs a whole number of samples of "
                                  f"{every} output steps of {dt:g} s")
        m, nc = steps // every, len(c.names)
        c._open = [-1] * nc                      # impacts are recorded from their start in the span
        n0 = len(c.impacts)
        rows = []
        # simulate's blocks of controls, sampled at every output step as simulate samples
        block = max(1, BLOCK_STEPS // r.n_sub)
        done = 0
        while done < steps:
            n = min(block, steps - done)
            rows.extend(r.advance(n * r.n_sub, sample_every=r.n_sub))
            done += n
        con = np.asarray(rows)[every - 1::every, 9:].reshape(m, nc, 4)
        out = {"t": float(r.d.time) - dt * every * np.arange(m - 1, -1, -1)}
        out.update({key: con[:, :, i] for i, key in enumerate(("ex", "ey", "delta", "fn"))})
        out["impacts"] = np.array(c.impacts[n0:], float).reshape(-1, 6)
        return out

    def approach_velocities(self) -> np.ndarray:
        """(nc,): every clearance joint's impact memory now, the approach velocity v⁻ [m/s] of its
        contact under way (0 in free flight; ``userdata``, 3 slots per joint)."""
        c = self.run.contacts
        return np.zeros(0) if c is None else np.array(self.run.d.userdata[0:3 * len(c.names):3], float)

    def offset(self) -> np.ndarray:
        """(nc, 2): every clearance joint's journal centre relative to its bearing centre now, e
        [m] (``contact_ex``, ``contact_ey`` of a response), for records sampled from the system."""
        c = self.run.contacts
        if c is None:
            return np.zeros((0, 2))
        m, d = self.run.m, self.run.d
        mujoco.mj_kinematics(m, d)               # the sites at the current qpos (a step leaves them one step old)
        return np.array([d.site_xpos[a][:2] - d.site_xpos[b][:2] for a, b in c.sites])

    def station_positions(self):
        """Positions of the members' points at the common stations now (see :mod:`.shapes`)."""
        from .shapes import station_positions
        return station_positions(self.run.sim.model, self.run.built, self.run.d.qpos)

    def state_weights(self) -> np.ndarray:
        """1 on positions, 1/ω₁ on velocities (ω₁ of the test pose), 0 on time and the rest. A
        model without an elastic mode (rigid members only, e.g. the clearance slider-crank) has
        no ω₁: the motor's speed stands for it, as in fe."""
        w = np.zeros(self.size)
        f = np.asarray(self.run.sim.modes(n=1).frequency_hz, float)
        if f.size:
            w1 = 2 * np.pi * float(f[0])
        else:
            w1 = float(getattr(self.run.sim.model.trajectory, "omega", 1.0) or 1.0)
        w[self.qpos], w[self.qvel] = 1.0, 1.0 / w1
        return w

    def perturbation_basis(self) -> np.ndarray:
        """Unit perturbations of every generalised position and velocity (not of time)."""
        idx = np.r_[np.arange(self.size)[self.qpos], np.arange(self.size)[self.qvel]]
        B = np.zeros((self.size, idx.size))
        B[idx, np.arange(idx.size)] = 1.0
        return B
