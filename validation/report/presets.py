"""Report presets: how much work a report does, in the units of the model's own motion.

A :class:`Preset` names no robot. Its lengths are multiples of the model's own run (its
trajectory's ``t_end``), its grids multiples of the model's own radius and speed, its steps
multiples of the model's own ``solver.dt``. :meth:`Preset.for_model` turns it into a
:class:`Plan`: the concrete seconds, metres and rad/s one report of one model runs, every
per-preset setting in one place (the sections read nothing else).

The factors were chosen on the paper's robot (a 40-s run, R = 0.05 m, ω = π/2 rad/s, dt = 0.01 s),
so that there they give the grids the report always had (values rounded to five significant
digits: 0.02 m, 1.5708 rad/s); on another model they scale with its motion."""

from __future__ import annotations

import math
from dataclasses import dataclass, field, replace

import numpy as np

from ...errors import FlexchaosError
from ...models.motion import motion_period

#: fe's largest Newmark step for model-based exponents: above it its Newmark lets the stiff modes
#: ring instead of damping them (docs/fe.md; the same bound as backends/fe/floquet.py's MAX_DT)
FE_MAX_DT = 1e-3
#: trajectory periods after the transient in the exponent-vs-speed sweep: slow motions leave
#: Rosenstein enough samples beyond its temporal exclusion (one mean period)
MIN_PERIODS = 8

_R0, _W0, _F0 = 0.05, math.pi / 2, 0.25          # the paper robot's radius, speed and its frequency ω/2π
_W1 = 2 * math.pi * 6.84                          # the paper robot's first natural frequency [rad/s]


def nice(x: float, digits: int = 5) -> float:
    """``x`` rounded to ``digits`` significant digits (0.020000000000000004 -> 0.02)."""
    return float(f"{x:.{digits}g}")


def _over(values, base):
    """Multiples of ``base`` that give ``values`` on the paper robot."""
    return tuple(v / base for v in values)


