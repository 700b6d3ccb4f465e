"""Timing of fe's Floquet analysis: one monodromy at the paper's settings, and the stability map
(largest exponent over R × ω) on ``--jobs`` processes. Prints the figures.

    python benchmarks/bench_floquet.py [--radii 30] [--omegas 30] [--jobs 2] [--out /tmp/bench_floquet]"""

import argparse
import shutil
import tempfile
import time

import numpy as np


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--radii", type=int, default=30)
    ap.add_argument("--omegas", type=int, default=30)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", default=None)
    a = ap.parse_args()
    from flexchaos.backends import create
    from flexchaos.validation.report.sections.stability import map_grid, stability_map
    sim = create("fe", "controllable_robot")
    sim.floquet(factors=1)                      # compile
    t = time.perf_counter()
    r = sim.floquet(factors=1)
    print(f"fe monodromy, R = 0.05 m, omega = pi/2 (4000 steps, 86 columns): {time.perf_counter() - t:.2f} s; "
          f"largest exponent {r.largest_exponent:.4f} 1/s")
    t = time.perf_counter()
    r = sim.floquet()
    print(f"  with 8 block-cyclic factors: {time.perf_counter() - t:.2f} s, {r.exponents.size} resolved exponents")
    out = a.out or tempfile.mkdtemp(prefix="bench_floquet_")
    shutil.rmtree(out, ignore_errors=True)
    radii, omegas = map_grid(a.radii, a.omegas)
    t = time.perf_counter()
    m = stability_map("controllable_robot", radii, omegas, out, jobs=a.jobs)
    dt = time.perf_counter() - t
    print(f"stability map {a.radii} x {a.omegas} (R 0.01-0.1 m, omega 0.1-60 rad/s log) on {a.jobs} jobs: "
          f"{dt:.1f} s wall; max exponent {m['max_exponent']:.4f} 1/s at R = {m['argmax']['radius']:.3f} m, "
          f"omega = {m['argmax']['omega']:.3f} rad/s; {m['n_tongue_cells']} tongue cells, {m['n_failed']} failed")
    E = np.array(m["largest_exponent"])
    print(f"  exponent range {np.nanmin(E):.4f} .. {np.nanmax(E):.4f} 1/s")


if __name__ == "__main__":
    main()
