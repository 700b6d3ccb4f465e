"""The exponents on every backend's response: Rosenstein per channel set with its divergence
verdict, the 0-1 test (on the main run, and once per period of a periodic motion), a surrogate
test, Benettin's model-based exponent from two nearby trajectories of the backend's own
dynamical system, and for fe on a smooth periodic model the check against the modal decay rate."""

from __future__ import annotations

import numpy as np

import math

from ....analysis._util import AnalysisInputError
from ....analysis.indicators import CHANNELS, rosenstein_sets, zero_one_channels
from ....errors import SimulationError
from ....models.motion import motion_period
from ...tolerances import TOLERANCES, check
from .. import tasks
from ..figures import figure_class, save as save_figure
from ..section import Caption, ReportSection


def _f(x):
    return None if x is None or not np.isfinite(x) else float(x)


# relative size of the nearest-neighbour distance (to the embedded attractor's size) below which
# a series is a repetition, not an orbit with neighbours: see rosenstein_floor in the tolerance table
FLOOR = TOLERANCES["rosenstein_floor"].value


def estimable(r, series) -> dict:
    """Whether a Rosenstein estimate has neighbours at all: the mean initial log distance y(0)
    against the embedded attractor's size. A periodic response sampled over many periods finds
    its neighbour one period later at the integrator's repetition error: then the curve follows
    what is left of the transient, not a divergence, and the estimate is "not estimable (the
    series repeats to 1e-k)"."""
    x = np.asarray(series, float)
    if x.ndim == 2:                          # the estimator standardises several channels
        size = math.sqrt(r.embedding_dimension * x.shape[1])
    else:
        size = math.sqrt(r.embedding_dimension) * float(np.std(x))
    y0 = float(r.divergence[0]) if len(r.divergence) else float("nan")
    rel = math.exp(y0) / size if np.isfinite(y0) and size > 0 else float("nan")
    ok = bool(np.isfinite(rel) and rel > FLOOR)
    out = {"estimable": ok, "neighbour_distance_rel": _f(rel), "ln_d0": _f(y0)}
    if not ok and np.isfinite(rel):
        out["why"] = f"not estimable (the series repeats to 1e-{int(math.floor(-math.log10(rel)))})"
    return out


def channel_series(ds, key):
    """The series Rosenstein embeds for ``key``: one channel, or all three for "combined"."""
    return np.c_[tuple(ds[c].values for c in CHANNELS)] if key == "combined" else ds[key].values


#: samples per period of the model's motion that Rosenstein sees at most: the neighbour search costs
#: about N x (samples per mean period), so an oversampled record (a contact step of 1e-6 s on a
#: 12-ms revolution: 12 000 samples per period) is strided to this; the paper's robot (400 per
#: period) is not
SAMPLES_PER_PERIOD = 1000


#: samples a strided record keeps at least (the 0-1 test needs 100, Rosenstein's verdict some
#: thousands): a short record is strided less
MIN_SAMPLES = 2000


