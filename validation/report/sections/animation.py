"""The animation: one period of the motion after one from rest, every backend side by side, the
elastic deformation magnified."""

from __future__ import annotations

from ..figures import animation
from ..section import Caption, ReportSection


class Animation(ReportSection):
    name = "animation"
    captions = (Caption(
        "motion", 30, "(not in the paper)", "The motion along the circle",
        "One revolution after one from rest, every backend side by side: the rigid linkage in grey, the deformed one "
        "with the elastic displacement magnified by the factor in the picture, and the wrist's trail. Look for: the "
        "deflection is mostly the sag under gravity, changing slowly with the pose; the backends move alike.", "frames",
        generic_title="The motion",
        generic_text="One period of the motion after one from rest, every backend side by side: the rigid linkage in "
        "grey, the deformed one with the elastic displacement magnified by the factor in the picture, and the output "
        "point's trail. Look for: the backends moving alike, and where the deformation is largest."),)

    def applies(self, ctx):
        return ctx.plan.periodic

    def compute(self, ctx):
        with ctx.timer("animation"):
            ctx.figs["animation"], ctx.S["animation"] = animation(ctx.model, ctx.sims, ctx.out)


SECTION = Animation()
