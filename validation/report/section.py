"""The report's section protocol and the context the sections share.

A section is one module of :mod:`.sections` with one :class:`ReportSection` subclass instance named
``SECTION``. The pipeline (:mod:`.pipeline`) asks every section in :data:`.sections.SECTIONS`
order whether it ``applies`` to the model, collects the sweeps of those that do (started early
in the background with ``--jobs``), calls their ``compute`` (which fills ``ctx.S``, the summary,
and ``ctx.figs``), and the page (:mod:`.page`) renders each one's ``blocks`` and its figures'
captions. A section computes; the page only renders.

What applies where is the model's, never its name: ``ctx.plan.periodic`` (a circle, or a motor at
constant speed), ``ctx.circle``, ``ctx.clearance`` (the model has clearance joints),
``ctx.publication`` (the model declares the published study it reproduces)."""

from __future__ import annotations

import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, ClassVar

from ...models.schema import CircleTrajectory
from .figures import say


@dataclass(frozen=True)
class Caption:
    """A figure's entry on the page: the file-stem ``prefix`` it matches (the longest match wins),
    its ``rank`` on the page (the paper's order where the model reproduces the paper), the paper's
    figure label, its title and text (``{b}``: the backend in the stem), what its data files are
    (``kind``), and the title and text for a model without the publication (None: the same)."""
    prefix: str
    rank: int
    paper_label: str
    title: str
    text: str
    kind: str
    generic_title: str | None = None
    generic_text: str | None = None


class ReportSection:
    """One part of the report. Subclasses override what they need."""
    name: ClassVar[str] = ""
    #: a folded section of its own on the page (its title), or None: its blocks go into "What the
    #: indicators say"
    details_title: ClassVar[str | None] = None
    captions: ClassVar[tuple] = ()

    def applies(self, ctx: "Context") -> bool:
        return True

    def sweeps(self, ctx: "Context") -> list:
        """[(key, (fn, args, kwargs))]: the sweeps this section will run, for the background prefetch."""
        return []

    def compute(self, ctx: "Context") -> None:
        ...

    def blocks(self, S: dict) -> list:
        """Page blocks (:mod:`.document`) from the summary alone."""
        return []


class Timer:
    """Times one part of the report: its wall time into ``store`` (summary ``wall_s_parts``), this
    process's CPU time into ``store.cpu`` (``cpu_s_parts``) and, for a part that runs sweep points
    in worker processes (``.workers(folder)``), the points' own CPU seconds into ``store.workers``
    (``cpu_s_workers``: sum, largest, count). From these the summary's ``cost`` projects the wall
    time on idle cores, whatever the machine's load was."""

    def __init__(self, store, name):
        self.store, self.name, self.dirs = store, name, []

    def __enter__(self):
        say(f"{self.name} ...")
        self.t0, self.c0 = time.perf_counter(), time.process_time()
        return self

    def workers(self, folder):
        self.dirs.append(folder)

    def __exit__(self, *exc):
        dt = time.perf_counter() - self.t0
        self.store[self.name] = self.store.get(self.name, 0.0) + dt
        cpu = getattr(self.store, "cpu", None)
        if cpu is not None:
            cpu[self.name] = cpu.get(self.name, 0.0) + time.process_time() - self.c0
        if self.dirs and getattr(self.store, "workers", None) is not None:
            from ...analysis import sweep_cpu
            pts = [c for d in self.dirs for c in sweep_cpu(d)]
            self.store.workers[self.name] = [float(sum(pts)), float(max(pts, default=0.0)), len(pts)]
        if exc[0] is None:
            say(f"{self.name}: {dt:.1f} s")


class Parts(dict):
    """Wall seconds per part (the dict), with this process's CPU seconds (``cpu``) and the sweep
    workers' (``workers``) beside it."""

    def __init__(self):
        super().__init__()
        self.cpu, self.workers = {}, {}


@dataclass
class Context:
    """What the sections share during one report."""
    model: Any                     # the RobotModel
    model_ref: str                 # how sweep workers load it (a bundled name or a file path)
    plan: Any                      # presets.Plan
    out: Path
    S: dict                        # the summary (summary.json)
    sims: dict                     # backend -> Simulator (a backend whose response run failed is removed)
    jobs: int = 1
    scheduler: Any = None
    walls: Parts = field(default_factory=Parts)
    figs: dict = field(default_factory=dict)
    responses: dict = field(default_factory=dict)
    modes: dict = field(default_factory=dict)
    ros_all: dict = field(default_factory=dict)      # backend -> {key: RosensteinResult} after the transient
    ros_cache: dict = field(default_factory=dict)    # backend -> lyapunov_rosenstein's curve cache
    prefetch: Any = None
    prefetch_keys: list = field(default_factory=list)
    cache: dict = field(default_factory=dict)       # values sections share (e.g. fe's f1 for the map's speeds)

    # ---- what applies
    @property
    def circle(self) -> bool:
        return isinstance(self.model.trajectory, CircleTrajectory)

    @property
    def clearance(self) -> bool:
        return bool(self.model.clearance_joints())

    @property
    def publication(self):
        return self.model.publication

    @property
    def point(self) -> str:
        """How the page names the output point."""
        return "wrist" if self.publication else "output point"

    def timer(self, label: str) -> Timer:
        return Timer(self.walls, label)

    def wait(self, key) -> None:
        """Wait for the background prefetch of sweep ``key`` before running it here (never both at once)."""
        if self.prefetch is not None and key in self.prefetch_keys:
            self.prefetch.wait(self.prefetch_keys.index(key))
