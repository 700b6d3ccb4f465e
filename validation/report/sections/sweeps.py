"""Sweeps over the parameters of the model's motion (through ``analysis.run_sweep``: resumable,
local processes or dask): f1 along the motion against the circle's radius (Fig. 5), the exponents
against the radius and the speed (Figs. 13-14), and a bifurcation diagram over the excitation
frequency (Fig. 12), for the backends the preset names."""

from __future__ import annotations

import hashlib
import json

import numpy as np

from ....analysis.indicators import CHANNELS
from ....results import jsonable
from .. import tasks
from ..figures import figure_class, save as save_figure
from ..presets import MIN_PERIODS
from ..section import Caption, ReportSection
from .exponents import STEP_BUDGET, model_dof, record_stride

#: the order in which the background process (--jobs >= 2) runs each backend's sweeps: the longest points first
ORDER = ("mle_w", "bif", "mle_R", "f1_R")
KEYS = ("x", "y", "rz", "combined")


def _digest(params) -> str:
    return hashlib.sha256(json.dumps(jsonable(params), sort_keys=True).encode()).hexdigest()[:8]


def specs(ctx) -> dict:
    """{backend: {key: (label, func, params, folder)}}: the report's sweeps, each in a folder keyed
    by its parameters (a changed preset computes anew beside the old points instead of being
    refused; the same one resumes)."""
    P, out = ctx.plan, ctx.out
    t_sweep = P.sweep_t_end or P.t_end
    base = {"model": ctx.model_ref, "model_hash": ctx.model.hash}
    # records of at least MIN_PERIODS periods: the period's stride (only where it strides: the same folders as before)
    stride = record_stride(ctx.model)
    ind = {"stride": stride} if stride > 1 else {}
    res = {}
    for name in names(ctx):
        b = {**base, "backend": name}
        d = {}
        if ctx.circle and P.radii:
            d["f1_R"] = ("f1 along the trajectory vs R", "f1_R", tasks.f1_along_trajectory,
                         [{**b, "radius": float(R), "n_poses": P.n_poses} for R in P.radii])
            d["mle_R"] = ("exponents vs R", "mle_R", tasks.chaos_indicators,
                          [{**b, "radius": float(R), "t_end": t_sweep, "t_transient": P.t_transient, **ind}
                           for R in P.radii])
        dt = ctx.model.solver.dt
        dof = getattr(ctx.sims.get("fe"), "n_dof", None) or model_dof(ctx.model)
        if P.omegas:
            # at least MIN_PERIODS periods after the transient, so that slow motions leave Rosenstein enough
            # samples beyond its temporal exclusion (one mean period); at most STEP_BUDGET steps
            d["mle_w"] = ("exponents vs ω", "mle_w", tasks.chaos_indicators,
                          [{**b, "omega": float(w), "t_end": min(max(t_sweep, P.t_transient + MIN_PERIODS * 2 * np.pi / w),
                                                                 budget_t(dt, t_sweep, dof)),
                            "t_transient": P.t_transient, **ind} for w in P.omegas])
        if P.bif_freqs:
            d["bif"] = ("bifurcation over the excitation frequency", "bifurcation", tasks.bifurcation_point,
                        [{**b, "frequency_hz": float(f), "transient_periods": P.bif_transient_periods(f),
                          "samples": bif_samples(P, f, dt, dof), "dt": dt} for f in P.bif_freqs])
        res[name] = {k: (label, func, params, out / "sweeps" / f"{name}_{folder}-{_digest(params)}")
                     for k, (label, folder, func, params) in d.items()}
    return res


def budget_t(dt: float, at_least: float, dof: int = 1) -> float:
    """The longest record within STEP_BUDGET steps x ``dof`` at ``dt`` (never shorter than ``at_least``)."""
    return max(at_least, STEP_BUDGET / dof * dt)


