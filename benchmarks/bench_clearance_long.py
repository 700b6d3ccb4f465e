"""Benchmark: the long clearance records of the bench case (prints figures).

The all-rigid `clearance_slider_crank` at c = 0.5 mm as the bench runs it
(`validation/clearance_chaos.BackendSource`: fe at 6000 steps per revolution, 2e-6 s; mujoco at
200 output steps per revolution with its 1e-6 s contact step): per revolution, the wall time of
Benettin's two trajectories on the dynamical system (renormalised every quarter revolution),
of the strided record (the system's ``sample``: contact variables 200 times per revolution), and
of a whole ``simulate()``; and the memory: the peak Python allocation (tracemalloc) of one
revolution of ``simulate()`` (every grid step kept) against a sampled record of ten, and what
1100 revolutions (the bench's record) would take each way."""

from __future__ import annotations

import argparse
import time
import tracemalloc

from flexchaos.analysis.benettin import benettin_lle
from flexchaos.validation.clearance_chaos import CHAOTIC, BackendSource

SPP = {"fe": 6000, "mujoco": 200}


def peak_bytes(fn):
    tracemalloc.start()
    out = fn()
    peak = tracemalloc.get_traced_memory()[1]
    tracemalloc.stop()
    return out, peak


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--backends", default="fe,mujoco")
    ap.add_argument("--revs", type=int, default=10, help="revolutions of Benettin and of the record (default 10)")
    args = ap.parse_args(argv)
    n = args.revs
    for b in args.backends.split(","):
        src = BackendSource(b, CHAOTIC, steps_per_rev=SPP[b])
        T = src.period
        ds = src.system(2, 2 * n + 2)                         # 2 revolutions of transient (and compilation)
        t0 = time.perf_counter()
        res = benettin_lle(ds, d0=1e-8, renorm_interval=T / 4, n_renorm=4 * n)
        t_ben = (time.perf_counter() - t0) / n
        ds = src.sim.dynamical_system(t_end=(n + 1) * T, dt=src.dt)
        ds.advance(T / 4)
        t0 = time.perf_counter()
        rec, peak_s = peak_bytes(lambda: ds.sample(n * T, src.steps // 200))
        t_rec = (time.perf_counter() - t0) / n
        t0 = time.perf_counter()
        resp, peak_f = peak_bytes(lambda: src.sim.simulate(t_end=T, dt=src.dt))
        t_sim = time.perf_counter() - t0
        print(f"{b}: {src.steps} grid steps per revolution (dt = {src.dt:.3g} s), {n} revolutions")
        print(f"  Benettin (two trajectories, T/4): {t_ben:.2f} s per revolution (exponent {res.exponent:.0f} "
              f"+- {res.stderr:.0f} 1/s on this short run)")
        print(f"  sampled record, 200 per revolution: {t_rec:.2f} s per revolution, {len(rec['t'])} samples, "
              f"{len(rec['impacts'])} impacts; peak allocation {peak_s / 1e6:.1f} MB for {n} revolutions")
        print(f"  simulate(), every step kept: {t_sim:.2f} s for one revolution (with tracemalloc), peak "
              f"allocation {peak_f / 1e6:.1f} MB, response {resp.nbytes / 1e6:.1f} MB")
        print(f"  1100 revolutions: simulate() about {1100 * peak_f / 1e9:.1f} GB; the sampled record "
              f"{1100 / n * sum(v.nbytes for v in rec.values()) / 1e6:.1f} MB (the system's windows are a "
              f"fixed {peak_s / 1e6:.1f} MB at most)")


if __name__ == "__main__":
    main()