def record_stride(model, n_samples: int | None = None) -> int:
    """The stride that leaves at most SAMPLES_PER_PERIOD samples per period of the model's motion,
    and at least MIN_SAMPLES of a record of ``n_samples``."""
    traj = model.trajectory
    if traj is None:
        return 1
    period = motion_period(model) or float(traj.t_end)
    k = max(1, int(math.ceil(period / (SAMPLES_PER_PERIOD * model.solver.dt) - 1e-9)))
    if n_samples is not None:
        k = max(1, min(k, n_samples // MIN_SAMPLES))
    return k


def zero_one_summary(z) -> dict:
    return {"K": _f(z.K), "verdict": z.verdict, "n_used": int(z.n_used), "sampling": z.sampling,
            "notes": list(z.notes)}


def ros_summary(r):
    return {k: _f(v) if isinstance(v, float) else v for k, v in
            {"mle": r.mle, "exponential_divergence": bool(r.exponential_divergence), "divergence_rise": r.divergence_rise,
             "r2": r.r2, "fit_range": list(r.fit_range), "delay": r.delay, "embedding_dimension": r.embedding_dimension,
             "mean_period": r.mean_period, "n_points": r.n_points}.items()}


#: the cost bound of one record, in steps x degrees of freedom of fe's model (a deterministic proxy
#: of its CPU time: fe takes 1e-6 to 5e-6 s per step and degree of freedom, contacts included). A
#: sweep point: the paper's robot's longest (paper-dense: 41 periods of 20 000 steps x 43 dof, 3.5e7)
#: is within it.
STEP_BUDGET = 4e7
#: the once-per-period 0-1 record: the robot's 1000 periods (1.7e7), the clearance slider-crank's
#: 1000 revolutions (2.4e7) and the crank-rocker's (4.5e7) are within it; a flexible crank-rocker with
#: a clearance pin at 1e-5 s (66 700 steps per period x 36 dof) gets 20 periods instead of 1000
ZERO_ONE_STEP_BUDGET = 5e7


def model_dof(model) -> int:
    """fe's degrees of freedom of ``model`` (the cost proxy's unit)."""
    from ....backends import create
    return max(1, int(getattr(create("fe", model), "n_dof", 1)))


def zero_one_periods(model, P, dof: int | None = None) -> int:
    """The periods the once-per-period 0-1 record takes: the preset's, within ZERO_ONE_STEP_BUDGET."""
    dof = model_dof(model) if dof is None else dof
    steps = motion_period(model) / model.solver.dt
    budget = ZERO_ONE_STEP_BUDGET / dof
    return int(max(1, min(P.zero_one_periods, (budget - P.t_transient / model.solver.dt) // steps - 1)))


def zero_one_stroboscopic(sim, P) -> dict:
    """The 0-1 test on the output point's response sampled once per period T = 2 pi / omega over
    ``P.zero_one_periods`` periods after the transient (the stroboscopic map of the forced system)."""
    from ....analysis._util import AnalysisInputError
    from ....analysis.phase import stroboscopic
    from ....analysis.zero_one import zero_one_test
    period = motion_period(sim.model)
    omega = 2 * np.pi / period
    n_periods = zero_one_periods(sim.model, P, getattr(sim, "n_dof", None))
    t_end = P.t_transient + (n_periods + 1) * period
    ds = sim.simulate(t_end=t_end, progress=True)
    st = stroboscopic(ds["time"].values, np.column_stack([ds[c].values for c in CHANNELS]), omega=omega,
                      t_transient=P.t_transient)
    how = f"once per trajectory period T = {period:.4g} s after {P.t_transient:g} s, {st.values.shape[0]} periods"
    if n_periods < P.zero_one_periods:
        how += (f" (of the preset's {P.zero_one_periods}: the record is capped at {ZERO_ONE_STEP_BUDGET:g} steps x "
                f"degrees of freedom at the model's dt = {sim.model.solver.dt:g} s)")
    out = {}
    for k, c in enumerate(CHANNELS):
        try:
            out[c] = {**zero_one_summary(zero_one_test(st.values[:, k], subsample=1, seed=0)), "sampling": how}
        except AnalysisInputError as exc:     # fewer samples than the test takes at all
            out[c] = {"K": None, "verdict": "too short", "n_used": int(st.values.shape[0]), "sampling": how,
                      "notes": [str(exc)]}
    return out


#: the motion's ω against the first natural frequency ω1 below which the frozen structure's modal
#: decay rate is the moving structure's (the check against it): on the paper's robot ω/ω1 = 0.037 and
#: fe's Floquet exponent is within 0.4 % of -ζ1ω1; on the crank-rocker (ω/ω1 = 0.098) 13 % off it,
#: where only the Floquet exponent is the reference
QUASI_STATIC = 0.05


def quasi_static(ctx) -> bool:
    f1 = ctx.S["backends"].get("fe", {}).get("f1_test_pose_hz")
    w = abs(getattr(ctx.model.trajectory, "omega", 0.0) or 0.0)
    return bool(f1) and w < QUASI_STATIC * 2 * math.pi * f1


class Exponents(ReportSection):
    name = "exponents"
    captions = (Caption(
        "divergence_", 81, "Fig. 11", "Rosenstein divergence curves ({b})",
        "Mean log distance of initially nearest neighbours against time, after the transient, with the fitted line and "
        "window. Look for: a straight rise of at least one e-fold (exponential divergence); a flat or saturating curve "
        "makes the slope meaningless.", "response"),)

    def applies(self, ctx):
        return ctx.plan.has_motion

    def compute(self, ctx):
        from ....analysis import benettin_lle, surrogate_test
        S, P = ctx.S, ctx.plan
        # per backend, the Rosenstein curves already computed on its response: the paper-style estimates
        # and the sensitivity rows that embed the same series the same way reuse them (the same numbers)
        ctx.ros_cache.update({name: {} for name in ctx.responses})
        for name, ds in ctx.responses.items():
            with ctx.timer(f"{name}: Rosenstein, 0-1 test, surrogates"):
                d = ds.sel(time=slice(P.t_transient, None))
                B = S["backends"][name]
                stride = record_stride(ctx.model, d.time.size)
                if stride > 1:
                    d = d.isel(time=slice(None, None, stride))
                    B["indicator_stride"] = {"stride": stride, "dt": float(d.time[1] - d.time[0]), "why": (
                        f"at most {SAMPLES_PER_PERIOD} samples per period of the motion for the series indicators")}
                # an input the estimator refuses (e.g. too short) is said, not hidden
                ros, errors = rosenstein_sets(d, keep_errors=True, cache=ctx.ros_cache[name])
                if errors:
                    B["rosenstein_errors"] = errors
                ctx.ros_all[name] = ros
                B["mle_rosenstein"] = {k: _f(ros[k].mle) if k in ros else None for k in (*CHANNELS, "combined")}
                B["rosenstein"] = {k: ros_summary(r) for k, r in ros.items()}
                # whether each estimate has neighbours at all (a periodic record repeats to the integrator's error)
                B["estimable_detail"] = {k: estimable(r, channel_series(d, k)) for k, r in ros.items()}
                B["estimable"] = {k: v["estimable"] for k, v in B["estimable_detail"].items()}
                try:
                    main_run = {c: zero_one_summary(z) for c, z in zero_one_channels(d, seed=0).items()}
                except AnalysisInputError as exc:      # fewer samples than the test takes at all: said, not hidden
                    main_run = {c: {"K": None, "verdict": "too short", "n_used": int(d.time.size),
                                    "sampling": "main run", "notes": [str(exc)]} for c in CHANNELS}
                B["zero_one"] = {"main_run": main_run}
                B["zero_one_K"] = {c: B["zero_one"]["main_run"][c]["K"] for c in CHANNELS}
                try:
                    sur = surrogate_test(d, channel="x", null="iaaft", n_surrogates=P.n_surrogates, seed=0)
                    B["surrogate_x"] = {"p_value": sur.p_value, "rejected": bool(sur.rejected), "rank": int(sur.rank),
                                        "n_surrogates": sur.n_surrogates, "null": sur.null}
                except AnalysisInputError as exc:
                    B["surrogate_x_error"] = str(exc)
        paper = ctx.publication.rosenstein_mle if ctx.publication else {}
        ctx.figs["divergence"] = divergence_figures(ctx.ros_all, ctx.out, paper)
        for name, sim in ctx.sims.items():
            if name not in P.zero_one_backends or P.zero_one_periods < 1:
                continue
            n01 = zero_one_periods(ctx.model, P, getattr(sim, "n_dof", None))
            with ctx.timer(f"{name}: 0-1 test once per period ({n01} periods)"):
                B = S["backends"][name]
                try:
                    strobe = zero_one_stroboscopic(sim, P)
                except SimulationError as exc:
                    B["zero_one"]["once_per_period"] = {"error": str(exc)}
                    continue
                B["zero_one"]["once_per_period"] = strobe
                B["zero_one_K"] = {c: strobe[c]["K"] for c in CHANNELS}
        for name, sim in ctx.sims.items():
            with ctx.timer(f"{name}: model-based exponent (Benettin)"):
                b = P.benettin_for(name)
                try:
                    system = sim.dynamical_system(t_end=b["t_transient"] + b["t_total"] + 1.0, dt=b["dt"])
                    res = benettin_lle(system, renorm_interval=b["renorm_interval"], t_total=b["t_total"],
                                       t_transient=b["t_transient"], t_align=b["t_total"] / 2, seed=0)
                    S["backends"][name]["mle_model"] = res.exponent
                    S["backends"][name]["benettin"] = {"exponent": res.exponent, "running_final": float(res.running[-1]),
                                                       "stderr": res.stderr, "t_align": res.t_align,
                                                       **{k: v for k, v in b.items()}}
                except (NotImplementedError, SimulationError) as exc:
                    S["backends"][name]["mle_model"] = None
                    S["backends"][name]["benettin"] = {"error": str(exc)}
        # a smooth model linear in its elastic coordinates (fe without clearance joints) on a slow periodic
        # motion: nearby trajectories converge at the frozen structure's least-damped modal rate
        if "fe" in ctx.sims and P.periodic and not ctx.clearance and S["backends"]["fe"].get("mle_model") is not None \
                and quasi_static(ctx):
            decay = tasks.modal_decay_rate(ctx.sims["fe"])
            S["backends"]["fe"]["modal_decay_rate"] = decay
            S["checks"].append(check("model-based exponent vs −ζ1ω1 of the frozen structure", "fe",
                                     S["backends"]["fe"]["mle_model"], decay, "model_lle_vs_modal_decay.fe"))


def divergence_figures(ros_all, out, paper_mle):
    from ....analysis.figures import divergence_plot
    Figure = figure_class()
    paths = []
    for name, ros in ros_all.items():
        if not ros:
            continue
        fig = Figure(figsize=(12, 3.5), layout="constrained")
        ax = fig.subplots(1, 4)
        for k, (key, r) in enumerate(ros.items()):
            title = f"{key}: slope {r.mle:.3g} 1/s" + (f"\n(paper {paper_mle[key]} 1/s)" if key in paper_mle else "")
            divergence_plot(r, ax=ax[k], title=title)
            ax[k].title.set_fontsize(10)
        fig.suptitle(f"{name}: Rosenstein divergence curves with the fit window"
                     + (" (Fig. 11)" if paper_mle else ""))
        paths.append(save_figure(fig, out, f"divergence_{name}"))
    return paths


SECTION = Exponents()
