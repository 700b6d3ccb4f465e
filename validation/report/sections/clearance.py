"""Clearance joints: per backend and joint, the contact along the main run (penetration, normal
force, the share of the time in contact, the impacts and the first ones in detail) and the
journal's path in its bearing. Chaotic trajectories part by design, so the backends are compared
by statistics and first events, not by late trajectories; the chaos verdicts are the verdict
table's (Benettin from each backend's own dynamical system, the 0-1 test, Rosenstein)."""

from __future__ import annotations

import numpy as np

from ..document import Para, Table
from ..figures import figure_class, save as save_figure
from ..section import Caption, ReportSection

FIRST_IMPACTS = 3


def contact_summary(ds, model) -> dict:
    """{joint: statistics} from a response Dataset's contact_* and impact_* variables."""
    out = {}
    joints = [str(j) for j in ds["clearance_joint"].values]
    for k, j in enumerate(joints):
        d, fn = ds.contact_delta.values[:, k], ds.contact_fn.values[:, k]
        c = next(jj.clearance.radial for jj in model.linkage.joints if jj.name == j)
        row = {"radial_clearance": float(c), "max_penetration": float(max(d.max(), 0.0)),
               "contact_share": float(np.mean(d > 0)), "mean_force": float(fn.mean()), "peak_force": float(fn.max()),
               "max_eccentricity_over_c": float(np.hypot(ds.contact_ex.values[:, k], ds.contact_ey.values[:, k]).max() / c)}
        if "impact_time" in ds:
            sel = ds.impact_joint.values == k
            t, v, f = ds.impact_time.values[sel], ds.impact_velocity.values[sel], ds.impact_peak_force.values[sel]
            row["impacts"] = int(sel.sum())
            row["first_impacts"] = [{"time": float(a), "approach_velocity": float(b), "peak_force": float(cc)}
                                    for a, b, cc in list(zip(t, v, f))[:FIRST_IMPACTS]]
            if sel.any():
                row["impact_velocity_p50"] = float(np.median(np.abs(v)))
        out[j] = row
    return out


class Clearance(ReportSection):
    name = "clearance"
    details_title = "Clearance joints"
    captions = (Caption("journal_", 65, "", "The journal in its bearing ({b})",
                        "Left: the journal centre's path relative to the bearing centre, scaled by the radial clearance "
                        "(the circle: the bearing wall, outside it the contact penetrates). Right: the normal contact "
                        "force against time. Look for: free flights between impacts, and whether the journal keeps to "
                        "the wall (a loaded pin) or rattles across the clearance.", "response"),)

    def applies(self, ctx):
        return ctx.clearance and ctx.plan.has_motion

    def compute(self, ctx):
        S = ctx.S
        per = {}
        for name, ds in ctx.responses.items():
            if "contact_delta" in ds:
                per[name] = contact_summary(ds, ctx.model)
        S["clearance"] = per
        ctx.figs["clearance"] = [p for name, ds in ctx.responses.items() if "contact_delta" in ds
                                 for p in figure(name, ds, ctx)]

    def blocks(self, S):
        C = S.get("clearance")
        if not C:
            return []
        rows, first = [], []
        for name, joints in C.items():
            for j, r in joints.items():
                rows.append([name, j, f"{r['radial_clearance'] * 1e3:g}", f"{r['max_penetration'] * 1e6:.3g}",
                             f"{r['contact_share']:.3f}", f"{r['mean_force']:.4g}", f"{r['peak_force']:.4g}",
                             str(r.get("impacts", "—"))])
                for k, im in enumerate(r.get("first_impacts", [])):
                    first.append([name, j, str(k + 1), f"{im['time'] * 1e3:.4f}", f"{im['approach_velocity']:.4g}",
                                  f"{im['peak_force']:.4g}"])
        out = [Para("The contact along each backend's main run (chaotic trajectories part by design: compare the "
                    "statistics and the first impacts, not late trajectories)."),
               Table(["backend", "joint", "c [mm]", "max penetration [µm]", "share in contact", "mean F_n [N]",
                      "peak F_n [N]", "impacts"], rows)]
        if first:
            out += [Para(f"The first {FIRST_IMPACTS} impacts from the start:"),
                    Table(["backend", "joint", "impact", "start [ms]", "approach velocity [m/s]", "peak F_n [N]"], first)]
        return out


def figure(name, ds, ctx):
    Figure = figure_class()
    joints = [str(j) for j in ds["clearance_joint"].values]
    paths = []
    for k, j in enumerate(joints):
        c = next(jj.clearance.radial for jj in ctx.model.linkage.joints if jj.name == j)
        fig = Figure(figsize=(11, 4.2), layout="constrained")
        ax = fig.subplots(1, 2, width_ratios=[1, 1.6])
        ex, ey = ds.contact_ex.values[:, k] / c, ds.contact_ey.values[:, k] / c
        ax[0].plot(ex, ey, lw=0.4)
        phi = np.linspace(0, 2 * np.pi, 361)
        ax[0].plot(np.cos(phi), np.sin(phi), "k--", lw=0.8, label="bearing wall (|e| = c)")
        ax[0].set_aspect("equal")
        ax[0].set(xlabel="e_x / c [-]", ylabel="e_y / c [-]", title=f"journal path, joint {j} (c = {c * 1e3:g} mm)")
        ax[0].legend(fontsize=7, loc="lower left")
        ax[1].plot(ds.time.values, ds.contact_fn.values[:, k], lw=0.5)
        ax[1].set(xlabel="t [s]", ylabel="normal contact force F_n [N]", title="contact force")
        fig.suptitle(f"{name}: clearance joint {j}")
        paths.append(save_figure(fig, ctx.out, f"journal_{name}" + (f"_{j}" if len(joints) > 1 else "")))
    return paths


SECTION = Clearance()
