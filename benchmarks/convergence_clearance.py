"""Step convergence of fe's clearance joints: impacts against the time step.

    python benchmarks/convergence_clearance.py                # print the tables (about a minute)
    python benchmarks/convergence_clearance.py --write-docs   # and put them into docs/clearance.md

Case: the flexible-rod slider-crank (`bench_slider_crank`) with the benchmark's contact in its
slider pin (0.5 mm, 6.95e10 N/m^1.5, c_r = 0.9), from rest at 150 rad/s. Table 1: the first three
impacts (before the rattling gets sensitive): located start, approach velocity v⁻ and peak normal
force, at dt = 2e-5 ... 2.5e-6 s with located contact starts (the default) and without (the start
interpolated in δ inside a substep), as relative errors against a run at 3.125e-7 s. Table 2: one
crank revolution: number of impacts, largest and mean peak force, mean v⁻ — statistics of a
motion whose trajectories part (round-off grows to the size of the motion within a revolution),
shown for what they are. Table 3: the rigid benchmark against its exact equations.
"""

from __future__ import annotations

import argparse
import math
import re
import sys
import time
from pathlib import Path

import numpy as np

from flexchaos.backends import create
from flexchaos.backends.fe import clearance
from flexchaos.models import load_model
from flexchaos.models.loader import validate_model

DOCS = Path(__file__).resolve().parents[1] / "docs" / "clearance.md"
BEGIN, END = "<!-- clearance-convergence:begin -->", "<!-- clearance-convergence:end -->"
STEPS = (2e-5, 1e-5, 5e-6, 2.5e-6)
FINE = 3.125e-7
T_FIRST = 0.00062            # the first three impacts are over by 0.6 ms at every step (a fourth, grazing, starts at 0.598)


def model():
    d = load_model("bench_slider_crank").model_dump(mode="json")
    d["linkage"]["joints"][3]["clearance"] = {"radial": 5e-4, "stiffness": 6.95e10, "restitution": 0.9}
    return validate_model(d)


def impacts(sim, t_end, dt, locate=True):
    st = sim.run_settings(t_end=t_end, dt=dt)
    motion, phi, _, acc = sim.prepare(st)
    out = clearance.integrate(sim, st, motion, phi, acc, locate=locate)
    return out[4], out[5]


def rigid_table() -> str:
    from flexchaos.validation.bench.clearance_reference import Mechanism, Reference
    m = load_model("clearance_slider_crank")
    sim = create("fe", m)
    T = 2 * math.pi / m.trajectory.omega
    ref = Reference(Mechanism.from_model(m)).run(T, 1e-5).impacts          # t, v-, t_end, v+, F_max
    fmt = lambda e: " / ".join(f"{x:.1e}" for x in e)                                    # noqa: E731
    rows = ["| dt [s] | impact 1 | impact 2 | impact 3 | impacts | largest F_max [N] | mean F_max [N] |",
            "|---|---|---|---|---|---|---|",
            f"| exact equations | {ref[0, 0] * 1e3:.5f} ms, {ref[0, 1]:.4f} m/s, {ref[0, 4]:.0f} N | "
            f"{ref[1, 0] * 1e3:.5f} ms, {ref[1, 1]:.4f} m/s, {ref[1, 4]:.0f} N | "
            f"{ref[2, 0] * 1e3:.5f} ms, {ref[2, 1]:.4f} m/s, {ref[2, 4]:.0f} N | {len(ref)} | "
            f"{ref[:, 4].max():.0f} | {ref[:, 4].mean():.0f} |"]
    for dt in STEPS + (1e-6,):
        imp, _ = impacts(sim, T, dt)
        cells = [fmt(np.abs(imp[i, 1:4] / ref[i, [0, 1, 4]] - 1.0)) for i in range(3)]
        rows.append(f"| {dt:g} | " + " | ".join(cells) + f" | {len(imp)} | {imp[:, 3].max():.0f} | {imp[:, 3].mean():.0f} |")
    return "\n".join(rows)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--write-docs", action="store_true")
    args = ap.parse_args(argv)
    t_start = time.perf_counter()
    sim = create("fe", model())
    ref, _ = impacts(sim, T_FIRST, FINE)
    n_ref, ref = len(ref), ref[:3]
    assert np.isfinite(ref[:, 4]).all(), "the reference's first three impacts must be over by T_FIRST"
    lines = ["| dt [s] | starts | impacts by 0.62 ms | impact 1: t, v⁻, F_max | impact 2 | impact 3 |",
             "|---|---|---|---|---|---|"]
    fmt = lambda e: " / ".join(f"{x:.1e}" for x in e)                                    # noqa: E731
    lines.append(f"| {FINE:g} (reference) | located | {n_ref} | "
                 + " | ".join(f"{r[1] * 1e3:.5f} ms, {r[2]:.4f} m/s, {r[3]:.0f} N" for r in ref) + " |")
    for dt in STEPS:
        for locate in (True, False):
            imp, _ = impacts(sim, T_FIRST, dt, locate)
            cells = []
            for i in range(3):
                if i < len(imp):
                    cells.append(fmt(np.abs(imp[i, 1:4] / ref[i, 1:4] - 1.0)))
                else:
                    cells.append("missing")
            lines.append(f"| {dt:g} | {'located' if locate else 'interpolated'} | {len(imp)} | " + " | ".join(cells) + " |")
    table1 = "\n".join(lines)
    T = 2 * math.pi / 150.0
    rows = ["| dt [s] | impacts | largest peak F_n [N] | mean peak F_n [N] | mean v⁻ [m/s] | steps in substeps |",
            "|---|---|---|---|---|---|"]
    for dt in STEPS:
        imp, info = impacts(sim, T, dt)
        rows.append(f"| {dt:g} | {len(imp)} | {imp[:, 3].max():.0f} | {imp[:, 3].mean():.0f} | {imp[:, 2].mean():.3f} | "
                    f"{info['substepped_steps'] / round(T / dt):.1%} |")
    table2 = "\n".join(rows)
    table3 = rigid_table()
    took = time.perf_counter() - t_start
    text = (f"Relative errors (t / v⁻ / F_max) of the first three impacts against dt = {FINE:g} s "
            f"(`python benchmarks/convergence_clearance.py --write-docs`, {took:.0f} s):\n\n{table1}\n\n"
            f"One revolution ({T:.4f} s) from rest:\n\n{table2}\n\n"
            f"The rigid benchmark (`models/clearance_slider_crank.yaml`, 5000 rpm), one revolution from the "
            f"centred journal, against the mechanism's exact equations (`validation/bench/clearance_reference.py`, "
            f"located contacts, rtol 1e-9): relative errors (t / v⁻ / F_max) of the first three impacts, the "
            f"number of impacts and the largest and mean peak force:\n\n{table3}\n")
    print(text)
    if args.write_docs:
        doc = DOCS.read_text()
        block = f"{BEGIN}\n{text}{END}"
        if BEGIN in doc:
            doc = re.sub(re.escape(BEGIN) + r".*?" + re.escape(END), lambda _: block, doc, flags=re.S)
        else:
            raise SystemExit(f"{DOCS}: no {BEGIN} marker")
        DOCS.write_text(doc)
        print(f"wrote {DOCS}", file=sys.stderr)


if __name__ == "__main__":
    main()
