"""The mechanism: the linkage figure and the engine-native exports of the built systems."""

from __future__ import annotations

from ..figures import linkage, write_text
from ..section import Caption, ReportSection


def exports(sims, out):
    """{backend: file}: each engine's own form of the system at the test pose ({name}_model.xml /
    .py, see ``flexchaos export``), for MuJoCo's viewer and Exudyn's renderer; none for a model
    with clearance joints (the engines' files would have them open)."""
    from ....backends.export import EXPORTERS, export_text
    files = {}
    for name, sim in sims.items():
        if name in EXPORTERS and not sim.model.clearance_joints():
            p = out / f"{name}_model{EXPORTERS[name][2]}"
            write_text(p, export_text(sim))
            files[name] = p.name
    return files


class Mechanism(ReportSection):
    name = "mechanism"
    captions = (Caption(
        "linkage", 10, "Figs. 1-2", "The linkage the model describes",
        "The mechanism at the test pose and at the start of the trajectory, to scale: members labelled with their "
        "lengths and coloured by rigid body, joints by type, the DH frames of the serial description over it and the "
        "wrist's circle. Look for: the last DH frame on the tool point (the serial and closed-chain readings agree), "
        "both loops assembled as parallelograms, the circle within reach.", "model",
        generic_text="The mechanism at the test pose (and, where the model has one, at the start of its motion), to "
        "scale: members labelled with their lengths and coloured by rigid body, joints by type. Look for: the "
        "linkage assembled as intended, members and joints where the model file puts them."),)

    def compute(self, ctx):
        with ctx.timer("linkage figure"):
            ctx.figs["linkage"] = linkage(ctx.model, ctx.out)
        with ctx.timer("engine-native exports"):
            ctx.S["exports"] = exports(ctx.sims, ctx.out)


SECTION = Mechanism()
