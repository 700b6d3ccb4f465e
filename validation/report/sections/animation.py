"""The animation: one period of the motion after one from rest, every backend side by side, the
elastic deformation magnified."""

from __future__ import annotations

from ..figures import animation
from ..section import Caption, ReportSection


#: the animation's cost bound: its two periods at the model's step on every backend (a contact step of
#: 1e-5 s on a 0.67-s crank period is 1.3e5 steps, 240 s on the three backends)
MAX_STEPS = 5e4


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
        import math
        m = ctx.model
        steps = 2 * 2 * math.pi / abs(m.trajectory.omega) / m.solver.dt       # one period from rest, one drawn
        if steps > MAX_STEPS:
            ctx.S["animation"] = {"not_drawn": f"two periods of the motion are {steps:.3g} steps at the model's dt = "
                                               f"{m.solver.dt:g} s on every backend (more than {MAX_STEPS:g})"}
            return
        with ctx.timer("animation"):
            ctx.figs["animation"], ctx.S["animation"] = animation(ctx.model, ctx.sims, ctx.out)


SECTION = Animation()