@dataclass(frozen=True)
class Preset:
    """Every per-preset setting of the report, relative to the model's motion."""
    t_end: float = 1.0                   # main run, in model runs (trajectory.t_end)
    t_transient: float = 0.25            # dropped before the chaos indicators, in model runs
    radii: tuple = ()                    # circle radius multiples (f1 and exponents vs R; Fig. 5a / 13)
    omegas: tuple = ()                   # speed multiples (exponents vs speed; Fig. 5b / 14)
    n_poses: int = 8                     # frozen poses per period for the mean f1
    bif_freqs: tuple = ()                # excitation frequency multiples of the motion's ω/2π (Fig. 12)
    # periods sampled per bifurcation point, after a transient of t_transient seconds rounded up to
    # whole periods (the transient decays in time, not per period)
    bif_samples: int = 20
    # Benettin: per backend ("fe") and for the others ("other"): dt (fe: the model's dt, at most
    # FE_MAX_DT; None: the backend's own), t_transient, t_total, renorm_interval in model runs
    benettin: dict = field(default_factory=dict)
    sweep_backends: tuple = ("fe",)      # backends that run the sweeps (others: main run only)
    n_surrogates: int = 19
    sweep_t_end: float | None = None     # record length of the exponent sweeps, in model runs; None: t_end
    zero_one_periods: int = 0            # 0-1 test once per period over this many periods (0: not run)
    zero_one_backends: tuple = ("fe",)
    # FD Floquet of the backends without an exact monodromy (t_transient in model runs)
    floquet_other: dict = field(default_factory=lambda: {"n_dirs": 2, "n_iter": 2, "t_transient": 0.1})
    # fe's stability map: cells, and the speed range as multiples of the structure's first natural
    # frequency ω1 = 2π f1 at the test pose (parametric resonances sit at 2ω_j/k and (ω_i + ω_j)/k);
    # the radius range 0.2-2 x the model's radius on a circle; None: no map
    stability: dict | None = None
    # the tongue search (radius multiple, speed range in multiples of ω1), or None
    closure: dict | None = None
    # which variants the assumptions table computes (None: all)
    assumption_variants: tuple | None = ("model",)
    # the robot-with-a-clearance study's map points ((pin, clearance [m], speed multiple), ...)
    clearance_points: tuple = ()
    sensitivity_short: bool = True       # two settings per row of Rosenstein's sensitivity table
    fig5_geometric: bool = False         # Fig. 5 computed also with geometric stiffness
    assumption_radii: bool = False       # the assumptions table also computes f1 along the circle per radius

    @classmethod
    def from_absolute(cls, model, **settings) -> "Preset":
        """The preset that gives ``model`` exactly these settings in its own units (seconds,
        metres, rad/s, Hz; Benettin's times in seconds, its dt derived as always): a preset made
        for one model, e.g. in a test or a study. Other fields as :class:`Preset` takes them."""
        traj = model.trajectory
        T0 = float(traj.t_end)
        R0, w0 = getattr(traj, "radius", None), float(traj.omega)
        conv = {"t_end": T0, "t_transient": T0, "sweep_t_end": T0}
        out = {}
        for k, v in settings.items():
            if k in conv and v is not None:
                out[k] = v / conv[k]
            elif k == "radii":
                out[k] = tuple(r / R0 for r in v)
            elif k == "omegas":
                out[k] = tuple(w / w0 for w in v)
            elif k == "bif_freqs":
                out[k] = tuple(f / (w0 / (2 * math.pi)) for f in v)
            elif k == "benettin":
                out[k] = {b: {kk: vv / T0 for kk, vv in d.items() if kk != "dt"} for b, d in v.items()}
            else:
                out[k] = v
        return cls(**out)

    def for_model(self, model, name: str = "") -> "Plan":
        """The concrete settings of this preset for ``model``."""
        traj = model.trajectory
        if traj is None:
            return Plan(name=name, preset=self, periodic=False, has_motion=False)
        T0 = float(traj.t_end)
        R0 = getattr(traj, "radius", None)
        w0 = float(traj.omega) if getattr(traj, "omega", None) else None
        periodic = motion_period(model) is not None and w0 > 0      # the grids are multiples of a positive speed
        dt0 = float(model.solver.dt)

        def steps(x, k=1):       # a duration on the model's time grid (every backend advances in its steps),
            return max(k, k * round(x / (k * dt0))) * dt0     # a multiple of k steps

        def ben(b, fe):
            dt = nice(min(dt0, FE_MAX_DT)) if fe else None
            return {"dt": dt, "t_transient": steps(b["t_transient"] * T0), "t_total": steps(b["t_total"] * T0, 2),    # its half aligns the estimate
                    "renorm_interval": steps(b["renorm_interval"] * T0)}
        radii = tuple(nice(f * R0) for f in self.radii) if R0 is not None else ()
        omegas = tuple(nice(f * w0) for f in self.omegas) if periodic else ()
        bif = tuple(nice(f * w0 / (2 * math.pi), 4) for f in self.bif_freqs) if periodic else ()
        stab = None
        if self.stability is not None and periodic:
            s = self.stability
            stab = {"n_radii": s["n_radii"] if R0 is not None else 1, "n_omegas": s["n_omegas"],
                    "w_range_omega1": tuple(s["w_range"]),
                    "r_range": tuple(nice(f * R0) for f in (0.2, 2.0)) if R0 is not None else None}
        closure = None
        if self.closure is not None and periodic and R0 is not None:
            closure = {"radius": nice(self.closure["radius"] * R0), "w_range_omega1": tuple(self.closure["w_range"])}
        fo = dict(self.floquet_other)
        fo["t_transient"] = nice(fo["t_transient"] * T0)
        return Plan(name=name, preset=self, periodic=periodic, has_motion=True,
                    t_end=nice(self.t_end * T0), t_transient=nice(self.t_transient * T0), radii=radii,
                    omegas=omegas, n_poses=self.n_poses, bif_freqs=bif, bif_samples=self.bif_samples,
                    benettin={k: ben(b, k == "fe") for k, b in self.benettin.items()},
                    sweep_backends=self.sweep_backends, n_surrogates=self.n_surrogates,
                    sweep_t_end=None if self.sweep_t_end is None else nice(self.sweep_t_end * T0),
                    zero_one_periods=self.zero_one_periods if periodic else 0,
                    zero_one_backends=self.zero_one_backends, floquet_other=fo, stability=stab, closure=closure,
                    assumption_variants=self.assumption_variants,
                    clearance_points=tuple((p, c, nice(f * w0)) for p, c, f in self.clearance_points)
                    if periodic else (),
                    sensitivity_short=self.sensitivity_short, fig5_geometric=self.fig5_geometric,
                    assumption_radii=self.assumption_radii)


