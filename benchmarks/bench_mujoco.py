"""Benchmark: wall seconds per simulated second of the mujoco backend on the paper model.

Default settings (hinge chain, refine 4, ``discrete`` at h = 1e-4); the rigid kinematics and the
model build are timed separately from the integration (median of repeats)."""

from __future__ import annotations

import statistics
import sys
import time

from flexchaos.backends import create


def main(t_end: float = 10.0, repeats: int = 3, method: str = "discrete"):
    sim = create("mujoco", "controllable_robot")
    s = sim.run_settings(t_end=t_end, method=method)
    prep, integ = [], []
    for _ in range(repeats):
        t0 = time.perf_counter()
        run = sim.run(s)
        t1 = time.perf_counter()
        run.integrate()
        t2 = time.perf_counter()
        prep.append(t1 - t0)
        integ.append(t2 - t1)
    med = statistics.median(integ)
    steps = s.n_steps * run.n_sub
    print(f"mujoco {method}, paper model (nv = {run.m.nv}, {run.info()['n_pieces']} pieces), "
          f"{t_end:g} s at internal step {run.h:g} s ({steps} steps)")
    print(f"  integration: median {med:.2f} s = {med / steps * 1e6:.1f} us/step; "
          f"kinematics + build: {statistics.median(prep):.2f} s")
    print(f"  wall s per simulated s: {(med + statistics.median(prep)) / t_end:.3f} (goal <= 1)")


if __name__ == "__main__":
    main(*(float(a) if i == 0 else a for i, a in enumerate(sys.argv[1:2])))