def bif_samples(P, f: float, dt: float, dof: int = 1) -> int:
    """Periods sampled at excitation frequency ``f``: the preset's, within STEP_BUDGET (at least 3)."""
    per = 1.0 / (f * dt)                                   # steps per period
    room = int(STEP_BUDGET / dof // per) - P.bif_transient_periods(f)
    return max(3, min(P.bif_samples, room))


def names(ctx):
    return [n for n in ctx.sims if n in ctx.plan.sweep_backends]


def summary(sw, P):
    from ....analysis import FailedPoint

    def val(r, path):
        if isinstance(r, FailedPoint):
            return None
        for p in path:
            r = r[p]
        return r

    out = {"R": list(P.radii), "omega": list(P.omegas)}
    if "f1_R" in sw:
        out["f1_mean_vs_R"] = [val(r, ["f1_mean"]) for r in sw["f1_R"]]
    for key, sk in (("R", "mle_R"), ("omega", "mle_w")):
        if sk not in sw:
            continue
        res = sw[sk]
        out[f"mle_vs_{key}"] = {c: [val(r, [c, "mle"]) for r in res] for c in KEYS}
        out[f"divergent_vs_{key}"] = {c: [val(r, [c, "exponential_divergence"]) for r in res] for c in KEYS}
    if "bif" in sw:
        out["bifurcation"] = {"frequency_hz": list(P.bif_freqs),
                              "spread": {ch: [None if isinstance(r, FailedPoint) else
                                              float(np.ptp(np.asarray(r[ch])[r["transient_periods"]:]))
                                              for r in sw["bif"]] for ch in CHANNELS}}
    # a failed point is a gap in its figure and a line with its reason here, never a number
    out["failed_points"] = [{"sweep": key, "index": r.index, "error": r.error,
                             "params": {k: v for k, v in r.params.items() if k not in ("model", "model_hash")}}
                            for key, res in sw.items() for r in res if isinstance(r, FailedPoint)]
    return out


class Sweeps(ReportSection):
    name = "sweeps"
    captions = (
        Caption("fig5_f1", 40, "Fig. 5", "First natural frequency along the trajectory",
                "f1 at frozen poses over one revolution (mean and range) against the radius R (left) and the speed ω "
                "(right). Look for: whether f1 falls with R as the paper reports; no dependence on ω, since frozen "
                "poses do not move.", "sweep:f1_R",
                generic_title="First natural frequency along the motion",
                generic_text="f1 at frozen poses over one revolution (mean and range) against the circle's radius R "
                "(left) and the speed ω (right). Look for: how much f1 moves with the pose; no dependence on ω, since "
                "frozen poses do not move."),
        Caption("fig12_bifurcation_", 90, "Fig. 12", "Bifurcation diagram ({b})",
                "Once-per-period samples of the wrist response after the transient against the excitation frequency. "
                "Look for: one point per frequency is period-1 motion; spreading points would be bifurcations or "
                "chaos.", "sweep:bifurcation",
                generic_text="Once-per-period samples of the output point's response after the transient against the "
                "excitation frequency (the motion's speed / 2π). Look for: one point per frequency is period-1 motion; "
                "spreading points would be bifurcations or chaos."),
        Caption("fig13_", 100, "Fig. 13", "Largest Lyapunov exponent against the radius",
                "Rosenstein slopes per channel against R (stars: exponential divergence found). Look for: whether any "
                "positive value comes with a star; without one it is not evidence of chaos.", "sweep:mle_R"),
        Caption("fig14_", 110, "Fig. 14", "Largest Lyapunov exponent against the speed",
                "As Fig. 13 against the trajectory's angular velocity ω.", "sweep:mle_w",
                generic_text="Rosenstein slopes per channel against the motion's speed ω (stars: exponential "
                "divergence found). Look for: whether any positive value comes with a star; without one it is not "
                "evidence of chaos."),
    )

    def applies(self, ctx):
        return ctx.plan.periodic and bool(names(ctx))

    def sweeps(self, ctx):
        sp = specs(ctx)
        items = []
        for k in dict.fromkeys([*ORDER, *(k for n in sp for k in sp[n])]):
            for n in sp:
                if k in sp[n]:
                    from ....analysis import run_sweep
                    _, func, params, folder = sp[n][k]
                    items.append(((n, k), (run_sweep, (func, params, folder), {"jobs": ctx.jobs, "progress": False})))
        return items

    def compute(self, ctx):
        from ....analysis import run_sweep
        sp = specs(ctx)
        sw = {}
        for name in names(ctx):     # not a backend whose response failed
            sw[name] = {}
            for key, (label, func, params, folder) in sp[name].items():
                ctx.wait((name, key))
                with ctx.timer(f"{name}: {label}") as t:
                    t.workers(folder)
                    sw[name][key] = run_sweep(func, params, folder, jobs=ctx.jobs, scheduler=ctx.scheduler,
                                              progress=True)
            ctx.S["backends"][name]["sweeps"] = summary(sw[name], ctx.plan)
        ctx.figs.update(figures(sw, ctx))


def figures(sw, ctx):
    """Figs. 5, 12, 13, 14: every backend on the preset's grids (those the motion has)."""
    from ....analysis import FailedPoint
    P, out, paper = ctx.plan, ctx.out, ctx.publication is not None
    Figure = figure_class()
    res = {}
    if not sw:
        return res

    def val(r, *path, default=None):
        if isinstance(r, FailedPoint):
            return default
        for p in path:
            r = r[p]
        return r

    traj = ctx.model.trajectory
    if any("f1_R" in s for s in sw.values()):
        fig = Figure(figsize=(10, 3.5), layout="constrained")
        ax = fig.subplots(1, 2)
        for name, s in sw.items():
            f = [val(r, "f1_mean") for r in s["f1_R"]]
            ax[0].plot(P.radii, f, "o-", label=name)
            ax[0].fill_between(P.radii, [val(r, "f1_min") for r in s["f1_R"]], [val(r, "f1_max") for r in s["f1_R"]],
                               alpha=0.2)
            f0 = f[int(np.argmin(np.abs(np.asarray(P.radii) - traj.radius)))]
            ax[1].plot(P.omegas, [f0] * len(P.omegas), "o-", label=f"{name} (frozen poses: independent of ω)")
        ax[0].set(xlabel="R [m]", ylabel="f1 [Hz] (mean over one revolution)",
                  title="Fig. 5a: f1 vs R (ω = 0.5π)" if paper else f"f1 vs R (ω = {traj.omega:.4g} rad/s)")
        ax[1].set(xlabel="ω [rad/s]", ylabel="f1 [Hz]",
                  title="Fig. 5b: f1 vs ω (R = 0.05 m)" if paper else f"f1 vs ω (R = {traj.radius:g} m)")
        ax[0].legend()
        ax[1].legend(fontsize=7)
        res["fig5"] = [save_figure(fig, out, "fig5_f1")]
    for key, attr, lab in (("mle_R", "radii", "R [m]"), ("mle_w", "omegas", "ω [rad/s]")):
        if not any(key in s for s in sw.values()):
            continue
        fig = Figure(figsize=(12, 3.5), layout="constrained")
        ax = fig.subplots(1, 4)
        for name, s in sw.items():
            xs = getattr(P, attr)
            for k, c in enumerate(KEYS):
                ys = [val(r, c, "mle") for r in s[key]]
                dv = [val(r, c, "exponential_divergence", default=False) for r in s[key]]
                ax[k].plot(xs, ys, "o-", label=f"{name} (Rosenstein slope)")
                ax[k].scatter([x for x, d in zip(xs, dv) if d], [y for y, d in zip(ys, dv) if d], marker="*", s=80,
                              color="C3", label="exponential divergence" if k == 0 else None)
                ax[k].axhline(0, color="k", lw=0.5)
                ax[k].set(xlabel=lab, ylabel="MLE [1/s]", title=c)
        ax[0].legend(fontsize=7)
        what = "MLE vs R" if key == "mle_R" else "MLE vs ω"
        fig.suptitle((f"Fig. {13 if key == 'mle_R' else 14}: " if paper else "") + what)
        res[key] = [save_figure(fig, out, f"fig{13 if key == 'mle_R' else 14}_{key}")]
    paths = []
    for name, s in sw.items():
        if "bif" not in s:
            continue
        fig = Figure(figsize=(12, 3.5), layout="constrained")
        ax = fig.subplots(1, 3)
        for k, ch in enumerate(CHANNELS):
            for f, r in zip(P.bif_freqs, s["bif"]):
                if isinstance(r, FailedPoint):
                    ax[k].axvline(f, color="C3", lw=0.5)
                    continue
                y = np.asarray(r[ch])[r["transient_periods"]:]
                ax[k].scatter(np.full(y.size, f), y, s=6, color="k")
            ax[k].set(xlabel="excitation frequency [Hz]", ylabel=f"{ch} once per period")
        fig.suptitle(f"{name}: bifurcation diagram{' (Fig. 12)' if paper else ''}: {P.bif_samples} periods per point "
                     f"after the first {P.t_transient:g} s (whole periods) dropped\none point per frequency = period-1 "
                     "motion")
        paths.append(save_figure(fig, out, f"fig12_bifurcation_{name}"))
    if paths:
        res["bif"] = paths
    return res


SECTION = Sweeps()
