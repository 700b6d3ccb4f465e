"""Benchmarks of the analysis toolkit; prints figures (medians), is not a timed test.

    python benchmarks/bench_analysis.py              # Rosenstein N=20k/100k, sweep speed-up
    python benchmarks/bench_analysis.py --accuracy   # also the accuracy table of docs/analysis.md

Memory is measured in a fresh subprocess per run: the traced peak of Python/numpy allocations
during the estimate (tracemalloc) and the process's maximum resident set size (which includes
the interpreter and the imported libraries, ~100 MB)."""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time

import numpy as np

_ROSENSTEIN_RUN = r"""
import json, resource, sys, time, tracemalloc
from flexchaos.analysis import testsystems as ts
from flexchaos.analysis.rosenstein import lyapunov_rosenstein
n = int(sys.argv[1])
x = ts.lorenz_series(n, 0.01)
tracemalloc.start()
t0 = time.perf_counter()
r = lyapunov_rosenstein(x, 0.01)
t1 = time.perf_counter()
peak = tracemalloc.get_traced_memory()[1]
print(json.dumps({"time": t1 - t0, "traced_mb": peak / 1e6,
                  "maxrss_mb": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e3,
                  "mle": r.mle, "delay": r.delay, "dim": r.embedding_dimension, "steps": r.max_steps}))
"""


def bench_rosenstein(n: int, repeats: int = 3) -> dict:
    runs = [json.loads(subprocess.run([sys.executable, "-c", _ROSENSTEIN_RUN, str(n)], check=True,
                                      capture_output=True, text=True).stdout) for _ in range(repeats)]
    med = {k: statistics.median(r[k] for r in runs) for k in ("time", "traced_mb", "maxrss_mb")}
    print(f"Rosenstein, Lorenz x, N = {n:>6}: median time {med['time']:.2f} s, traced peak "
          f"{med['traced_mb']:.0f} MB, max RSS {med['maxrss_mb']:.0f} MB  "
          f"(tau={runs[0]['delay']}, m={runs[0]['dim']}, horizon {runs[0]['steps']} steps, "
          f"MLE {runs[0]['mle']:.3f} 1/s; {repeats} runs)")
    return med


def bench_sweep(repeats: int = 3, n_points: int = 8, work: int = 150_000) -> float:
    import tempfile
    from flexchaos.analysis.sweep import run_sweep
    from flexchaos.analysis.testsystems import demo_point
    params = [{"r": float(r), "n": work} for r in np.linspace(3.6, 4.0, n_points)]
    times = {1: [], 2: []}
    for _ in range(repeats):
        for jobs in (1, 2):
            with tempfile.TemporaryDirectory() as d:
                t0 = time.perf_counter()
                run_sweep(demo_point, params, d, jobs=jobs, progress=False)
                times[jobs].append(time.perf_counter() - t0)
    t1, t2 = statistics.median(times[1]), statistics.median(times[2])
    print(f"sweep, {n_points} CPU-bound points (logistic Benettin, {work} iterations each): "
          f"1 worker {t1:.2f} s, 2 workers {t2:.2f} s, speed-up {t1 / t2:.2f}x (medians of {repeats}; "
          "2 workers includes starting 2 spawned processes)")
    return t1 / t2


def accuracy_table(n_real: int = 20) -> None:
    from flexchaos.analysis import testsystems as ts
    from flexchaos.analysis.benettin import benettin_lle
    from flexchaos.analysis.rosenstein import lyapunov_rosenstein
    rows = [
        ("logistic r=4", 500, 1.0, ts.LOGISTIC_LLE, lambda s: ts.logistic_series(500, x0=0.1013 + 0.0371 * s)),
        ("Henon a=1.4 b=0.3", 500, 1.0, ts.HENON_LLE, lambda s: ts.henon_series(500, x0=(0.1 + 0.02 * s, 0.1))),
        ("Lorenz x", 5000, 0.01, ts.LORENZ_LLE, lambda s: ts.lorenz_series(5000, 0.01, x0=(1 + 0.5 * s, 1, 1))),
        ("Lorenz x", 20000, 0.01, ts.LORENZ_LLE, lambda s: ts.lorenz_series(20000, 0.01, x0=(1 + 0.5 * s, 1, 1))),
        ("Lorenz x,y,z (combined)", 5000, 0.01, ts.LORENZ_LLE,
         lambda s: ts.lorenz_series(5000, 0.01, x0=(1 + 0.5 * s, 1, 1), full=True)),
    ]
    print("\nRosenstein accuracy (mean +- sd over realisations; realisation 0 is the one the tests use)")
    print("| system | N | dt | true | realisation 0 (error) | mean +- sd over n (mean error) | worst |")
    print("|---|---|---|---|---|---|---|")
    for name, n, dt, true, gen in rows:
        k = n_real if n <= 5000 else 5
        est = np.array([lyapunov_rosenstein(gen(s), dt).mle for s in range(k)])
        e0 = est[0] / true - 1
        print(f"| {name} | {n} | {dt} | {true:.4f} | {est[0]:.4f} ({e0:+.1%}) | {est.mean():.4f} +- {est.std(ddof=1):.4f}, n={k} "
              f"({est.mean() / true - 1:+.1%}) | {np.max(np.abs(est / true - 1)):.1%} |")
    print("\nBenettin (model-based) accuracy")
    print("| system | settings | true | estimate | error |")
    print("|---|---|---|---|---|")
    cases = [
        ("Lorenz (RK4 h=0.005)", ts.LorenzSystem(), dict(renorm_interval=0.1, t_total=1000, t_transient=20), ts.LORENZ_LLE),
        ("damped oscillator wn=2pi*1.5, zeta=0.02", ts.DampedOscillator(2 * np.pi * 1.5, 0.02), dict(renorm_interval=0.05, t_total=20), -0.02 * 2 * np.pi * 1.5),
        ("damped oscillator wn=2pi*1.5, zeta=0.5", ts.DampedOscillator(2 * np.pi * 1.5, 0.5), dict(renorm_interval=0.05, t_total=20), -0.5 * 2 * np.pi * 1.5),
        ("damped Mathieu (clock excluded by basis)", ts.MathieuOscillator(zeta=0.02), dict(renorm_interval=0.1, t_total=100), -0.02 * 2 * np.pi),
        ("Henon", ts.HenonMap(), dict(renorm_interval=1, n_renorm=20000, t_transient=100), ts.HENON_LLE),
        ("logistic r=4", ts.LogisticMap(), dict(renorm_interval=1, n_renorm=20000, t_transient=100, d0=1e-9), ts.LOGISTIC_LLE),
    ]
    for name, sys_, kw, true in cases:
        r = benettin_lle(sys_, seed=0, **kw)
        settings = ", ".join(f"{k}={v}" for k, v in kw.items())
        print(f"| {name} | {settings} | {true:.4f} | {r.exponent:.4f} +- {r.stderr:.4f} | {r.exponent / true - 1:+.2%} |")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--accuracy", action="store_true", help="also print the accuracy table")
    ap.add_argument("--repeats", type=int, default=3)
    args = ap.parse_args()
    bench_rosenstein(20_000, args.repeats)
    bench_rosenstein(100_000, args.repeats)
    bench_sweep(args.repeats)
    if args.accuracy:
        accuracy_table()


if __name__ == "__main__":
    main()
