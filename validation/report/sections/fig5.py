"""Fig. 5 computed (fe): f1 against the radius and the speed of the circle three ways, the frozen-pose
mean, the Floquet frequency of the moving structure and the same with geometric stiffness; for a
model that reproduces a publication and moves along a circle."""

from __future__ import annotations

from ....backends import create
from .. import tasks
from ..document import Heading, Para
from ..figures import figure_class, save as save_figure
from ..section import Caption, ReportSection


def fig5_computed(S, sim, model_ref, model_hash, radii, omegas, n_poses: int, gs_sim=None) -> dict:
    """f1 against R (at the model's ω) and against ω (at the model's R), computed three ways: the
    mean over frozen poses along the circle (motors locked: no ω dependence at all), the Floquet
    frequency of the leading pair (phase tracked through the period: the frequency the moving
    structure actually rings at), and the same with geometric stiffness from gravity and the
    inertial axial loads (which do depend on ω). S["fig5"]."""
    from ....backends.fe.floquet import largest_exponent
    traj = sim.model.trajectory

    def floq(s, R, w):
        return largest_exponent(s, radius=R, omega=w, track_frequency=True)["frequency_tracked_hz"]

    def frozen(R):
        return tasks.f1_along_trajectory({"backend": "fe", "model": model_ref, "model_hash": model_hash,
                                          "radius": float(R), "n_poses": int(n_poses)}, 0)["f1_mean"]

    out = {"radius_default": traj.radius, "omega_default": traj.omega, "radii": [float(r) for r in radii],
           "omegas": [float(w) for w in omegas]}
    out["vs_R"] = {"frozen_mean": [frozen(R) for R in radii], "floquet": [floq(sim, float(R), None) for R in radii]}
    f0 = frozen(traj.radius)
    out["vs_omega"] = {"frozen_mean": [f0] * len(omegas), "floquet": [floq(sim, None, float(w)) for w in omegas]}
    if gs_sim is not None:
        out["vs_R"]["floquet_geometric"] = [floq(gs_sim, float(R), None) for R in radii]
        out["vs_omega"]["floquet_geometric"] = [floq(gs_sim, None, float(w)) for w in omegas]
    S["fig5"] = out
    return out


def _trend(v):
    v = [x for x in v if x is not None]
    if len(v) < 2:
        return "—"
    d = v[-1] - v[0]
    if abs(d) < 5e-5:
        return f"stays at {v[0]:.4f} Hz (change {d:+.1e} Hz)"
    return f"{'rises' if d > 0 else 'falls'} by {abs(d):.4f} Hz ({v[0]:.4f} → {v[-1]:.4f} Hz)"


class Fig5(ReportSection):
    name = "fig5"
    captions = (Caption(
        "fig5_computed_", 41, "Fig. 5 (computed)", "f1 of the moving structure ({b})",
        "f1 against R (left) and ω (right) three ways: the frozen-pose mean over the circle, the Floquet frequency of "
        "the leading mode (the frequency the moving structure rings at, phase tracked through the period) and the same "
        "with geometric stiffness from gravity and the inertial axial loads. Look for: how far the motion moves f1 "
        "from the frozen poses, and the direction of the trend with R against the paper's.", "summary"),)

    def applies(self, ctx):
        return ctx.publication is not None and ctx.circle and "fe" in ctx.sims and not ctx.clearance

    def compute(self, ctx):
        P = ctx.plan
        with ctx.timer("fe: Fig. 5 computed (frozen poses, Floquet frequency)"):
            gs = create("fe", ctx.model, geometric_stiffness=True) if P.fig5_geometric else None
            fig5_computed(ctx.S, ctx.sims["fe"], ctx.model_ref, ctx.model.hash, P.radii, P.omegas, P.n_poses, gs_sim=gs)
        ctx.figs["fig5_computed"] = figure(ctx.S, ctx.out)

    def blocks(self, S):
        F = S.get("fig5")
        if not F:
            return []
        a, b = F["vs_R"], F["vs_omega"]
        up = a["frozen_mean"][-1] > a["frozen_mean"][0]
        return [Heading("Fig. 5, computed (fe)"), Para(
                f"f1 against R (ω = {F['omega_default']:.4g} rad/s): the frozen-pose mean {_trend(a['frozen_mean'])}; "
                f"the Floquet frequency {_trend(a['floquet'])}"
                + (f"; with geometric stiffness {_trend(a['floquet_geometric'])}" if "floquet_geometric" in a else "")
                + "."),
                Para(f"f1 against ω (R = {F['radius_default']:.4g} m): frozen poses cannot depend on ω "
                f"({b['frozen_mean'][0]:.4f} Hz); the Floquet frequency {_trend(b['floquet'])}"
                + (f"; with geometric stiffness {_trend(b['floquet_geometric'])}" if "floquet_geometric" in b else "")
                + "."),
                Para("The paper says f1 decreases with R and shows a downward trend with ω. Here f1 "
                + ("rises" if up else "falls") + " with R" + (", the opposite, " if up else " as in the paper, ")
                + "and the motion itself moves it by the amounts above. Whether a fixed averaging window, the compliance "
                "in joints and drives or end-heavy members (none printed in the paper) could give the paper's trend: "
                "the next section and the assumptions table.")]


def figure(S, out):
    F = S.get("fig5")
    if not F:
        return []
    fig = figure_class()(figsize=(11, 3.8), layout="constrained")
    ax = fig.subplots(1, 2)
    for a, (key, x, lab) in zip(ax, (("vs_R", F["radii"], "R [m]"), ("vs_omega", F["omegas"], "ω [rad/s]"))):
        d = F[key]
        a.plot(x, d["frozen_mean"], "o-", label="frozen poses, mean over the circle")
        a.plot(x, d["floquet"], "s-", label="Floquet frequency (moving structure)")
        if "floquet_geometric" in d:
            a.plot(x, d["floquet_geometric"], "^-", label="Floquet, with geometric stiffness")
        a.set_xlabel(lab)
        a.set_ylabel("f1 [Hz]")
    ax[0].set_title("Fig. 5a computed")
    ax[1].set_title("Fig. 5b computed")
    ax[1].legend(fontsize=8)
    return [save_figure(fig, out, "fig5_computed_fe")]


SECTION = Fig5()