@dataclass(frozen=True)
class Plan:
    """One preset made concrete for one model: seconds, metres, rad/s and Hz."""
    name: str
    preset: Preset
    periodic: bool                       # the motion repeats with period 2π/ω (a circle, a motor at constant speed)
    has_motion: bool                     # the model has a trajectory to run at all
    t_end: float = 0.0
    t_transient: float = 0.0
    radii: tuple = ()
    omegas: tuple = ()
    n_poses: int = 8
    bif_freqs: tuple = ()
    bif_samples: int = 20
    benettin: dict = field(default_factory=dict)
    sweep_backends: tuple = ("fe",)
    n_surrogates: int = 19
    sweep_t_end: float | None = None
    zero_one_periods: int = 0
    zero_one_backends: tuple = ("fe",)
    floquet_other: dict = field(default_factory=dict)
    stability: dict | None = None
    closure: dict | None = None
    assumption_variants: tuple | None = ("model",)
    clearance_points: tuple = ()
    sensitivity_short: bool = True
    fig5_geometric: bool = False
    assumption_radii: bool = False

    #: the fields summary.json records as ``preset_settings`` (what the report always recorded)
    RECORDED = ("t_end", "t_transient", "radii", "omegas", "n_poses", "bif_freqs", "bif_samples", "benettin",
                "sweep_backends", "n_surrogates", "sweep_t_end", "zero_one_periods", "zero_one_backends")

    def recorded(self) -> dict:
        return {k: getattr(self, k) for k in self.RECORDED}

    def bif_transient_periods(self, f: float) -> int:
        """Whole periods at ``f`` [Hz] dropped before the bifurcation samples: t_transient rounded up."""
        return max(1, int(np.ceil(self.t_transient * f - 1e-9)))

    def benettin_for(self, backend: str) -> dict:
        return self.benettin.get(backend, self.benettin["other"])


_BIF = _over(tuple(np.round(np.linspace(0.02, 0.16, 8), 4)), _F0)

