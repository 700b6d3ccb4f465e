"""Modes at the test pose per backend: frequencies, damping ratios, the mode-shape figure with the
MAC between backends, the checks against the model's frequency references and against fe."""

from __future__ import annotations

import time

from ....results import save
from ...tolerances import check
from ..figures import modes as modes_figure
from ..references import reference_checks
from ..section import Caption, ReportSection

N_MODES = 6


#: frequencies below this fraction of the largest one computed are the free journals' rigid-body
#: modes (measured 6e-5 to 3e-4 Hz on fe and exudyn against 17.8 Hz on a crank-rocker with a clearance pin)
FREE_MODE_FRACTION = 1e-3


def elastic_modes(md, n_free: int):
    """The modes without the free journals' rigid-body modes (a backend that resolves the clearance at
    the frozen pose reports its journals' free motion as modes near 0 Hz; one that holds it, none):
    at most ``n_free`` of them, each below FREE_MODE_FRACTION of the largest frequency. Returns the
    modes and the frequencies dropped."""
    f = md.frequency_hz.values
    free = [k for k in range(min(n_free, f.size)) if f[k] < FREE_MODE_FRACTION * f.max()]
    keep = [k for k in range(f.size) if k not in free]
    return md.isel(mode=keep), [float(f[k]) for k in free]


class Modes(ReportSection):
    name = "modes"
    captions = (Caption(
        "modes", 20, "Fig. 4 (Sec. 4.2)", "Mode shapes at the test pose",
        "The first four mode shapes of every backend over the undeformed linkage (grey), with their frequencies; the "
        "shapes are interpolated to common stations, each backend with its own element. Look for: the backends' "
        "curves on top of each other (MAC values in the details) and which member carries each mode.", "modes"),)

    def compute(self, ctx):
        S, out = ctx.S, ctx.out
        n_free = 2 * len(ctx.model.clearance_joints())      # a journal moves freely in its clearance: x, y
        for name, sim in ctx.sims.items():
            t0 = time.perf_counter()
            with ctx.timer(f"{name}: modes"):
                md = sim.modes(n=N_MODES + n_free)
            B = S["backends"][name]
            if n_free:
                md, dropped = elastic_modes(md, n_free)
                B["free_journal_modes"] = dropped
            md = md.isel(mode=slice(0, N_MODES))
            save(md, out / f"{name}_modes.nc")
            ctx.modes[name] = md
            f = [float(v) for v in md.frequency_hz.values]
            B["f1_test_pose_hz"], B["frequencies_hz"] = f[0], f
            B["wall_s"] = time.perf_counter() - t0
            S["checks"] += reference_checks(ctx.model, name, modes=md, kinds=("frequency_hz", "damping_ratio"))
        if "fe" in ctx.sims:
            for name in ctx.sims:
                if name != "fe":
                    S["checks"].append(check("f1 at the test pose vs fe", name, S["backends"][name]["f1_test_pose_hz"],
                                             S["backends"]["fe"]["f1_test_pose_hz"], f"f1_vs_fe.{name}"))
        with ctx.timer("mode-shape figure"):
            ctx.figs["modes"], S["mode_mac"] = modes_figure(ctx.model, ctx.modes, out)
        for pair, d in S["mode_mac"].items():
            a, _, b = pair.partition(" vs ")
            if a == "fe":
                for k, v in enumerate(d["diagonal"]):
                    S["checks"].append(check(f"mode {k + 1} shape vs fe (MAC)", b, v, 1.0, "mode_mac_vs_fe"))


SECTION = Modes()
