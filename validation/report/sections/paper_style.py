"""The publication's own Rosenstein analysis (the whole record, the start transient kept), beside the
post-transient one, for a model that reproduces a publication: how numbers like the paper's arise."""

from __future__ import annotations

from ..figures import figure_class, save as save_figure
from ..section import Caption, ReportSection
from .exponents import _f, channel_series, estimable

KEYS = ("x", "y", "rz", "combined")


class PaperStyle(ReportSection):
    name = "paper_style"
    captions = (Caption(
        "divergence_paper_style_", 80, "Fig. 11 (paper style)", "Rosenstein on the whole record ({b})",
        "The divergence curves as the paper computes them (the start transient kept) with the fitted lines. Look for: "
        "how little the fitted lines rise (in e-folds) — a slope is not a divergence.", "response"),)

    def applies(self, ctx):
        return ctx.publication is not None and ctx.plan.has_motion

    def compute(self, ctx):
        from ....analysis.indicators import rosenstein_sets
        out = {}
        for name, ds in ctx.responses.items():
            B = ctx.S["backends"][name]
            ros, errors = rosenstein_sets(ds, keep_errors=True,      # a refused input is reported, not hidden
                                          cache=ctx.ros_cache.get(name))
            if errors:
                B["rosenstein_paper_style_errors"] = errors
            out[name] = ros
            B["mle_rosenstein_paper_style"] = {k: _f(ros[k].mle) if k in ros else None for k in KEYS}
            B["rosenstein_paper_style"] = {k: {"mle": _f(r.mle), "divergence_rise": _f(r.divergence_rise),
                                               "verdict_rise": _f(r.verdict_rise),
                                               "exponential_divergence": bool(r.exponential_divergence),
                                               "r2": _f(r.r2), **estimable(r, channel_series(ds, k))}
                                           for k, r in ros.items()}
        ctx.figs["divergence_paper_style"] = figures(out, ctx.out)


def figures(ros_paper, out):
    from ....analysis.figures import divergence_plot
    Figure = figure_class()
    paths = []
    for name, ros in ros_paper.items():
        fig = Figure(figsize=(12, 3.5), layout="constrained")
        ax = fig.subplots(1, 4)
        for k, (key, r) in enumerate(ros.items()):
            divergence_plot(r, ax=ax[k], title=f"{key}: {r.mle:.3g} 1/s, rise {r.divergence_rise:.2g}")
        fig.suptitle(f"{name}: Rosenstein on the whole record, transient kept (the paper's analysis)")
        paths.append(save_figure(fig, out, f"divergence_paper_style_{name}"))
    return paths


SECTION = PaperStyle()
