"""The clearance slider-crank across backends: the bench's measured rows and the cross-backend
statistics (issue 13), from a ``flexchaos bench --case clearance_slider_crank`` run.

    python -m flexchaos.validation.bench.clearance_compare out/bench/bench.json            # print
    python -m flexchaos.validation.bench.clearance_compare out/bench/bench.json --write-docs

reads the bench's ``bench.json`` (every backend's indicators and long-record statistics, the
reference's values), recomputes the reference's long-record statistics (its Poincaré histogram
is not in the bench's records; a few seconds), and prints, or writes between the markers of
docs/bench.md:

* the indicators per backend and configuration (``mle_benettin`` with its standard error,
  ``zero_one_K``, ``mle_rosenstein``, the surrogate test), as the bench recorded them;
* the largest exponents against each other (``clearance_mle_across_backends``, 25 %);
* the statistics of the long records (impacts per revolution, share in contact, mean normal
  force, quantiles of the impacts' approach velocities and peak forces, the Poincaré map's
  occupation as the total variation between two records' histograms) of each backend against
  the reference and fe against mujoco, each with its tolerance from validation/tolerances.py.

Trajectories are not compared: two integrations of a chaotic mechanism part within a few
revolutions (the exponent doubles a separation in about 1.7 ms)."""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

from ..tolerances import TOLERANCES

CASE = "clearance_slider_crank"
CONFIGS = (("", "c = 0.5 mm (chaotic)"), ("_periodic", "c = 0.05 mm (periodic)"))
#: statistics compared, with their tolerance key
STATS = (("impacts_per_rev", "impacts per revolution", "clearance_long_impacts_per_rev", "{:.2f}"),
         ("contact_share", "share of samples in contact", "clearance_long_contact_share", "{:.3f}"),
         ("mean_force", "mean normal force [N]", "clearance_long_mean_force", "{:.0f}"),
         ("impact_velocity_p10", "approach velocity, 10 % [m/s]", "clearance_long_impact_velocity", "{:.3f}"),
         ("impact_velocity_p50", "approach velocity, median [m/s]", "clearance_long_impact_velocity", "{:.3f}"),
         ("impact_velocity_p90", "approach velocity, 90 % [m/s]", "clearance_long_impact_velocity", "{:.3f}"),
         ("peak_force_p50", "peak force, median [N]", "clearance_long_peak_force", "{:.0f}"),
         ("peak_force_p90", "peak force, 90 % [N]", "clearance_long_peak_force", "{:.0f}"),
         ("peak_force_max", "peak force, largest [N]", "clearance_long_peak_force_max", "{:.0f}"))


def load(*paths) -> dict:
    """The bench's clearance case from one or more ``bench.json`` (e.g. one run per backend):
    ``backends`` {backend: {"values", "notes", "wall_s"}}, the reference's values (from the
    records; the same in every file) and the skipped or failed backends with their reason."""
    out, missing, ref = {}, {}, {}
    for path in paths:
        data = json.loads(Path(path).read_text())
        runs = data["runs"].get(CASE)
        if runs is None:
            raise SystemExit(f"{path}: no {CASE} runs (run `flexchaos bench --case clearance_slider_crank`)")
        for r in runs:
            if r["skipped"] or r["failed"]:
                missing[r["backend"]] = ("skipped: " + r["skipped"]) if r["skipped"] else ("FAILED: " + r["failed"])
            elif r["backend"] in out:                     # another configuration of the same backend
                prev = out[r["backend"]]
                prev["values"].update(r["values"])
                prev["notes"].update(r["notes"])
                prev["wall_s"] = (prev["wall_s"] or 0) + (r["wall_s"] or 0)
            else:
                out[r["backend"]] = {"values": dict(r["values"]), "notes": dict(r["notes"]), "wall_s": r["wall_s"]}
        ref = ref or {rec["quantity"]: rec["reference"] for rec in data["records"]
                      if rec["case"] == CASE and rec["quantity"]}
    return {"reference_values": ref, "backends": out, "missing": missing}


def reference_statistics(settings=None) -> dict:
    """The reference's long-record statistics per configuration suffix (as the bench's sources)."""
    from . import clearance_chaos as cc
    s = cc.Settings() if settings is None else settings
    n = max(s.strobe, s.dense, math.ceil(s.surrogate_points / s.surrogate_per_rev))
    out = {}
    for suffix, cfg in (("", cc.CHAOTIC), ("_periodic", cc.PERIODIC)):
        src = cc.ReferenceSource(cfg)
        out[suffix] = cc.long_statistics(src.sampled(s.transient, n, s.dense_per_rev), src.radial, src.period,
                                         s.dense_per_rev)
    return out


