"""``flexchaos bench``: classic flexible-multibody benchmarks on every backend."""

from __future__ import annotations

import json

DEFAULT_OUT = "out/bench"


def cmd_bench(args):
    from ..validation.bench import format_table, run_bench
    from . import check_out_dir
    check_out_dir(args.out, default=DEFAULT_OUT)
    cases = None if args.case is None else [args.case.replace("-", "_")]
    levels = None if args.levels is None else [int(i) for i in args.levels.split(",")]
    configs = None if args.config is None else args.config.split(",")
    rows = run_bench(cases, args.backend, out=args.out, levels=levels, configs=configs)
    print(json.dumps(rows, indent=1) if args.json else format_table(rows))
    return 1 if any(r.get("failed") for r in rows) else 0     # a failed run is an error, never a skip


def register(sub):
    p = sub.add_parser("bench", help="classic flexible-multibody benchmarks on every backend, against references")
    p.add_argument("--case", help="cantilever | rotating-beam | spin-up | slider-crank | clearance-slider-crank (default: all but clearance-slider-crank, which runs when named)")
    p.add_argument("--backend", help="one backend (fe, fe+gs, exudyn, mujoco; default: all installed, fe also with geometric stiffness)")
    p.add_argument("--levels", help="discretisation levels to run, e.g. 0,1 (default: all; the table shows the finest)")
    p.add_argument("--config", help="clearance-slider-crank only: chaotic or periodic (default: both, each 10-40 minutes per backend)")
    p.add_argument("--json", action="store_true", help="print the records as JSON")
    p.add_argument("--out", default=DEFAULT_OUT, help="folder for bench.json and the work-precision figures (default out/bench; created if missing, its parent must exist)")
    p.set_defaults(func=cmd_bench)
