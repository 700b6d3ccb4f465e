"""Benchmark: speed-up of a real CPU-bound sweep with 2 local workers over 1 (prints figures).

The report's own sweep point (``validation.report.tasks.chaos_indicators``: an fe run of 200 s at the
paper's step, then Rosenstein on x, y, rz and combined) over 8 radii, through
``analysis.run_sweep``; medians of 2 repeats. On this 2-core VM even a trivially parallel
pure-Python loop gets only about 1.6x from two processes, numpy/numba work about 2x."""

from __future__ import annotations

import statistics
import tempfile
import time


def main(repeats: int = 2):
    from flexchaos.analysis import run_sweep
    from flexchaos.models import load_model
    from flexchaos.validation.report import tasks
    m = load_model()
    params = [{"model": "controllable_robot", "model_hash": m.hash, "backend": "fe", "radius": R,
               "t_end": 200.0, "t_transient": 20.0} for R in (0.02, 0.03, 0.04, 0.05, 0.06, 0.07, 0.08, 0.09)]
    times = {1: [], 2: []}
    for _ in range(repeats):
        for jobs in (1, 2):
            with tempfile.TemporaryDirectory() as d:
                t0 = time.perf_counter()
                run_sweep(tasks.chaos_indicators, params, d, jobs=jobs, progress=False)
                times[jobs].append(time.perf_counter() - t0)
    t1, t2 = statistics.median(times[1]), statistics.median(times[2])
    print(f"report sweep, 8 points (fe 200 s + 4 Rosenstein each): 1 worker {t1:.1f} s, 2 workers {t2:.1f} s, "
          f"speed-up {t1 / t2:.2f}x (medians of {repeats}; workers start from a preloaded fork server)")


if __name__ == "__main__":
    main()