PRESETS: dict[str, Preset] = {
    "quick": Preset(t_end=1.0, t_transient=0.25, radii=_over((0.02, 0.05, 0.08, 0.11), _R0),
                    omegas=_over((0.5, 1.0, 1.5708, 2.0, 3.0), _W0), n_poses=8, bif_freqs=_BIF, bif_samples=20,
                    benettin={"fe": {"t_transient": 0.125, "t_total": 0.5, "renorm_interval": 0.0125},
                              # exudyn (generalized-alpha) and mujoco (discrete) damp high modes: their own step
                              "other": {"t_transient": 0.05, "t_total": 0.2, "renorm_interval": 0.0125}},
                    zero_one_periods=1000,
                    floquet_other={"n_dirs": 4, "n_iter": 4, "t_transient": 0.5},
                    stability={"n_radii": 4, "n_omegas": 8, "w_range": _over((0.1, 60.0), _W1)},
                    closure={"radius": 2.0, "w_range": _over((40.0, 46.0), _W1)},
                    assumption_variants=("model", "springs", "mass"), sensitivity_short=False, fig5_geometric=True, assumption_radii=True),
    # every backend on the same grids, sized for 10 minutes on 2 cores on the paper's robot (issue 14;
    # 565-566 s measured on the idle machine; each part is measured in summary.json "cost" and printed
    # by benchmarks/bench_preset.py). Exudyn and MuJoCo cost 0.07-0.12 s CPU per simulated second (fe
    # 0.002), so the grids are sized by simulated time: sweep records of 1.3 model runs, 8 excitation
    # frequencies with 6 periods each after the transient, fe's Floquet map 20 x 20 (30 x 30 took a
    # third of the 10 minutes: "paper-dense" has it)
    "paper": Preset(t_end=5.0, t_transient=0.5, radii=_over((0.01, 0.03, 0.05, 0.07, 0.09, 0.11, 0.13), _R0),
                    omegas=_over((0.25, 0.5, 0.75, 1.0, 1.25, 1.5708, 1.75, 2.0, 2.5, 3.0), _W0), n_poses=16,
                    bif_freqs=_BIF, bif_samples=6, sweep_t_end=1.3,
                    benettin={"fe": {"t_transient": 0.125, "t_total": 1.5, "renorm_interval": 0.0125},
                              "other": {"t_transient": 0.125, "t_total": 0.75, "renorm_interval": 0.0125}},
                    sweep_backends=("fe", "exudyn", "mujoco"), n_surrogates=39, zero_one_periods=1000,
                    floquet_other={"n_dirs": 6, "n_iter": 6, "t_transient": 0.5},
                    stability={"n_radii": 20, "n_omegas": 20, "w_range": _over((0.1, 60.0), _W1)},
                    closure={"radius": 2.0, "w_range": _over((20.0, 60.0), _W1)},
                    assumption_variants=None, clearance_points=(("E", 1e-4, 1.5708 / _W0), ("E", 1e-4, 17.0 / _W0),
                                                                ("C", 1e-4, 20.0 / _W0)),
                    sensitivity_short=False, fig5_geometric=True, assumption_radii=True),
    # a tiny run of every part, for the tests
    "smoke": Preset(t_end=0.2, t_transient=0.05, radii=_over((0.03, 0.05), _R0), omegas=_over((1.0, 1.5708), _W0),
                    n_poses=3, bif_freqs=_over((0.1, 0.16), _F0), bif_samples=3,
                    benettin={"fe": {"t_transient": 0.025, "t_total": 0.1, "renorm_interval": 0.0125},
                              "other": {"t_transient": 0.025, "t_total": 0.05, "renorm_interval": 0.0125}},
                    n_surrogates=9, zero_one_periods=30,             # 30 periods: the 'too short' path
                    floquet_other={"n_dirs": 2, "n_iter": 2, "t_transient": 0.1},
                    stability={"n_radii": 2, "n_omegas": 2, "w_range": _over((30.0, 60.0), _W1)},
                    assumption_variants=("model",)),
}
# denser sweeps: 5-run records, 32 excitation frequencies down to 0.02 x the motion's frequency
# with 40 periods each, the 30 x 30 Floquet map; fe alone takes a few minutes, exudyn and mujoco hours
PRESETS["paper-dense"] = replace(PRESETS["paper"], bif_freqs=_over(tuple(np.round(np.linspace(0.005, 0.16, 32), 4)), _F0),
                                 bif_samples=40, sweep_t_end=None,
                                 stability={"n_radii": 30, "n_omegas": 30, "w_range": _over((0.1, 60.0), _W1)})


def speed_range(factors, f1_hz: float) -> tuple:
    """A speed range given in multiples of ω1 = 2π f1, in rad/s (five significant digits)."""
    return tuple(nice(f * 2 * math.pi * f1_hz) for f in factors)


def plan(model, preset: str) -> Plan:
    if preset not in PRESETS:
        raise FlexchaosError(f"unknown preset {preset!r} (choose from {', '.join(PRESETS)})")
    return PRESETS[preset].for_model(model, preset)
