"""The assumptions table (fe on variants of the model: damping ratio, compliance in joint springs,
the publication's mass distribution; validation/assumptions.py), for a model that reproduces a
publication: how much the conclusions depend on what the publication leaves out."""

from __future__ import annotations

from ...studies import assumptions as study
from ..document import from_parts
from ..section import ReportSection


class Assumptions(ReportSection):
    name = "assumptions"

    def applies(self, ctx):
        return ctx.publication is not None and ctx.plan.periodic and "fe" in ctx.sims and not ctx.clearance

    def compute(self, ctx):
        P = ctx.plan
        T = study.assumptions_table(ctx.model, t_end=P.t_end, t_transient=P.t_transient, keys=P.assumption_variants,
                                    radii=P.radii if P.assumption_radii and P.radii else None, n_poses=P.n_poses,
                                    timer=ctx.timer)
        T["preset"] = P.name
        ctx.S["assumptions"] = T

    def blocks(self, S):
        return from_parts(study.parts(S))


SECTION = Assumptions()
