"""The report's sections, in the order they are computed; their blocks appear on the page in this
order too (those without a folded section of their own inside "What the indicators say"), their
figures by each caption's rank. A new section: one module here with a ``SECTION``, one line below."""

from __future__ import annotations

import importlib

_NAMES = (
    "mechanism",        # the linkage figure, the engine-native exports
    "modes",            # modes at the test pose, MAC, frequency references
    "response",         # the response along the model's motion, its figures
    "animation",        # one period of the motion, magnified
    "exponents",        # Rosenstein, 0-1 test, surrogates, Benettin
    "floquet",          # Floquet exponents (periodic smooth models)
    "paper_style",      # the publication's own Rosenstein analysis
    "stability",        # fe's stability map over the motion's parameters
    "fig5",             # Fig. 5 computed (publication)
    "fig5_window",      # Fig. 5 over a fixed window (publication)
    "assumptions",      # the assumptions table (publication)
    "robot_clearance",  # the robot with a clearance joint (publication)
    "sensitivity",      # Rosenstein's sensitivity to its settings (publication)
    "sweeps",           # f1 and the exponents against the motion's parameters, bifurcation
    "clearance",        # clearance joints: contact, impacts, the journal's path
    "agreement",        # every quantity of every pair of backends against its tolerance
    "verdict",          # the verdict per backend, late references
)

SECTIONS = tuple(importlib.import_module(f"{__name__}.{n}").SECTION for n in _NAMES)


def by_name(name: str):
    return next(s for s in SECTIONS if s.name == name)
