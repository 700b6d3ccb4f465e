"""Fig. 5 over a fixed time window: a candidate for the paper's trend (issue 12, part 4).

The paper averages f1 "in the entire motion cycle" but prints neither its window nor how f1 was
obtained along the motion. Two ways a fixed window that does not hold whole revolutions makes f1
move with R and ω, computed here against the mean over whole revolutions (fe):

* **window mean**: the frozen-pose f1(φ) along the circle (``tasks.f1_along_trajectory``, a
  trigonometric interpolant through its poses), averaged over the fixed window t in [0, T_w]
  (φ = ωt) instead of over whole revolutions. At ω T_w / 2π whole revolutions both agree.
* **FFT peak**: the peak near f1 of the plain FFT (no taper) of the wrist's elastic response
  over [0, T_w], transient kept, at the model's dt, refined by a parabola through the three bins
  around the largest (log magnitude). Forcing harmonics at k·ω/2π leak into the band when T_w
  holds no whole number of revolutions, and their size grows with R and ω.

T_w is the model's run length (``trajectory.t_end``, 40 s: ten revolutions at the paper's ω).
The report's section (:data:`SECTION`) applies to a model that reproduces a publication and moves
along a circle."""

from __future__ import annotations

import math

import numpy as np

from .. import tasks
from ..document import Heading, Para, Table
from ..figures import figure_class, save as save_figure
from ..section import Caption, ReportSection

CHANNEL = "y"            # the wrist's largest elastic response (transverse to the forearm)
BAND_HZ = 1.0            # the peak is searched within f1 ± this


