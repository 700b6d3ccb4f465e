"""Benchmark: CPU seconds per revolution of exudyn's sampled record (prints figures).

``ExudynSystem.sample`` of the all-rigid ``clearance_slider_crank`` (chaotic control, 200 output
steps per revolution of 48 contact steps each, sampled at every output step, as the bench's
records) and ``advance`` over the same span, alternating, in one process. With ``--against FILE``
(a ``backends/exudyn/simulator.py`` of another commit: ``git show REV:backends/exudyn/simulator.py
> FILE``) that module's ``sample`` alternates with this one's in the same process, so that both see
the same load on a shared machine (separate runs varied by 15 %)."""

from __future__ import annotations

import argparse
import importlib.util
import statistics
import sys
import time

from flexchaos.backends.exudyn import simulator as current
from flexchaos.validation.bench.clearance_chaos import CHAOTIC, BackendSource


def load_other(path):
    name = "flexchaos.backends.exudyn._simulator_other"        # in the package: its relative imports work
    spec = importlib.util.spec_from_file_location(name, path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--revs", type=int, default=2, help="revolutions per timed call (default 2)")
    ap.add_argument("--repeats", type=int, default=6, help="timed calls of each (default 6)")
    ap.add_argument("--against", help="another simulator.py to alternate with")
    args = ap.parse_args(argv)
    src = BackendSource("exudyn", CHAOTIC, steps_per_rev=200)
    T, n = src.period, args.revs
    modules = {"this": current, **({"other": load_other(args.against)} if args.against else {})}
    systems = {}
    for name, mod in modules.items():
        ds = mod.ExudynSimulator(src.model).dynamical_system(t_end=(n + 2) * T, dt=src.dt)
        ds.advance(T / 4)
        systems[name] = (ds, ds.get_state())
    timed = {(name, what): [] for name in modules for what in ("sample", "advance")}
    for _ in range(args.repeats):
        for name, (ds, x0) in systems.items():
            for what in ("sample", "advance"):
                ds.set_state(x0)
                c = time.process_time()
                ds.sample(n * T, src.steps // 200) if what == "sample" else ds.advance(n * T)
                timed[name, what].append((time.process_time() - c) / n)
    for (name, what), r in timed.items():
        print(f"{name} {what}: {statistics.median(r):.3f} s CPU per revolution (least {min(r):.3f}, "
              f"most {max(r):.3f}; {args.repeats} calls of {n} revolutions)")


if __name__ == "__main__":
    main()
