"""Benchmark: what ``flexchaos report --preset paper --jobs 2`` costs, every backend on the same
grids (issue 14, goal 4: at most 10 minutes on 2 cores, the Floquet map included).

It runs the preset (or reads the ``summary.json`` of a run, ``--summary``) and prints the cost the
report measured of itself (``summary["cost"]``, ``cpu_s_parts``, ``cpu_s_workers``): the CPU
seconds of every part in the report's process, those of the sweep points in their worker
processes (each worker's start-up counted with its first point), and from them the wall time on
2 idle cores (the parts in order; a part's sweep points spread over both cores, never shorter than
its largest point). CPU time rather than wall time, because the machine this runs on is shared:
the measured wall time and the load average are printed beside it.

``python benchmarks/bench_preset.py [--preset paper] [--backends fe,exudyn,mujoco] [--out DIR]``
``python benchmarks/bench_preset.py --summary out/report/summary.json``"""

from __future__ import annotations

import argparse
import json
import os
import re
import sys
import tempfile
from collections import defaultdict
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")     # one BLAS thread per process (docs/performance.md)

GOAL_S = 600.0
DOCS = Path(__file__).resolve().parents[1] / "docs" / "performance.md"
BEGIN, END = "<!-- preset-cost:begin -->", "<!-- preset-cost:end -->"


def table(S: dict) -> tuple[float, str]:
    """(projected wall seconds on 2 idle cores, the table as Markdown lines)."""
    from flexchaos.validation.report import cost_projection
    c = cost_projection(S, cores=2, inline=S.get("jobs", 2) == 1)
    groups: dict = defaultdict(lambda: [0.0, 0.0, 0.0])
    for part, v in c["parts"].items():
        g = groups[part.split(":")[0] if ":" in part and not part.startswith("(") else "common (figures, imports)"]
        g[0] += v["cpu_s"]
        g[1] += v["worker_cpu_s"]
        g[2] += v["projected_s"]
    lines = []
    print = lines.append                 # noqa: A001 (the table is printed and may go into the docs)
    print(f"preset {S.get('preset')}, backends {', '.join(S.get('backends', {}))}: measured wall {S['wall_s']:.0f} s "
          f"on this machine (load average then: {S.get('load_average', 'not recorded')})")
    print("")
    print(f"| part of the report | CPU s (report process) | CPU s (sweep workers) | on 2 idle cores [s] |")
    print("|---|---|---|---|")
    for who, (a, b, p) in sorted(groups.items(), key=lambda kv: -kv[1][2]):
        print(f"| {who} | {a:.0f} | {b:.0f} | {p:.0f} |")
    print(f"| **total** | {c['cpu_s_this_process']:.0f} | {c['cpu_s_sweep_workers']:.0f} | "
          f"**{c['projected_wall_s']:.0f} s = {c['projected_wall_s'] / 60:.1f} min** |")
    print("")
    print(f"The last column runs the sweeps after the serial parts (an upper bound). With the sweeps "
          f"started early beside the main runs (`--jobs 2`, validation/report/prefetch.py) and packed perfectly, "
          f"the wall time would be {c['projected_wall_s_overlapped']:.0f} s "
          f"({c['projected_wall_s_overlapped'] / 60:.1f} min, a lower bound).")
    print("")
    print("Largest parts on 2 idle cores: " + "; ".join(f"{k} {v:.0f} s" for k, v in c["largest_parts"]))
    print("")
    load = S.get("load_average") or [float("nan")]
    # An idle machine: the measured wall time is the answer. The load average is sampled as the
    # report starts, after its own imports and model building (about 15 s of one busy process,
    # which adds about 0.2 to the 1-minute average) and shortly after whatever ran before it (a
    # venv install leaves 0.5-0.7 behind for a minute or two); another job running beside it would
    # keep it at 1 or more. Hence < 1, not < 0.5 (which rejected two runs on the idle machine).
    if load[0] < 1.0:
        ok = S["wall_s"] <= GOAL_S
        print(f"Measured on an idle machine (load average {load[0]:.2f} at the start): {S['wall_s']:.0f} s. "
              f"Goal <= {GOAL_S / 60:.0f} min on 2 cores: **{'met' if ok else 'NOT met'}**.")
    else:
        lo, hi = c["projected_wall_s_overlapped"], c["projected_wall_s"]
        verdict = "met" if hi <= GOAL_S else "NOT met" if lo > GOAL_S else "between the bounds (run it on an idle machine)"
        print(f"Goal <= {GOAL_S / 60:.0f} min on 2 cores, from the bounds: **{verdict}**.")
    return c["projected_wall_s"], "\n".join(lines)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--summary", help="read this summary.json instead of running the preset")
    ap.add_argument("--preset", default="paper")
    ap.add_argument("--backends", default="fe,exudyn,mujoco")
    ap.add_argument("--out", help="report folder (default: a temporary one)")
    ap.add_argument("--write-docs", action="store_true", help="write the table into docs/performance.md")
    a = ap.parse_args(argv)
    if a.summary:
        with open(a.summary) as fh:
            S = json.load(fh)
    else:
        from flexchaos.validation.report import run_report
        out = a.out or tempfile.mkdtemp(prefix="bench_preset_")
        S = run_report("controllable_robot", backends=tuple(a.backends.split(",")), preset=a.preset, out=out, jobs=2)
    wall, text = table(S)
    sys.stdout.write(text + "\n")
    if a.write_docs:
        doc = DOCS.read_text()
        if BEGIN not in doc:
            raise SystemExit(f"{DOCS}: no {BEGIN} ... {END} markers to write between")
        block = f"{BEGIN}\nGenerated by `python benchmarks/bench_preset.py --write-docs`:\n\n{text}\n{END}"
        DOCS.write_text(re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), lambda _: block, doc, flags=re.S))
        sys.stdout.write(f"wrote the table into {DOCS}\n")
    return wall


if __name__ == "__main__":
    main(sys.argv[1:])