def window_mean(f1_phases, omega: float, t_window: float) -> float:
    """Mean over t in [0, t_window] of f1(ωt), f1 given at phases 2πk/n (k = 0..n−1) and
    interpolated trigonometrically (exact for the interpolant)."""
    f = np.asarray(f1_phases, float)
    n = f.size
    c = np.fft.fft(f) / n
    k = np.fft.fftfreq(n, 1.0 / n)
    if n % 2 == 0:                       # split the Nyquist term symmetrically (real interpolant)
        c[n // 2] *= 0.5
        c = np.r_[c, c[n // 2]]
        k = np.r_[k, -k[n // 2]]
    P = omega * t_window
    out = c[0].real
    nz = k != 0
    out += float(np.real(np.sum(c[nz] * (np.exp(1j * k[nz] * P) - 1.0) / (1j * k[nz] * P))))
    return float(out)


def fft_peak(signal, dt: float, f_guess: float, band: float = BAND_HZ) -> float:
    """Frequency of the largest |FFT| bin within f_guess ± band, refined by a parabola through the
    log magnitudes of it and its two neighbours (plain FFT of the mean-removed record)."""
    x = np.asarray(signal, float)
    x = x - x.mean()
    spec = np.abs(np.fft.rfft(x))
    freq = np.fft.rfftfreq(x.size, dt)
    idx = np.flatnonzero(np.abs(freq - f_guess) <= band)
    i = int(idx[np.argmax(spec[idx])])
    if 0 < i < spec.size - 1:
        a, b, c = np.log(spec[i - 1:i + 2] + 1e-300)
        den = a - 2 * b + c
        shift = 0.5 * (a - c) / den if den < 0 else 0.0
    else:
        shift = 0.0
    return float(freq[i] + shift * (freq[1] - freq[0]))


SCAN_REVOLUTIONS = np.round(np.arange(0.5, 10.0001, 0.05), 2)    # window lengths scanned, in revolutions


def window_scan(radii, f1_phases, revolutions=SCAN_REVOLUTIONS) -> dict:
    """Fig. 5a from windows of ``revolutions`` revolutions starting at the circle's start: per
    window the least-squares slope of the window mean against R; the steepest fall (its window
    and means) and how many windows fall."""
    R = np.asarray(radii, float)
    slopes, means = [], []
    for n in revolutions:
        m = [window_mean(f, 1.0, 2 * math.pi * float(n)) for f in f1_phases]
        means.append(m)
        slopes.append(float(np.polyfit(R, m, 1)[0]) if R.size > 1 else 0.0)
    k = int(np.argmin(slopes))
    return {"revolutions": [float(n) for n in revolutions], "slope_hz_per_m": slopes,
            "n_falling": int(sum(sl < 0 for sl in slopes)), "steepest": {
                "revolutions": float(revolutions[k]), "slope_hz_per_m": slopes[k], "window_mean": means[k]}}


def _fmt_ranges(sc) -> str:
    """The falling windows as ranges of revolutions, '0.5-0.8, 1.4-1.6'."""
    rev = [n for n, sl in zip(sc["revolutions"], sc["slope_hz_per_m"]) if sl < 0]
    if not rev:
        return "—"
    step = sc["revolutions"][1] - sc["revolutions"][0] if len(sc["revolutions"]) > 1 else 1.0
    parts, start, prev = [], rev[0], rev[0]
    for n in rev[1:]:
        if n - prev > 1.5 * step:
            parts.append((start, prev))
            start = n
        prev = n
    parts.append((start, prev))
    return ", ".join(f"{a:g}" if a == b else f"{a:g}–{b:g}" for a, b in parts)


def fig5_window(S, sim, radii, omegas, n_poses: int) -> dict:
    """S["fig5_window"]: per R (at the model's ω) and per ω (at the model's R) the whole-revolution
    mean, the fixed-window mean and the fixed-window FFT peak of fe."""
    traj = sim.model.trajectory
    Tw = float(traj.t_end)
    R0, w0 = float(traj.radius), float(traj.omega)

    def phases(R):
        return tasks.f1_on_circle(sim, float(R), n_poses)

    def peak(R, w, f_guess):
        ds = sim.simulate(radius=float(R), omega=float(w), t_end=Tw)
        return fft_peak(ds[CHANNEL].values, float(ds.time.values[1] - ds.time.values[0]), f_guess)

    out = {"t_window": Tw, "channel": CHANNEL, "n_poses": int(n_poses), "radius_default": R0, "omega_default": w0,
           "radii": [float(r) for r in radii], "omegas": [float(w) for w in omegas],
           "bin_hz": 1.0 / Tw}
    vr = {"whole_revolutions": [], "window_mean": [], "fft_peak": [], "revolutions": w0 * Tw / (2 * math.pi),
          "f1_phases": []}
    for R in radii:
        f = phases(R)
        vr["f1_phases"].append([float(x) for x in f])
        vr["whole_revolutions"].append(float(np.mean(f)))
        vr["window_mean"].append(window_mean(f, w0, Tw))
        vr["fft_peak"].append(peak(R, w0, float(np.mean(f))))
    vr["window_scan"] = window_scan(radii, vr["f1_phases"])
    f = phases(R0)
    vw = {"whole_revolutions": [float(np.mean(f))] * len(omegas), "window_mean": [], "fft_peak": [],
          "revolutions": [float(w) * Tw / (2 * math.pi) for w in omegas]}
    for w in omegas:
        vw["window_mean"].append(window_mean(f, float(w), Tw))
        vw["fft_peak"].append(peak(R0, w, float(np.mean(f))))
    out["vs_R"], out["vs_omega"] = vr, vw
    S["fig5_window"] = out
    return out


def _span(v):
    v = np.asarray(v, float)
    return float(v.max() - v.min())


def shape(x, v, unit="Hz", xname="R", xunit="m") -> str:
    """'rises from a to b', 'falls ...', or 'rises from a to its largest b at R = r, then falls to c'."""
    v, x = np.asarray(v, float), np.asarray(x, float)
    if _span(v) < 1e-5:
        return f"stays at {v[0]:.4f} {unit}"
    d = np.diff(v)
    if (d >= 0).all() or (d <= 0).all():
        return f"{'rises' if v[-1] > v[0] else 'falls'} from {v[0]:.4f} to {v[-1]:.4f} {unit}"
    i, j = int(np.argmax(v)), int(np.argmin(v))
    if 0 < i < v.size - 1:
        return (f"rises from {v[0]:.4f} to its largest {v[i]:.4f} {unit} at {xname} = {x[i]:g} {xunit}, "
                f"then falls to {v[-1]:.4f} {unit}")
    if 0 < j < v.size - 1:
        return (f"falls from {v[0]:.4f} to its smallest {v[j]:.4f} {unit} at {xname} = {x[j]:g} {xunit}, "
                f"then rises to {v[-1]:.4f} {unit}")
    return f"moves between {v.min():.4f} and {v.max():.4f} {unit}, {v[0]:.4f} → {v[-1]:.4f} {unit}"


def blocks(S) -> list:
    """The comparison as page blocks (empty without it)."""
    F = S.get("fig5_window")
    if not F:
        return []
    a, b = F["vs_R"], F["vs_omega"]
    fixed = [f"{w:g}" for w, n in zip(F["omegas"], b["revolutions"]) if abs(n - round(n)) > 1e-3]
    out = [Heading("Fig. 5 over a fixed time window (fe)"),
           Para(f"f1 over the fixed window t in [0, {F['t_window']:g}] s (the model's run), against the mean over "
                    f"whole revolutions. The window holds {a['revolutions']:.4g} revolutions at the paper's ω and no whole number "
                f"at ω = {', '.join(fixed) or '—'} rad/s. FFT peak: the plain FFT of the wrist's elastic {F['channel']} "
                f"(transient kept, bins {F['bin_hz']:.3g} Hz), refined by a parabola.")]
    keys = (("whole_revolutions", "whole revolutions [Hz]"), ("window_mean", "window mean [Hz]"),
            ("fft_peak", "FFT peak [Hz]"))
    out.append(Table(["f1 reading"] + [f"R = {r:g} m" for r in F["radii"]],
                     [[lab] + [f"{x:.4f}" for x in a[k]] for k, lab in keys]))
    out.append(Table(["f1 reading"] + [f"ω = {w:g} rad/s" for w in F["omegas"]],
                     [[lab] + [f"{x:.4f}" for x in b[k]] for k, lab in keys]))
    out.append(Para(reading(F, S.get("assumptions"))))
    return out


def reading(F, assumptions=None) -> str:
    """The disagreement with the paper and its likely cause, from the numbers."""
    a, b = F["vs_R"], F["vs_omega"]
    R, W = F["radii"], F["omegas"]
    same = np.allclose(a["window_mean"], a["whole_revolutions"], rtol=0, atol=1e-6)
    h = F["omega_default"] / (2 * math.pi)
    near = [round(p / h) * h for p in a["fft_peak"]]
    off = max(abs(p - q) for p, q in zip(a["fft_peak"], near))
    f1 = np.asarray(a["whole_revolutions"], float)
    dist_f1 = float(np.max(np.abs(np.asarray(a["fft_peak"]) - f1)))
    k = int(np.argmin(b["window_mean"]))
    txt = [f"Against R the whole-revolution mean {shape(R, a['whole_revolutions'])}"
           + ("; the window mean is the same (whole revolutions at the paper's ω)" if same else
              f"; the window mean {shape(R, a['window_mean'])}") + "; the FFT peak "
           + (f"does not measure f1: it sits within {off:.3f} Hz of the forcing harmonics k·ω/2π "
              f"({', '.join(f'{x:.2f}' for x in sorted(set(near)))} Hz) and up to {dist_f1:.3f} Hz from f1"
              if off < dist_f1 else shape(R, a["fft_peak"])) + "."]
    txt.append(f"Against ω the window mean {shape(W, b['window_mean'], xname='ω', xunit='rad/s')} (its smallest at "
               f"ω = {W[k]:g} rad/s, where the window holds {b['revolutions'][k]:.3g} revolutions) and the FFT peak "
               f"{shape(W, b['fft_peak'], xname='ω', xunit='rad/s')}.")
    sc = a.get("window_scan")
    if sc:
        st = sc["steepest"]
        n = len(sc["revolutions"])
        txt.append(f"At the paper's ω a window that holds no whole number of revolutions "
                   + (f"can make f1 fall with R: {sc['n_falling']} of {n} windows of {sc['revolutions'][0]:g} to "
                      f"{sc['revolutions'][-1]:g} revolutions from the circle's start give a falling least-squares "
                      f"trend (all of {_fmt_ranges(sc)} revolutions), the steepest at {st['revolutions']:g} "
                      f"revolutions ({shape(R, st['window_mean'])})"
                      if sc["n_falling"] else
                      f"does not make f1 fall with R either (none of {n} windows of {sc['revolutions'][0]:g} to "
                      f"{sc['revolutions'][-1]:g} revolutions; the steepest trend {st['slope_hz_per_m']:.3g} Hz/m at "
                      f"{st['revolutions']:g} revolutions)") + ".")
    falls_R = a["whole_revolutions"][-1] < a["whole_revolutions"][0]
    win_falls_w = b["window_mean"][-1] < b["window_mean"][0]
    pk_falls_w = b["fft_peak"][-1] < b["fft_peak"][0]
    txt.append("The paper's f1 falls with R and, fluctuating slightly, with ω. "
               + ("A fixed window reproduces a fall with ω" if (win_falls_w or pk_falls_w) else
                  "Neither fixed-window reading falls with ω")
               + f" (the window mean moves by {_span(b['window_mean']):.4f} Hz, the FFT peak by "
               f"{_span(b['fft_peak']):.3f} Hz)"
               + (", and against R the model's own 40 s window changes nothing at the paper's ω." if same else "."))
    var = (assumptions or {}).get("f1_vs_R")
    if var:
        peaks = {int(np.argmax(d["f1_mean"])) for d in var["rows"]}
        ends = {bool(d["f1_mean"][-1] > d["f1_mean"][0]) for d in var["rows"]}
        keeps = len(peaks) == 1 and len(ends) == 1
        txt.append("The whole-revolution trend against R " + ("keeps its shape" if keeps else "changes its shape")
                   + " when the compliance or the mass moves (assumptions table): "
                   + "; ".join(f"{d['label']}: {shape(var['radii'], d['f1_mean'])}" for d in var["rows"]) + ".")
    if sc and sc["n_falling"]:
        whole_rise = [np.polyfit(R, a["whole_revolutions"], 1)[0] > 0] + (
            [np.polyfit(var["radii"], d["f1_mean"], 1)[0] > 0 for d in var["rows"]] if var else [])
        txt.append("A window that cuts the circle short is therefore a candidate cause of the paper's fall with R"
                   + (" (whole revolutions do not give it" + (", in any variant" if var else "") + ")"
                      if all(whole_rise) else "") + "; against ω the windowed mean moves by "
                   f"{_span(b['window_mean']):.4f} Hz only and does not fall, so the paper's fall with ω is not explained "
                   "by the averaging.")
    elif var:
        txt.append("The likely cause of the disagreement is what sets f1's pose dependence and is not printed: "
                   "the linkage layout (docs/linkage.md's reconstruction) and the sections.")
    else:
        txt.append("The likely cause of the disagreement is what sets f1's pose dependence and is not printed: the "
                   "linkage layout (docs/linkage.md's reconstruction), the sections, the mass distribution.")
    return " ".join(txt)


def figure(S, out):
    F = S.get("fig5_window")
    if not F:
        return []
    fig = figure_class()(figsize=(11, 3.8), layout="constrained")
    ax = fig.subplots(1, 2)
    for a, (key, x, lab) in zip(ax, (("vs_R", F["radii"], "R [m]"), ("vs_omega", F["omegas"], "ω [rad/s]"))):
        d = F[key]
        a.plot(x, d["whole_revolutions"], "o-", label="frozen poses, mean over whole revolutions")
        a.plot(x, d["window_mean"], "s--", label=f"frozen poses, mean over t in [0, {F['t_window']:g}] s")
        a.plot(x, d["fft_peak"], "^:", label=f"FFT peak of wrist {F['channel']} over [0, {F['t_window']:g}] s")
        st = d.get("window_scan", {}).get("steepest") if key == "vs_R" else None
        if st:
            a.plot(x, st["window_mean"], "d-.", label=f"frozen poses, mean over the first {st['revolutions']:g} "
                                                      "revolutions (the steepest fall)")
        a.set_xlabel(lab)
        a.set_ylabel("f1 [Hz]")
    ax[0].set_title("Fig. 5a: whole revolutions vs a fixed window")
    ax[1].set_title("Fig. 5b: whole revolutions vs a fixed window")
    ax[0].legend(fontsize=7)
    return [save_figure(fig, out, "fig5_window_fe")]


class Fig5Window(ReportSection):
    name = "fig5_window"
    captions = (Caption(
        "fig5_window_", 42, "Fig. 5 (computed, fixed window)", "f1 from whole revolutions against a fixed window ({b})",
        "f1 against R (left) and ω (right): the frozen-pose mean over whole revolutions, over the fixed window of the "
        "model's run (40 s from the circle's start), the FFT peak near f1 of the wrist response over that window, and "
        "(left) the window of a fraction of revolutions that makes f1 fall fastest with R. Look for: which reading, "
        "if any, falls with R and ω as the paper's f1 does.", "summary"),)

    def applies(self, ctx):
        return ctx.publication is not None and ctx.circle and "fe" in ctx.sims

    def compute(self, ctx):
        P = ctx.plan
        with ctx.timer("fe: Fig. 5 over a fixed window"):
            fig5_window(ctx.S, ctx.sims["fe"], P.radii, P.omegas, P.n_poses)
        ctx.figs["fig5_window"] = figure(ctx.S, ctx.out)

    def blocks(self, S):
        return blocks(S)


SECTION = Fig5Window()

