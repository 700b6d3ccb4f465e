"""``flexchaos report``: the report of one model on every installed backend, built from sections.

:mod:`.pipeline` runs the sections (:mod:`.sections`) that apply to the model with the settings of
one preset (:mod:`.presets`), :mod:`.page` renders the summary they fill with :mod:`.document`'s
tables and paragraphs, :mod:`.figures` is the one writer of figures and texts."""

from .pipeline import cost_projection, run_report
from .presets import PRESETS, Plan, Preset, plan

__all__ = ["run_report", "cost_projection", "PRESETS", "Preset", "Plan", "plan"]
