"""The robot with a clearance joint on one of its pins (validation/robot_clearance.py): the ideal
pins' load boundary along the rigid motion and fe's map points, for a model that reproduces the
publication and has the pins the study names."""

from __future__ import annotations

from ...studies import robot_clearance as study
from ..document import from_parts
from ..figures import figure_class, save as save_figure
from ..section import Caption, ReportSection


class RobotClearance(ReportSection):
    name = "robot_clearance"
    captions = (Caption(
        "clearance_map_", 120, "(not in the paper)", "The robot with a clearance joint ({b})",
        "Left: the smallest and largest reaction of the ideal pins E and C over a revolution against ω, from the rigid "
        "motion (dashed: ω*, where it passes through zero). Right: fe with a clearance on the pin, Benettin's largest "
        "exponent per (ω, clearance) point, marker by verdict, size by the time in free flight. Look for: the pins "
        "loaded at the paper's speed; contact loss and any positive exponent only where the load nears zero.",
        "summary"),)

    def applies(self, ctx):
        return ctx.publication is not None and ctx.circle and "fe" in ctx.sims and not ctx.clearance

    def sweeps(self, ctx):
        return [(("fe", "clearance_map"), (study.for_report, (ctx.model, ctx.plan.clearance_points, ctx.out),
                                           {"jobs": ctx.jobs}))]

    def compute(self, ctx):
        ctx.wait(("fe", "clearance_map"))
        out = ctx.out
        with ctx.timer("fe: the robot with a clearance joint (load boundary, map)") as t:
            cm = study.for_report(ctx.model, ctx.plan.clearance_points, out, jobs=ctx.jobs, scheduler=ctx.scheduler)
            for d in sorted((out / "sweeps" / "clearance_map" / "points" / "runs").glob("*")):
                t.workers(d)           # its map points' CPU seconds (run_sweep folders)
        if cm is not None:
            ctx.S["clearance_map"] = cm
            ctx.figs["clearance_map"] = study.fig_clearance_map(ctx.S, out, save_figure, figure_class())

    def blocks(self, S):
        return from_parts(study.parts(S))


SECTION = RobotClearance()
