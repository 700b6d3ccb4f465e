"""Benchmark: the long clearance records of the bench case (prints figures).

The all-rigid `clearance_slider_crank` at c = 0.5 mm as the bench runs it
(`validation/clearance_chaos.BackendSource`: fe at 6000 steps per revolution, 2e-6 s; mujoco at
200 output steps per revolution with its 1e-6 s contact step; exudyn at 200 with its 1.25e-6 s
contact step, ``exudyn+symbolic`` with ``contact_function="symbolic"``): per revolution, the wall time of
Benettin's two trajectories on the dynamical system (renormalised every quarter revolution),
of the strided record (the system's ``sample``: contact variables 200 times per revolution), and
of a whole ``simulate()``; and the memory (the peak Python allocation under tracemalloc, in
separate short calls, since tracing slows the Python loops): ``simulate()`` per revolution
(every grid step kept and the rigid motion planned on the whole grid) against a sampled record,
whose system plans and keeps one window at a time, and what 1100 revolutions (the bench's
record) would take each way. (mujoco's output grid is already 200 per revolution, so its
``simulate()`` is small too; its ``sample`` shares the dynamical system's transient.)"""

from __future__ import annotations

import argparse
import time
import tracemalloc

from flexchaos.analysis.benettin import benettin_lle
from flexchaos.validation.bench.clearance_chaos import CHAOTIC, BackendSource

SPP = {"fe": 6000, "mujoco": 200, "exudyn": 200, "exudyn+symbolic": 200}
OPTIONS = {"exudyn+symbolic": {"contact_function": "symbolic"}}


def peak_bytes(fn):
    tracemalloc.start()
    out = fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return out, peak


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--backends", default="fe,mujoco,exudyn")
    ap.add_argument("--revs", type=int, default=10, help="revolutions of Benettin and of the record (default 10)")
    args = ap.parse_args(argv)
    n = args.revs
    for b in args.backends.split(","):
        src = BackendSource(b.partition("+")[0], CHAOTIC, steps_per_rev=SPP[b], options=OPTIONS.get(b))
        T = src.period
        ds = src.system(2, 2 * n + 2)                         # 2 revolutions of transient (and compilation)
        t0, c0 = time.perf_counter(), time.process_time()
        res = benettin_lle(ds, d0=1e-8, renorm_interval=T / 4, n_renorm=4 * n)
        t_ben, c_ben = (time.perf_counter() - t0) / n, (time.process_time() - c0) / n
        ds, peak_w = peak_bytes(lambda: src.sim.dynamical_system(t_end=(n + 2) * T, dt=src.dt))   # one window
        ds.advance(T / 4)
        t0, c0 = time.perf_counter(), time.process_time()
        rec = ds.sample(n * T, src.steps // 200)
        t_rec, c_rec = (time.perf_counter() - t0) / n, (time.process_time() - c0) / n
        t0, c0 = time.perf_counter(), time.process_time()
        src.sim.simulate(t_end=T, dt=src.dt)
        t_sim, c_sim = time.perf_counter() - t0, time.process_time() - c0
        resp, peak_half = peak_bytes(lambda: src.sim.simulate(t_end=T / 2, dt=src.dt))
        _, peak_one = peak_bytes(lambda: src.sim.simulate(t_end=T, dt=src.dt))
        peak_f = 2 * (peak_one - peak_half)                  # per revolution (the fixed part taken off)
        print(f"{b}: {src.steps} grid steps per revolution (dt = {src.dt:.3g} s), {n} revolutions")
        print(f"  Benettin (two trajectories, T/4): {t_ben:.2f} s wall, {c_ben:.2f} s CPU per revolution (exponent {res.exponent:.0f} "
              f"+- {res.stderr:.0f} 1/s on this short run)")
        print(f"  sampled record, 200 per revolution: {t_rec:.2f} s wall, {c_rec:.2f} s CPU per revolution, {len(rec['t'])} samples, "
              f"{len(rec['impacts'])} impacts; the system's peak allocation when created (its first planning "
              f"window) {peak_w / 1e6:.1f} MB")
        print(f"  simulate(), every grid step kept: {t_sim:.2f} s wall, {c_sim:.2f} s CPU for one revolution, "
              f"peak allocation {peak_f / 1e6:.1f} MB per revolution beyond its fixed part (response "
              f"{2 * resp.nbytes / 1e6:.2f} MB)")
        print(f"  1100 revolutions: simulate() about {1100 * peak_f / 1e9:.1f} GB; the sampled record "
              f"{1100 / n * sum(v.nbytes for v in rec.values()) / 1e6:.1f} MB beside the system's one window")


if __name__ == "__main__":
    main()
