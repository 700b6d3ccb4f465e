"""``flexchaos report``: the main job."""

from __future__ import annotations

from ..errors import FlexchaosError
from .model_cmds import add_model_arg


def cmd_report(args):
    from ..backends import check_names
    from ..validation.report import PRESETS, run_report
    from . import check_out_dir
    backends = check_names(args.backends)      # a misspelt backend is an error at once, not a skip
    if args.preset not in PRESETS:
        raise FlexchaosError(f"--preset {args.preset}: unknown preset (choose from {', '.join(PRESETS)})")
    check_out_dir(args.out, default="out/report")
    summary = run_report(args.model, backends=backends, preset=args.preset, out=args.out, jobs=args.jobs,
                         scheduler=args.scheduler)
    failed = [c for c in summary["checks"] if not c["passed"]]
    print(f"report: {args.out}/report.md ({len(summary['backends'])} backends, "
          f"{len(summary['checks']) - len(failed)}/{len(summary['checks'])} checks passed, "
          f"{summary['wall_s']:.1f} s)")
    return 0


def register(sub):
    p = sub.add_parser("report", help="run the backends on a model and write the validation report")
    add_model_arg(p)
    p.add_argument("--backends", default="fe,exudyn,mujoco", help="comma-separated (default: all; missing ones are skipped)")
    p.add_argument("--preset", default="quick",
                   help="how much work, in the units of the model's own motion (its run length, radius, speed): "
                        "quick (the default: one model run per backend, minutes) | paper (five runs, every backend "
                        "on the sweep grids; the paper's robot: about 9.5 min on 2 idle cores with --jobs 2) | "
                        "paper-dense (denser sweeps: hours with exudyn and mujoco) | smoke (a fifth of a run of "
                        "every part, for the tests: too short for the exponents to converge, so checks on them "
                        "may fail)")
    p.add_argument("--out", default="out/report", help="output folder (default out/report)")
    p.add_argument("--jobs", type=int, default=1, help="local worker processes for the sweeps (default 1)")
    p.add_argument("--scheduler", help="dask scheduler address (tcp://...) for the sweeps")
    p.set_defaults(func=cmd_report)
