"""Benchmark: wall seconds per simulated second of the exudyn backend on the paper model.

Whole ``simulate`` calls (rigid kinematics, building the Exudyn system, time integration,
output) at the paper's settings (R = 0.05 m, ω = 0.5π rad/s, dt = 0.01 s); goal <= 0.5."""

from __future__ import annotations

import statistics
import sys
import time

from flexchaos.backends import create


def main(t_end: float = 10.0, repeats: int = 3):
    sim = create("exudyn", "controllable_robot")
    sim.simulate(t_end=0.1)                       # imports, first-call costs
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        ds = sim.simulate(t_end=t_end)
        times.append(time.perf_counter() - t0)
    med = statistics.median(times)
    import json
    s = json.loads(ds.attrs["settings"])
    print(f"exudyn generalized-alpha, paper model ({s['n_ode2']} ODE2 coordinates, {s['n_elements']} ANCF elements), "
          f"{t_end:g} s at dt = 0.01 s, internal step {s['internal_step']:g} s")
    print(f"  whole simulate(): median {med:.2f} s of {repeats} (min {min(times):.2f}, max {max(times):.2f})")
    print(f"  wall s per simulated s: {med / t_end:.3f}  (goal <= 0.5)")


if __name__ == "__main__":
    main(*(float(a) for a in sys.argv[1:2]))
