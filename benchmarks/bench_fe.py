"""Benchmark: Newmark steps per second of the fe backend on the paper model (prints figures).

Median of repeated runs of the integration loop alone (the rigid kinematics are prepared once),
plus the cost of the whole `simulate` call at the paper's settings (40 s, dt = 0.01 s)."""

from __future__ import annotations

import statistics
import time

from flexchaos.backends import create


def main(repeats: int = 7):
    sim = create("fe", "controllable_robot")
    s = sim.run_settings(t_end=40.0)
    t0 = time.perf_counter()
    motion, phi, phid, acc = sim.prepare(s)
    prep = time.perf_counter() - t0
    sim.integrate(s, phi, phid, acc)          # compile / warm up
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        sim.integrate(s, phi, phid, acc)
        times.append(time.perf_counter() - t0)
    med = statistics.median(times)
    steps = s.n_steps
    whole = []
    for _ in range(3):
        t0 = time.perf_counter()
        sim.simulate(t_end=40.0)
        whole.append(time.perf_counter() - t0)
    print(f"fe Newmark, paper model ({sim.n_dof} coordinates, {sim.mesh.n_elements} elements), 40 s at dt = 0.01 s")
    print(f"  integration: median {med * 1e3:.1f} ms for {steps} steps = {steps / med:,.0f} steps/s (one core)")
    print(f"  rigid kinematics (IK + linkage): {prep:.2f} s; whole simulate(): median {statistics.median(whole):.2f} s")
    print(f"  wall s per simulated s: {statistics.median(whole) / 40.0:.4f}")


if __name__ == "__main__":
    main()
