"""The response along the model's own motion at its output point: one run per backend (a backend
whose run fails is reported as failed and the others go on), its RMS, peaks and spectral lines,
the checks against fe, and the figures (displacement, velocity, acceleration and spectrum per
channel, backends overlaid; phase portraits and Poincaré points)."""

from __future__ import annotations

import json
import time

import numpy as np

from ....analysis.indicators import CHANNELS
from ....errors import FlexchaosError, SimulationError
from ....results import save
from ...tolerances import check
from ..figures import figure_class, save as save_figure, say
from ..section import Caption, ReportSection

UNITS = {"x": "m", "y": "m", "rz": "rad"}


def response_summary(ds, t_transient):
    from ....analysis import amplitude_spectrum
    d = ds.sel(time=slice(t_transient, None))
    dt = float(ds.time[1] - ds.time[0])
    sp = amplitude_spectrum(ds["y"].values, dt)
    peaks = sp.peaks(3)
    dom = float(peaks[0][0]) if len(peaks) else float("nan")
    return {"rms": {v: float(np.sqrt(np.mean(ds[v].values ** 2))) for v in CHANNELS},
            "rms_after_transient": {v: float(np.sqrt(np.mean(d[v].values ** 2))) for v in CHANNELS},
            "std_after_transient": {v: float(np.std(d[v].values)) for v in CHANNELS},
            "dominant_hz": dom, "peaks": [[float(a) for a in p[:2]] for p in peaks],
            "wall_s": ds.attrs.get("wall_s")}


class Response(ReportSection):
    name = "response"
    captions = tuple(Caption(
        f"response_{v}", 60 + k, f"Fig. {6 + k}", title, text, "response",
        generic_title=f"Response of the output point: {v}",
        generic_text=f"Elastic {'rotation' if v == 'rz' else 'displacement'} of the output point in {v} relative to "
        "the rigid motion, its velocity and acceleration, and the amplitude spectrum of the displacement. Look for: "
        "the start transient decaying, then a response locked to the motion's period; spectral lines at its "
        "harmonics and near the first natural frequency.")
        for k, (v, title, text) in enumerate((
            ("x", "Wrist response in x",
             "Elastic displacement, velocity and acceleration of the wrist tip in x relative to the rigid motion, and "
             "the displacement's amplitude spectrum. Look for: the start transient decaying within seconds, then a "
             "periodic response locked to the trajectory's period; spectral lines at its harmonics and near f1."),
            ("y", "Wrist response in y",
             "As Fig. 6 for the plane's y (global Z). Look for: the gravity sag as the mean, varying with the pose."),
            ("rz", "Wrist response about z", "As Fig. 6 for the rotation about the plane normal.")))) + (Caption(
        "phase_", 70, "Figs. 9-10", "Phase portraits and Poincaré maps ({b})",
        "Phase portraits after the transient (top) and Poincaré points (bottom: velocity-zero crossings, and once per "
        "trajectory period in red). Look for: a closed curve and a few repeating once-per-period points (periodic "
        "motion) rather than a filled band and a cloud (chaos).", "response",
        generic_text="Phase portraits after the transient (top) and Poincaré points (bottom: velocity-zero crossings, "
        "and once per period of the motion in red where it is periodic). Look for: a closed curve and a few "
        "repeating once-per-period points (periodic motion) rather than a filled band and a cloud (chaos)."),)

    def applies(self, ctx):
        return ctx.plan.has_motion

    def compute(self, ctx):
        S, P = ctx.S, ctx.plan
        for name, sim in list(ctx.sims.items()):
            t0 = time.perf_counter()
            try:
                with ctx.timer(f"{name}: response ({P.t_end:g} s)"):
                    ds = sim.simulate(t_end=P.t_end, progress=True)
            except SimulationError as exc:     # diverged: this backend is reported as failed, the others go on
                say(f"{name}: the response run failed: {exc}")
                S["skipped"][name] = f"the response run failed: {exc}"
                del ctx.sims[name], S["backends"][name]
                S["checks"] = [c for c in S["checks"] if c["backend"] != name]
                continue
            ds.attrs["wall_s"] = time.perf_counter() - t0
            save(ds, ctx.out / f"{name}_response.nc")
            ctx.responses[name] = ds
            S["backends"][name]["wall_s"] += time.perf_counter() - t0
            S["backends"][name]["response"] = response_summary(ds, P.t_transient)
        if not ctx.sims:
            raise FlexchaosError("no backend produced a response: "
                                 + "; ".join(f"{k}: {v}" for k, v in S["skipped"].items()))
        if "fe" in ctx.responses:
            ref = S["backends"]["fe"]["response"]
            for name in ctx.responses:
                if name == "fe":
                    continue
                r = S["backends"][name]["response"]
                for v in ("x", "y"):
                    S["checks"].append(check(f"RMS of {ctx.point} {v} vs fe", name, r["rms"][v], ref["rms"][v],
                                             f"rms_vs_fe.{name}"))
                S["checks"].append(check("dominant response frequency vs fe", name, r["dominant_hz"], ref["dominant_hz"],
                                         f"dominant_frequency_vs_fe.{name}"))
        ctx.figs["response"] = response_figures(ctx)
        ctx.figs["phase"] = phase_figures(ctx)


