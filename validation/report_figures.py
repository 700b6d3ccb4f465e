"""The report's figures: each function draws from what the pipeline (:mod:`.report`) computed,
writes ``figures/<stem>.png`` (or ``.gif``) atomically and returns the paths; no verdict and no
simulation here (the animation's frames come from the backend's dynamical system through
:func:`.drawing.motion_frames`). Captions and the order on the page: :mod:`.page`."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np

from ..analysis.indicators import CHANNELS
from ..errors import FlexchaosError, SimulationError
from ..results import save as save_dataset


def say(msg):
    print(f"[report] {msg}", file=sys.stderr, flush=True)


def figure_class():
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    return Figure


def save(fig, out, name):
    import io
    p = out / "figures" / f"{name}.png"
    buf = io.BytesIO()
    fig.savefig(buf, dpi=100, format="png")
    write_kept(p, buf.getvalue())
    return p


def write_text(path: Path, text: str):
    """Write a text output atomically (temporary file + rename); a failure names the file."""
    write_kept(path, text.encode("utf-8"))


def write_kept(path: Path, data: bytes):
    """The report's one writer (figures, texts): atomic; a failure names the file and says that
    what was written so far is kept."""
    from ..results import write_bytes_atomic
    try:
        write_bytes_atomic(path, data)
    except FlexchaosError as exc:
        raise FlexchaosError(f"{exc} (results written so far are kept in {path.parent})") from None


def linkage(m, out):
    """figures/linkage.png: the model's linkage at the test pose and the trajectory's start."""
    from .drawing import linkage_figure
    return [save(linkage_figure(m), out, "linkage")]


def modes(m, modes_all, out, n=4):
    """figures/modes.png (the first n mode shapes, backends overlaid) and the MAC values between
    backends: {"a vs b": {"diagonal": [MAC of mode k with mode k], "matrix": n × n}}."""
    from .drawing import mode_mac, modes_figure
    have = {k: v for k, v in modes_all.items() if "ux" in v}
    if not have:
        return [], {}
    names = list(have)
    mac = {}
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            M = mode_mac(have[a], have[b], n)
            mac[f"{a} vs {b}"] = {"diagonal": [float(v) for v in np.diag(M)], "matrix": M.tolist()}
    return [save(modes_figure(m, have, n), out, "modes")], mac


def animation(m, sims, out):
    """figures/motion.gif: one revolution after one from rest, every backend side by side, from
    ``{name}_frames.nc`` (station positions along a short run of the backend's dynamical system),
    and what it shows (S["animation"]: magnification factor, frames, start time, frame step)."""
    from .drawing import animation_gif, motion_frames
    frames = {}
    for name, sim in sims.items():
        try:
            f = motion_frames(sim)
        except (NotImplementedError, SimulationError) as exc:
            say(f"{name}: no animation frames ({exc})")
            continue
        if f is not None:
            save_dataset(f, out / f"{name}_frames.nc")
            frames[name] = f
    if not frames:
        return [], {}
    data, factor = animation_gif(m, frames)
    p = out / "figures" / "motion.gif"
    write_kept(p, data)
    t = next(iter(frames.values())).time.values
    return [p], {"factor": factor, "frames": int(t.size), "t_start": float(t[0]),
                 "frame_step": round(float(t[1] - t[0]), 9) if t.size > 1 else 0.0, "backends": list(frames)}


def response(responses, out):
    from ..analysis import amplitude_spectrum
    Figure = figure_class()
    paths = []
    units = {"x": "m", "y": "m", "rz": "rad"}
    for v in CHANNELS:
        fig = Figure(figsize=(10, 7), layout="constrained")
        ax = fig.subplots(2, 2)
        for name, ds in responses.items():
            t = ds.time.values
            ax[0, 0].plot(t, ds[v].values, lw=0.7, label=name)
            ax[1, 0].plot(t, ds[f"v{v}"].values, lw=0.7, label=name)
            ax[1, 1].plot(t, ds[f"a{v}"].values, lw=0.7, label=name)
            sp = amplitude_spectrum(ds[v].values, float(t[1] - t[0]))
            ax[0, 1].semilogy(sp.frequency[1:], sp.amplitude[1:], lw=0.7, label=name)
        ax[0, 0].set(xlabel="t [s]", ylabel=f"{v} [{units[v]}]", title="elastic displacement")
        ax[0, 1].set(xlabel="f [Hz]", ylabel="amplitude", title="amplitude spectrum")
        ax[1, 0].set(xlabel="t [s]", ylabel=f"v{v} [{units[v]}/s]", title="elastic velocity")
        ax[1, 1].set(xlabel="t [s]", ylabel=f"a{v} [{units[v]}/s²]", title="elastic acceleration")
        ax[0, 0].legend()
        fig.suptitle(f"Wrist, {v} direction (Figs. 6-8)")
        paths.append(save(fig, out, f"response_{v}"))
    return paths


def phase(responses, P, out):
    from matplotlib.ticker import MaxNLocator

    from ..analysis import section_crossings, stroboscopic
    Figure = figure_class()
    paths = []
    for name, ds in responses.items():
        fig = Figure(figsize=(12, 6), layout="constrained")
        ax = fig.subplots(2, 4)
        d = ds.sel(time=slice(P.t_transient, None))
        t = d.time.values
        omega = json.loads(ds.attrs["settings"]).get("omega")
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
        fig.suptitle(f"{name}: phase portraits and Poincaré maps after {P.t_transient:g} s (Figs. 9-10)")
        paths.append(save(fig, out, f"phase_{name}"))
    return paths


def divergence(ros_all, out, paper_mle):
    from ..analysis.figures import divergence_plot
    Figure = figure_class()
    paths = []
    for name, ros in ros_all.items():
        if not ros:
            continue
        fig = Figure(figsize=(12, 3.5), layout="constrained")
        ax = fig.subplots(1, 4)
        for k, (key, r) in enumerate(ros.items()):
            divergence_plot(r, ax=ax[k], title=f"{key}: slope {r.mle:.3g} 1/s\n(paper {paper_mle[key]} 1/s)")
            ax[k].title.set_fontsize(10)
        fig.suptitle(f"{name}: Rosenstein divergence curves with the fit window (Fig. 11)")
        paths.append(save(fig, out, f"divergence_{name}"))
    return paths


def sweeps(sw, P, out):
    """Figs. 5, 12, 13, 14: every backend on the preset's grids."""
    from ..analysis import FailedPoint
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

    fig = Figure(figsize=(10, 3.5), layout="constrained")
    ax = fig.subplots(1, 2)
    for name, s in sw.items():
        f = [val(r, "f1_mean") for r in s["f1_R"]]
        ax[0].plot(P.radii, f, "o-", label=name)
        ax[0].fill_between(P.radii, [val(r, "f1_min") for r in s["f1_R"]], [val(r, "f1_max") for r in s["f1_R"]],
                           alpha=0.2)
        f005 = f[int(np.argmin(np.abs(np.asarray(P.radii) - 0.05)))]
        ax[1].plot(P.omegas, [f005] * len(P.omegas), "o-", label=f"{name} (frozen poses: independent of ω)")
    ax[0].set(xlabel="R [m]", ylabel="f1 [Hz] (mean over one revolution)", title="Fig. 5a: f1 vs R (ω = 0.5π)")
    ax[1].set(xlabel="ω [rad/s]", ylabel="f1 [Hz]", title="Fig. 5b: f1 vs ω (R = 0.05 m)")
    ax[0].legend()
    ax[1].legend(fontsize=7)
    res["fig5"] = [save(fig, out, "fig5_f1")]
    for key, attr, lab in (("mle_R", "radii", "R [m]"), ("mle_w", "omegas", "ω [rad/s]")):
        fig = Figure(figsize=(12, 3.5), layout="constrained")
        ax = fig.subplots(1, 4)
        for name, s in sw.items():
            xs = getattr(P, attr)
            for k, c in enumerate(("x", "y", "rz", "combined")):
                ys = [val(r, c, "mle") for r in s[key]]
                dv = [val(r, c, "exponential_divergence", default=False) for r in s[key]]
                ax[k].plot(xs, ys, "o-", label=f"{name} (Rosenstein slope)")
                ax[k].scatter([x for x, d in zip(xs, dv) if d], [y for y, d in zip(ys, dv) if d], marker="*", s=80,
                              color="C3", label="exponential divergence" if k == 0 else None)
                ax[k].axhline(0, color="k", lw=0.5)
                ax[k].set(xlabel=lab, ylabel="MLE [1/s]", title=c)
        ax[0].legend(fontsize=7)
        fig.suptitle("Fig. 13: MLE vs R" if key == "mle_R" else "Fig. 14: MLE vs ω")
        res[key] = [save(fig, out, f"fig{13 if key == 'mle_R' else 14}_{key}")]
    paths = []
    for name, s in sw.items():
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
        fig.suptitle(f"{name}: bifurcation diagram (Fig. 12): {P.bif_samples} periods per point after the first "
                     f"{P.t_transient:g} s (whole periods) dropped\none point per frequency = period-1 motion")
        paths.append(save(fig, out, f"fig12_bifurcation_{name}"))
    res["bif"] = paths
    return res
