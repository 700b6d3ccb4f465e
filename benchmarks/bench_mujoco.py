"""Benchmark: wall seconds per simulated second of the mujoco backend on the paper model.

Both approximations at their defaults: the hinge chain (refine 4) and the 1-D flex rod
(refine 8), ``discrete`` at h = 1e-4. The rigid kinematics and the model build are timed
separately from the integration (median of repeats). ``python bench_mujoco.py [t_end] [chain|rod]``."""

from __future__ import annotations

import statistics
import sys
import time

from flexchaos.backends import create


def main(t_end: float = 10.0, repeats: int = 3, method: str = "discrete", approximations=("chain", "rod")):
    out = {}
    for approximation in approximations:
        sim = create("mujoco", "controllable_robot", approximation=approximation)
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
        per_s = (med + statistics.median(prep)) / t_end
        print(f"mujoco {approximation} (refine {sim.refine}), {method}, paper model (nv = {run.m.nv}, "
              f"{run.info()['n_pieces']} pieces), {t_end:g} s at internal step {run.h:g} s ({steps} steps)")
        print(f"  integration: median {med:.2f} s = {med / steps * 1e6:.1f} us/step; "
              f"kinematics + build: {statistics.median(prep):.2f} s")
        print(f"  wall s per simulated s: {per_s:.3f} (goal <= 1)")
        out[approximation] = per_s
    return out


if __name__ == "__main__":
    t_end = float(sys.argv[1]) if len(sys.argv) > 1 else 10.0
    which = tuple(sys.argv[2].split(",")) if len(sys.argv) > 2 else ("chain", "rod")
    main(t_end, approximations=which)