def _rel(a, b):
    return None if a is None or b is None or b == 0 else a / b - 1.0


def check(key, value, reference) -> tuple[str, bool | None]:
    """(the difference as text, passed) of ``value`` against ``reference`` under TOLERANCES[key]."""
    if value is None or reference is None:
        return "–", None
    tol = TOLERANCES[key]
    if tol.rel is not None:
        if reference == 0:
            return ("0 = 0", True) if value == 0 else ("–", None)
        return f"{value / reference - 1:+.1%}", bool(tol.passed(value, reference))
    return f"{value - reference:+.3f}", bool(tol.passed(value, reference))


def tables(bench: dict, ref_stats: dict) -> tuple[str, bool]:
    """The markdown of the two tables and the sentences under them; whether every check passed."""
    from . import clearance_chaos as cc
    B = bench["backends"]
    names = [b for b in ("fe", "exudyn", "mujoco") if b in B]
    ok_all = True
    lines = ["Indicators (1000 revolutions after 100 for the 0-1 test and the statistics, Benettin 200 after 100 "
             "renormalised every T/4 with d0 = 1e-8, Rosenstein on the journal path over 150; the same "
             "settings on every source): the reference's values are the bench's reference row (its standard "
             "errors and surrogate tests: the controls' table above).", "",
             "| configuration | source | Benettin [1/s] | 0-1 K | Rosenstein [1/s] | surrogate (pps) | wall [s] |",
             "|---|---|---|---|---|---|---|"]
    rv = bench["reference_values"]
    for suffix, label in CONFIGS:
        def fmt(x, f="{:.0f}"):
            return "–" if x is None else f.format(x)
        lines.append(f"| {label} | reference | {fmt(rv.get('mle_benettin' + suffix))} | "
                     f"{fmt(rv.get('zero_one_K' + suffix), '{:.3f}')} | {fmt(rv.get('mle_rosenstein' + suffix))} | "
                     "(the controls' table) | |")
        for b in names:
            v, n = B[b]["values"], B[b]["notes"]
            if "statistics" + suffix not in n:
                lines.append(f"| {label} | {b} | not run | | | | |")
                continue
            stderr = re.search(r"stderr ([-0-9.e+]+)", n.get("mle_benettin" + suffix, ""))
            sur = re.search(r"p = ([0-9.e+-]+), rejected (\w+)", n.get("mle_benettin" + suffix, ""))
            zo = n.get("zero_one_K" + suffix, "").split(" (")[0]
            ros = n.get("mle_rosenstein" + suffix, "").split(":")[0]
            lines.append(f"| {label} | {b} | {fmt(v.get('mle_benettin' + suffix))}"
                         + (f" ± {float(stderr.group(1)):.0f}" if stderr else "")
                         + f" | {fmt(v.get('zero_one_K' + suffix), '{:.3f}')} ({zo}) | "
                         f"{fmt(v.get('mle_rosenstein' + suffix))} ({ros}) | "
                         + (f"p = {float(sur.group(1)):.3f}, rejected {sur.group(2)}" if sur else "–")
                         + f" | {fmt(n.get('wall_s' + suffix))} |")
    lines += ["", f"Largest exponents against each other (tolerance {TOLERANCES['clearance_mle_across_backends'].rel:.0%}, "
              "`clearance_mle_across_backends`):", ""]
    for suffix, label in CONFIGS:
        lam = {"reference": rv.get("mle_benettin" + suffix),
               **{b: B[b]["values"].get("mle_benettin" + suffix) for b in names if "statistics" + suffix in B[b]["notes"]}}
        pairs = []
        keys = list(lam)
        for i, a in enumerate(keys):
            for c in keys[i + 1:]:
                diff, ok = check("clearance_mle_across_backends", lam[c], lam[a])
                ok_all &= ok is not False
                pairs.append(f"{c} against {a} {diff} ({'within' if ok else 'OUTSIDE'})")
        lines.append(f"- {label}: " + "; ".join(pairs) + ".")
    # the periodic control at each source's own impact memory: a lasting contact keeps the v⁻ of
    # the impact that began it, and the exponent depends on it steeply (docs/bench.md)
    held = {b: B[b]["notes"].get("approach_held_periodic") for b in names}
    held = {b: v for b, v in held.items() if v}
    if held:
        ref_src = cc.ReferenceSource(cc.PERIODIC)
        ref_v = float(ref_src.system(cc.Settings().transient).approach_velocities()[0])
        parts = []
        for b, v in held.items():
            lam, se = cc.reference_at_approach(cc.PERIODIC, v)
            mine = B[b]["values"].get("mle_benettin_periodic")
            diff, ok = check("clearance_mle_across_backends", mine, lam)
            ok_all &= ok is not False
            parts.append(f"{b} holds v⁻ = {v:.4f} m/s ({v / ref_v - 1:+.1%}), the reference at that v⁻ gives "
                         f"{lam:.0f} ± {se:.0f} 1/s, {b} against it {diff} ({'within' if ok else 'OUTSIDE'})")
        lines.append(f"- {CONFIGS[1][1]}, each source at its own impact memory (the approach velocity v⁻ of the "
                     f"contact that began in the transient; the reference holds {ref_v:.4f} m/s, "
                     "`clearance_chaos.reference_at_approach`): " + "; ".join(parts) + ".")
    lines += ["", "Statistics of the long records (each backend against the reference, and fe against mujoco; "
              "tolerances from `validation/tolerances.py`, `clearance_long_*`):", ""]
    head = "| configuration | statistic | reference | " + " | ".join(names) + " | tolerance | " + \
        " | ".join(f"{b} vs reference" for b in names) + (" | fe vs mujoco |" if {"fe", "mujoco"} <= set(names) else " |")
    lines += [head, "|" + "---|" * (head.count("|") - 1)]
    for suffix, label in CONFIGS:
        rs = ref_stats[suffix]
        ran = [b for b in names if "statistics" + suffix in B[b]["notes"]]
        for key, what, tkey, f in STATS:
            vals = [B[b]["notes"]["statistics" + suffix].get(key) if b in ran else None for b in names]
            if rs.get(key) is None and all(v is None for v in vals):
                continue
            tol = TOLERANCES[tkey]
            cells = []
            for b, v in zip(names, vals):
                if b not in ran:
                    cells.append("not run")
                    continue
                d, ok = check(tkey, v, rs.get(key))
                ok_all &= ok is not False
                cells.append(d + ("" if ok is None else (" ok" if ok else " **outside**")))
            if {"fe", "mujoco"} <= set(names):
                d, ok = check(tkey, vals[names.index("fe")], vals[names.index("mujoco")])
                ok_all &= ok is not False
                cells.append(d + ("" if ok is None else (" ok" if ok else " **outside**")))
            vals = ["not run" if b not in ran else v for b, v in zip(names, vals)]
            fv = lambda x: "–" if x is None else (x if isinstance(x, str) else f.format(x))   # noqa: E731
            lines.append(f"| {label} | {what} | {fv(rs.get(key))} | " + " | ".join(fv(v) for v in vals)
                         + f" | {'±' + format(tol.rel, '.0%') if tol.rel is not None else '±' + str(tol.abs)} | "
                         + " | ".join(cells) + " |")
        # the Poincaré map's occupation: cells and the total variation between the histograms
        hist = {"reference": rs["poincare_histogram"],
                **{b: B[b]["notes"]["statistics" + suffix]["poincare_histogram"] for b in ran}}
        cells_n = {k: sum(x > 0 for row in h for x in row) for k, h in hist.items()}
        tv = []
        for b in names:
            if b not in ran:
                tv.append("not run")
                continue
            t = cc.total_variation(hist[b], hist["reference"])
            ok = t <= TOLERANCES["clearance_long_poincare_tv"].abs
            ok_all &= ok
            tv.append(f"{t:.3f}" + (" ok" if ok else " **outside**"))
        if {"fe", "mujoco"} <= set(ran):
            t = cc.total_variation(hist["fe"], hist["mujoco"])
            ok = t <= TOLERANCES["clearance_long_poincare_tv"].abs
            ok_all &= ok
            tv.append(f"{t:.3f}" + (" ok" if ok else " **outside**"))
        elif {"fe", "mujoco"} <= set(names):
            tv.append("–")
        halves = rs.get("poincare_halves_tv")
        lines.append(f"| {label} | Poincaré map: occupied cells; total variation between histograms | "
                     f"{cells_n['reference']} (its halves: TV {halves:.3f}) | "
                     + " | ".join(str(cells_n.get(b, "not run")) for b in names)
                     + f" | TV ≤ {TOLERANCES['clearance_long_poincare_tv'].abs} | " + " | ".join(tv) + " |")
    if bench["missing"]:
        lines += [""] + [f"- {b}: {why}" for b, why in bench["missing"].items()]
    return "\n".join(lines), ok_all


def report_text(paths) -> tuple[str, bool]:
    """The cross-backend tables of the bench's JSON files ``paths`` (one run per backend) and
    whether every comparison is within its tolerance (``flexchaos study clearance-compare``)."""
    bench = load(*paths)
    return tables(bench, reference_statistics())
