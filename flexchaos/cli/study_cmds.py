"""``flexchaos study``: the project's studies (validation/studies, validation/bench) from the command line.

Each writes its results (JSON) into ``--out`` or the file it is given and prints its tables; with
``--markdown FILE`` the generated documentation text goes to FILE too (``benchmarks/write_docs.py``
splices such texts into the repository's docs: nothing installed writes into the repository)."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from ..errors import FlexchaosError


def _markdown(args, text: str) -> None:
    if getattr(args, "markdown", None):
        from . import check_out_file
        check_out_file(Path(args.markdown), "--markdown")
        Path(args.markdown).write_text(text if text.endswith("\n") else text + "\n")


def cmd_robot_clearance(a):
    from ..results import jsonable
    from ..validation.studies import robot_clearance as rc
    t0 = time.perf_counter()
    S = rc.clearance_map(a.joints, () if a.boundary_only else a.radials, a.omegas, a.out, jobs=a.jobs,
                         cached_only=a.cached_only)
    step = rc.step_check() if a.step_check else None
    engines = rc.engine_rows() if a.engines else None
    out = Path(a.out)
    if a.reuse and (out / "robot_clearance.json").is_file():
        last = json.loads((out / "robot_clearance.json").read_text())
        step, engines = step or last.get("step_check"), engines or last.get("engines")
    out.mkdir(parents=True, exist_ok=True)
    (out / "robot_clearance.json").write_text(json.dumps(jsonable({**S, "step_check": step, "engines": engines}),
                                                         indent=1))
    text = rc.docs_text(S, time.perf_counter() - t0, step, engines)
    print(text)
    _markdown(a, text)
    return 0


def cmd_family(args):
    from ..validation.studies import family
    rows = []
    todo = family.large_deflection_set() if args.large else [(m, args.t_end) for m in family.generate(args.seed, args.n)]
    for m, t_end in todo:
        print(f"# {m.name}: {m.description} ({t_end:.3g} s)", flush=True)
        rows += family.check_mechanism(m, tuple(args.backends.split(",")), t_end=t_end, n_poses=1 if args.large else 3)
        print(family.format_rows([r for r in rows if r["mechanism"] == m.name]), flush=True)
    text = family.markdown_summary(rows)
    print(text)
    if args.json:       # markdown_summary(json.load(...)) redraws the table from these rows
        Path(args.json).write_text(json.dumps(rows, indent=1, default=float))
    _markdown(args, text)
    return 0


def cmd_clearance_chaos(args):
    from ..validation.bench import clearance_chaos as cc
    if args.benettin_table:
        if args.benettin_table not in cc.TABLE_SOURCES:
            raise FlexchaosError(f"--benettin-table {args.benettin_table!r}: one of {', '.join(cc.TABLE_SOURCES)}")
        res = cc.benettin_table_run(args.benettin_table, n_rev=args.revs,
                                    progress=lambda m: print(m, file=sys.stderr, flush=True))
        if args.json:
            Path(args.json).parent.mkdir(parents=True, exist_ok=True)
            Path(args.json).write_text(json.dumps(res, indent=1, default=float))
        text = cc.format_benettin_table(res["rows"])
        print(text)
        _markdown(args, text)
        return 0
    if args.from_json:
        rows = []
        for f in args.from_json:
            try:
                rows += json.loads(Path(f).read_text())["rows"]
            except (OSError, ValueError, KeyError, TypeError) as exc:
                raise FlexchaosError(f"{f}: not a --benettin-table file ({exc})") from None
        text = cc.format_benettin_table(rows)
        print(text)
        _markdown(args, text)
        return 0
    cc.full_study(Path(args.out), bifurcation=not args.skip_bifurcation)
    return 0


def cmd_clearance_compare(args):
    from ..validation.bench import clearance_compare as ccmp
    text, ok = ccmp.report_text(args.bench_json)
    print(text)
    print("\nevery comparison within its tolerance" if ok else "\nsome comparisons are OUTSIDE their tolerance (above)")
    _markdown(args, text)
    return 0


def register(sub):
    st = sub.add_parser("study", help="the project's studies: the robot with a clearance, the generated family, "
                                      "the clearance benchmark's indicators and tables")
    ss = st.add_subparsers(dest="study", metavar="STUDY")
    ss.required = True

    p = ss.add_parser("robot-clearance", help="the paper's robot with a clearance joint: load boundary and fe's map")
    p.add_argument("--joints", nargs="+", default=["E", "C"], help="pins of the robot (default: E C)")
    p.add_argument("--radials", nargs="+", type=float, default=[5e-5, 2e-4],
                   help="clearances [m] (default 5e-5 2e-4; 0.1 mm: the paper preset's points)")
    p.add_argument("--omegas", nargs="+", type=float, default=None, help="speeds [rad/s] (default: the map's)")
    p.add_argument("--boundary-only", action="store_true", help="the cheap load boundary, no fe runs")
    p.add_argument("--cached-only", action="store_true", help="only the map points already computed in --out")
    p.add_argument("--step-check", action="store_true", help="also fe's statistics against dt at a rattling point")
    p.add_argument("--engines", action="store_true", help="also every installed backend on the robot with a "
                                                           "clearance (0.05 s from rest; exudyn and mujoco take minutes)")
    p.add_argument("--reuse", action="store_true", help="the step check and engine rows of the last run in --out")
    p.add_argument("--jobs", type=int, default=1, help="local worker processes for the map (default 1)")
    p.add_argument("--out", default="out/robot_clearance", help="output folder (default out/robot_clearance)")
    p.add_argument("--markdown", metavar="FILE", help="also write the generated tables (Markdown) to FILE")
    p.set_defaults(func=cmd_robot_clearance)

    p = ss.add_parser("family", help="generated four-bars, slider-cranks and serial arms on every backend")
    p.add_argument("--seed", type=int, default=0, help="random seed of the family (default 0)")
    p.add_argument("--n", type=int, default=10, help="number of mechanisms (cycling through the kinds; default 10)")
    p.add_argument("--backends", default="fe,fe+gs,exudyn,mujoco", help="variants (default fe,fe+gs,exudyn,mujoco)")
    p.add_argument("--t-end", type=float, default=0.25, help="length of each response run [s] (default 0.25)")
    p.add_argument("--large", action="store_true",
                   help="the large-deflection set instead (each over its own two or more revolutions; --seed, --n "
                        "and --t-end do not apply)")
    p.add_argument("--json", help="also write the rows to this file")
    p.add_argument("--markdown", metavar="FILE", help="also write the summary table (Markdown) to FILE")
    p.set_defaults(func=cmd_family)

    p = ss.add_parser("clearance-chaos", help="every chaos indicator on the clearance benchmark's controls, or the "
                                              "Benettin table of one source")
    p.add_argument("--out", default="out/clearance_chaos", help="output folder of the full study")
    p.add_argument("--skip-bifurcation", action="store_true", help="the full study without its bifurcation diagram")
    p.add_argument("--benettin-table", metavar="SOURCE",
                   help="only the Benettin table of SOURCE (reference, fe, mujoco or exudyn), its rows to --json")
    p.add_argument("--revs", type=int, default=None,
                   help="revolutions per row of --benettin-table (default: 200, the bench's Benettin)")
    p.add_argument("--json", default=None, help="file for --benettin-table's rows (default: print only)")
    p.add_argument("--from-json", nargs="+", metavar="JSON", help="print the table of these --benettin-table files")
    p.add_argument("--markdown", metavar="FILE", help="also write the table (Markdown) to FILE")
    p.set_defaults(func=cmd_clearance_chaos)

    p = ss.add_parser("clearance-compare", help="the clearance benchmark's cross-backend tables from its JSON")
    p.add_argument("bench_json", nargs="+", help="bench.json of `flexchaos bench --case clearance_slider_crank` "
                                                 "(several: one run per backend)")
    p.add_argument("--markdown", metavar="FILE", help="also write the tables (Markdown) to FILE")
    p.set_defaults(func=cmd_clearance_compare)
