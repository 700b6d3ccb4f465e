"""fe's stability map: the largest Floquet exponent over the parameters of the model's own motion
(radius and speed of a circle; the speed of a motor turning at constant speed), parametric-
instability tongues, and the damping at which the first tongue closes.

With the rigid motion prescribed, the fe model (Eq. 23) is linear with T-periodic coefficients,
so its exponent at (R, ω) is exact (:func:`flexchaos.backends.fe.floquet.largest_exponent`) and
a positive one marks a parametric-instability tongue. The map runs one task per radius through
:func:`flexchaos.analysis.run_sweep` (resumable, ``jobs`` processes)."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from ..document import Heading, Para
from ..figures import figure_class, save as save_figure
from ..section import Caption, ReportSection


def map_grid(n_radii: int, n_omegas: int, r_range=(0.01, 0.1), w_range=(0.1, 60.0)):
    """R linear over ``r_range`` [m], ω logarithmic over ``w_range`` [rad/s]."""
    return (np.linspace(*r_range, n_radii),
            np.geomspace(*w_range, n_omegas))


def stability_map(model, radii, omegas, out_dir, *, jobs: int = 1, scheduler=None, progress=False,
                  damping_scale: float = 1.0) -> dict:
    """{"radii", "omegas", "largest_exponent" (R × ω), "tongues" (cells with exponent > 0),
    "max_exponent", "argmax"}."""
    from ....analysis import run_sweep
    from ....models import load_model
    from .. import tasks
    m = load_model(model)
    ref = str(model) if isinstance(model, (str, Path)) else m.name
    params = [{"backend": "fe", "model": ref, "model_hash": m.hash, "radius": None if R is None else float(R),
               "omegas": [float(w) for w in omegas],
               "damping_scale": float(damping_scale)} for R in radii]
    res = run_sweep(tasks.floquet_row, params, out_dir, jobs=jobs, scheduler=scheduler, progress=progress)
    rows = []
    for r in res:
        vals = r.get("largest_exponent") if isinstance(r, dict) else None
        rows.append(vals if vals is not None else [math.nan] * len(omegas))
    E = np.array(rows, float)
    tongue = E > 0
    failed = [r.error for r in res if not isinstance(r, dict)]
    if np.isnan(E).all():                 # every point failed: the reasons, no map
        return {"radii": [None if R is None else float(R) for R in radii], "omegas": [float(w) for w in omegas],
                "largest_exponent": [[None] * len(omegas) for _ in radii], "tongue_cells": [], "n_tongue_cells": 0,
                "max_exponent": None, "argmax": None, "damping_scale": damping_scale, "n_failed": int(E.size),
                "errors": failed}
    i, j = np.unravel_index(np.nanargmax(E), E.shape)
    def r(v):
        return None if v is None else float(v)
    return {"radii": [r(R) for R in radii], "omegas": [float(w) for w in omegas], "largest_exponent": E.tolist(),
            "tongue_cells": [[r(radii[a]), float(omegas[b])] for a, b in zip(*np.nonzero(tongue))],
            "n_tongue_cells": int(tongue.sum()), "max_exponent": float(E[i, j]),
            "argmax": {"radius": r(radii[i]), "omega": float(omegas[j])}, "damping_scale": damping_scale,
            "n_failed": int(np.isnan(E).sum()), **({"errors": failed} if failed else {})}


def tongue_closure(sim, *, radius: float = 0.1, w_range=(20.0, 60.0), scale_low: float = 0.05,
                   coarse: float = 0.25, fine: float = 0.01, iterations: int = 12) -> dict:
    """The principal tongue at ``radius`` and the damping that closes it.

    With the damping scaled down to ``scale_low`` (ζ → scale_low·ζ), the largest exponent is
    scanned over ``w_range`` (step ``coarse``, then ``fine`` around the maximum); if it is
    positive there, the damping scale s at which the peak's exponent (re-maximised over ±10
    fine steps) crosses zero is found by bisection between ``scale_low`` and 1. Returns the peak
    ω, its exponent at ``scale_low`` and at the model's damping, the closing scale and the
    first-mode damping ratio ζ1 (at the test pose) it corresponds to."""
    from ....backends.fe.floquet import largest_exponent

    def lam(w, s):
        return largest_exponent(sim, radius=radius, omega=float(w), damping_scale=s)["largest_exponent"]

    ws = np.arange(w_range[0], w_range[1] + 1e-9, coarse)
    e = np.array([lam(w, scale_low) for w in ws])
    w0 = ws[int(np.argmax(e))]
    wf = np.arange(w0 - coarse, w0 + coarse + 1e-9, fine)
    ef = np.array([lam(w, scale_low) for w in wf])
    w_peak = float(wf[int(np.argmax(ef))])

    def peak(s):
        loc = w_peak + fine * np.arange(-10, 11)
        vals = [lam(w, s) for w in loc]
        return float(np.max(vals)), float(loc[int(np.argmax(vals))])

    md = sim.modes(n=1)
    zeta1 = float(md.damping_ratio[0])
    out = {"radius": radius, "omega_peak": w_peak, "exponent_at_low_damping": float(ef.max()),
           "scale_low": scale_low, "zeta1_low": scale_low * zeta1, "exponent_at_model_damping": lam(w_peak, 1.0),
           "zeta1_model": zeta1, "scan": {"omegas": ws.tolist(), "largest_exponent": e.tolist()}}
    if not ef.max() > 0:
        out.update(closing_scale=None, zeta1_closing=None,
                   note=f"no tongue in {w_range} rad/s at R = {radius} m even at {scale_low:g} x the damping")
        return out
    lo, hi = scale_low, 1.0
    if peak(hi)[0] > 0:
        out.update(closing_scale=None, zeta1_closing=None, note="the tongue is still open at the model's damping")
        return out
    for _ in range(iterations):
        mid = math.sqrt(lo * hi)
        if peak(mid)[0] > 0:
            lo = mid
        else:
            hi = mid
    s_close = math.sqrt(lo * hi)
    out.update(closing_scale=s_close, zeta1_closing=s_close * zeta1, omega_at_closing=peak(s_close)[1],
               bracket=[lo, hi])
    return out


# ---------------------------------------------------------------------------- the report's section
def spec(plan, out, f1_hz: float):
    """(radii, omegas, sweep folder) of the plan's stability map, or None without one; the speeds
    from the structure's first natural frequency ``f1_hz`` (fe's, at the test pose). A motor
    profile has one row: radii = [None]."""
    from ..presets import speed_range
    g = plan.stability
    if g is None:
        return None
    g = {**g, "w_range": speed_range(g["w_range_omega1"], f1_hz)}
    if g["r_range"] is not None:
        radii, omegas = map_grid(g["n_radii"], g["n_omegas"], r_range=g["r_range"], w_range=g["w_range"])
        key = f"fe_stability_{g['n_radii']}x{g['n_omegas']}_{g['w_range'][0]:g}-{g['w_range'][1]:g}"
    else:
        radii, omegas = [None], np.geomspace(*g["w_range"], g["n_omegas"])
        key = f"fe_stability_speed{g['n_omegas']}_{g['w_range'][0]:g}-{g['w_range'][1]:g}"
    return radii, omegas, out / "sweeps" / key


def f1_of(ctx) -> float:
    """fe's first natural frequency at the test pose [Hz]: the unit of the map's speeds (one
    computation, shared by the prefetch, which runs before the modes section, and the map)."""
    if "fe_f1_hz" not in ctx.cache:
        ctx.cache["fe_f1_hz"] = float(ctx.sims["fe"].modes(n=1).frequency_hz[0])
    return ctx.cache["fe_f1_hz"]


class Stability(ReportSection):
    name = "stability"
    captions = (Caption(
        "stability_map_", 130, "(not in the paper)", "Stability map ({b})",
        "Largest Floquet exponent of the linear periodic system over radius and speed. Look for: negative everywhere "
        "except in the parametric-resonance tongues.", "sweep:stability",
        generic_text="Largest Floquet exponent of fe's linear periodic system over the parameters of the model's "
        "motion (radius and speed of a circle; the speed of a motor). Look for: negative everywhere except in "
        "parametric-resonance tongues."),)

    def applies(self, ctx):
        return "fe" in ctx.sims and ctx.plan.periodic and not ctx.clearance and ctx.plan.stability is not None

    def sweeps(self, ctx):
        radii, omegas, folder = spec(ctx.plan, ctx.out, f1_of(ctx))
        return [(("fe", "stability"), (stability_map, (ctx.model_ref, radii, omegas, folder), {"jobs": ctx.jobs}))]

    def compute(self, ctx):
        import time
        g = ctx.plan.stability
        ctx.wait(("fe", "stability"))
        radii, omegas, folder = spec(ctx.plan, ctx.out, f1_of(ctx))
        label = f"fe: stability map {g['n_radii']} x {g['n_omegas']}"
        t0 = time.perf_counter()
        with ctx.timer(label) as t:
            t.workers(folder)      # the points' CPU seconds go into the report's cost
            res = stability_map(ctx.model_ref, radii, omegas, folder, jobs=ctx.jobs, scheduler=ctx.scheduler,
                                progress=True)
        res["wall_s"] = time.perf_counter() - t0
        res["jobs"] = ctx.jobs
        if ctx.plan.closure:
            from ..presets import speed_range
            cl = ctx.plan.closure
            with ctx.timer("fe: damping that closes the principal tongue"):
                c = tongue_closure(ctx.sims["fe"], radius=cl["radius"],
                                   w_range=speed_range(cl["w_range_omega1"], f1_of(ctx)))
            c.pop("scan", None)
            res["closure"] = c
        ctx.S["stability"] = res
        ctx.figs["stability"] = figure(ctx.S, ctx.out)

    def blocks(self, S):
        st = S.get("stability")
        if not st:
            return []
        if st["max_exponent"] is None:
            return [Heading("Stability map (fe)"),
                    Para(f"Every point of the map failed ({st['n_failed']}): " + "; ".join(sorted(set(st["errors"]))))]
        over = (f"R = {st['radii'][0]:g}–{st['radii'][-1]:g} m × ω = {st['omegas'][0]:g}–{st['omegas'][-1]:g} rad/s "
                f"({len(st['radii'])} × {len(st['omegas'])}" if st["radii"][0] is not None else
                f"the motor speed ω = {st['omegas'][0]:g}–{st['omegas'][-1]:g} rad/s ({len(st['omegas'])} speeds")
        at = (f"R = {st['argmax']['radius']:.3g} m, " if st["argmax"]["radius"] is not None else "")
        L = [Heading("Stability map (fe)"), Para(
             f"Largest Floquet exponent over {over}, {st['wall_s']:.0f} s on {st['jobs']} job(s)): maximum "
             f"{st['max_exponent']:.4g} 1/s at {at}ω = {st['argmax']['omega']:.4g} rad/s; {st['n_tongue_cells']} "
             "cells with a positive exponent (parametric-instability tongues).")]
        c = st.get("closure")
        if c:
            if c.get("closing_scale"):
                L.append(Para(
                    f"With the damping cut to {c['scale_low']:g}× (ζ1 = {c['zeta1_low']:.3%}) the principal tongue at "
                    f"R = {c['radius']:g} m opens near ω = {c['omega_peak']:.3f} rad/s (exponent "
                    f"{c['exponent_at_low_damping']:.3g} 1/s); it closes at {c['closing_scale']:.3g}× the model's "
                    f"damping, ζ1 = {c['zeta1_closing']:.3%} (the model has {c['zeta1_model']:.2%}; there the exponent "
                    f"is {c['exponent_at_model_damping']:.3g} 1/s)."))
            elif c.get("note"):
                L.append(Para(c["note"]))
        return L


def figure(S, out):
    st = S.get("stability")
    if not st or st["max_exponent"] is None:
        return []
    E = np.array(st["largest_exponent"], float)
    fig = figure_class()(figsize=(7, 4.5), layout="constrained")
    ax = fig.subplots()
    W = np.array(st["omegas"])
    if st["radii"][0] is None:                 # a motor's speed: one row
        ax.plot(W, E[0], "o-")
        ax.axhline(0.0, color="k", lw=0.6)
        pos = E[0] > 0
        if pos.any():
            ax.plot(W[pos], E[0][pos], "r+", ms=10, label="tongue (exponent > 0)")
            ax.legend(loc="upper left")
        ax.set_xscale("log")
        ax.set_xlabel("motor speed ω [rad/s]")
        ax.set_ylabel("largest Floquet exponent [1/s]")
        ax.set_title("fe: stability over the motor speed")
        return [save_figure(fig, out, "stability_map_fe")]
    R = np.array(st["radii"])
    pc = ax.pcolormesh(W, R, E, shading="nearest", cmap="viridis")
    fig.colorbar(pc, ax=ax, label="largest Floquet exponent [1/s]")
    if (E > 0).any():
        ax.contour(W, R, E, levels=[0.0], colors="r")
        ii, jj = np.nonzero(E > 0)
        ax.plot(W[jj], R[ii], "r+", label="tongue (exponent > 0)")
        ax.legend(loc="upper left")
    ax.set_xscale("log")
    ax.set_xlabel("ω [rad/s]")
    ax.set_ylabel("R [m]")
    ax.set_title("fe: stability map (parametric-instability tongues in red)")
    return [save_figure(fig, out, "stability_map_fe")]


SECTION = Stability()