def response_figures(ctx):
    from ....analysis import amplitude_spectrum
    Figure = figure_class()
    paths = []
    for v in CHANNELS:
        fig = Figure(figsize=(10, 7), layout="constrained")
        ax = fig.subplots(2, 2)
        for name, ds in ctx.responses.items():
            t = ds.time.values
            ax[0, 0].plot(t, ds[v].values, lw=0.7, label=name)
            ax[1, 0].plot(t, ds[f"v{v}"].values, lw=0.7, label=name)
            ax[1, 1].plot(t, ds[f"a{v}"].values, lw=0.7, label=name)
            sp = amplitude_spectrum(ds[v].values, float(t[1] - t[0]))
            ax[0, 1].semilogy(sp.frequency[1:], sp.amplitude[1:], lw=0.7, label=name)
        u = UNITS[v]
        ax[0, 0].set(xlabel="t [s]", ylabel=f"{v} [{u}]", title="elastic displacement")
        ax[0, 1].set(xlabel="f [Hz]", ylabel="amplitude", title="amplitude spectrum")
        ax[1, 0].set(xlabel="t [s]", ylabel=f"v{v} [{u}/s]", title="elastic velocity")
        ax[1, 1].set(xlabel="t [s]", ylabel=f"a{v} [{u}/s²]", title="elastic acceleration")
        ax[0, 0].legend()
        fig.suptitle(f"Wrist, {v} direction (Figs. 6-8)" if ctx.publication else
                     f"Output point ({next(iter(ctx.sims.values())).tool}), {v} direction")
        paths.append(save_figure(fig, ctx.out, f"response_{v}"))
    return paths


def phase_figures(ctx):
    from matplotlib.ticker import MaxNLocator

    from ....analysis import section_crossings, stroboscopic
    Figure = figure_class()
    P = ctx.plan
    paths = []
    for name, ds in ctx.responses.items():
        fig = Figure(figsize=(12, 6), layout="constrained")
        ax = fig.subplots(2, 4)
        d = ds.sel(time=slice(P.t_transient, None))
        t = d.time.values
        omega = json.loads(ds.attrs["settings"]).get("omega") if P.periodic else None
        comb = np.sqrt(d.x.values ** 2 + d.y.values ** 2)
        vcomb = np.gradient(comb, t)
        for k, (lab, x, v) in enumerate((("x", d.x.values, d.vx.values), ("y", d.y.values, d.vy.values),
                                         ("rz", d.rz.values, d.vrz.values), ("combined |(x, y)|", comb, vcomb))):
            ax[0, k].plot(x, v, lw=0.4)
            ax[0, k].set(xlabel=lab, ylabel=f"d/dt {lab}")
            ax[0, k].set_title(f"phase portrait\n{lab}", fontsize=10)
            st = stroboscopic(t, np.c_[x, v], omega=omega) if omega else None
            cr = section_crossings(t, v, 0.0, direction=-1, values=np.c_[x, v])
            if len(cr):
                ax[1, k].scatter(cr.values[:, 0], np.zeros(len(cr)) + 0, s=3, label="v = 0 crossings (x)")
            if st is not None and len(st):
                ax[1, k].scatter(st.values[:, 0], st.values[:, 1], s=12, color="C3", label="once per period T")
            ax[1, k].set(xlabel=lab, ylabel=f"d/dt {lab}")
            ax[1, k].set_title(f"Poincaré points\n{lab}", fontsize=10)
            for a in ax[:, k]:                                   # long tick labels must not run together
                a.xaxis.set_major_locator(MaxNLocator(4))
                a.ticklabel_format(style="sci", scilimits=(-2, 3), useMathText=True)
        ax[1, 0].legend(fontsize=7)
        fig.suptitle(f"{name}: phase portraits and Poincaré maps after {P.t_transient:g} s"
                     + (" (Figs. 9-10)" if ctx.publication else ""))
        paths.append(save_figure(fig, ctx.out, f"phase_{name}"))
    return paths


SECTION = Response()
