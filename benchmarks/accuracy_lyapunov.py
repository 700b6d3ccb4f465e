"""Accuracy of the largest-exponent estimators on systems with known exponents.

    python benchmarks/accuracy_lyapunov.py                  # print the tables (20 records per row)
    python benchmarks/accuracy_lyapunov.py --write-docs     # and put them into docs/analysis.md
    python benchmarks/accuracy_lyapunov.py --systems logistic,henon   # only these rows (exploring)

Rows: the logistic and Hénon maps, the Lorenz flow at two parameter sets, two spiral-type flows
(Rössler, Sprott's jerk flow), a hyperchaotic flow (Rössler 1979), each clean and with 1 % and
5 % observational noise (Gaussian, standard deviation a fraction of the series'), x observed,
at Rosenstein's lengths (N = 500 for the maps, 5000 for the flows). Each row is the mean over
``--realisations`` records (20 by default; other initial conditions for the maps, disjoint
stretches of one trajectory for the flows, independent noise), with the scatter and the standard
error of the mean (with 5 records, until 2026-12-17, a row's mean moved by up to 12 points between
record sets: the classic Rössler at 5 % noise read -13 % on five records and -22 % on twenty); the
reference is the exponent from the equations (QR on the variational equations for the flows,
ln 2 and the long Benettin value for the maps), recomputed here. Targets (issue 10): maps within
10 %, flows within 15 %, noisy variants within 25 %, and the divergence verdict true on every
chaotic row and false on the regular controls. Held-out rows (other observables, Rössler at
c = 10) are shown below the table with the same columns but no target. Beside them: the same
records' local-Jacobian exponent (``jacobian=True``), the clean flows with
``distance="transverse"``, every row again with the noise option that applies to it
(``denoise="auto"`` on maps, ``prefilter="auto"`` on flows), the regular controls (the noisy ones
drawn once per record), and linear stochastic series (red noise, a noise-driven oscillator, a
random walk) with the surrogate test beside the verdict.
"""

from __future__ import annotations

import argparse
import functools
import math
import re
import sys
import time
from pathlib import Path

import numpy as np

from flexchaos.analysis import testsystems as ts
from flexchaos.analysis._util import AnalysisInputError
from flexchaos.analysis.benettin import benettin_lle
from flexchaos.analysis.rosenstein import lyapunov_rosenstein
from flexchaos.analysis.surrogates import surrogate_test
from flexchaos.analysis.sweep import make_executor

DOCS = Path(__file__).resolve().parents[1] / "docs" / "analysis.md"
BEGIN, END = "<!-- accuracy-table:begin -->", "<!-- accuracy-table:end -->"
TARGET = {"map": 0.10, "flow": 0.15, "noisy": 0.25}
NOISE = (0.0, 0.01, 0.05)
MAPS = ("logistic", "henon")


def _say(msg):
    print(msg, file=sys.stderr, flush=True)


#: where the work runs: this process (--jobs 1) or local worker processes (analysis.sweep's)
_EX = make_executor(1)


def _submit(fn, *args, **kw):
    """``fn(*args, **kw)`` on the executor; ``.result()`` gives its value."""
    return _EX.submit(functools.partial(fn, *args, **kw))


def references(t_scale: float = 1.0, batches: int = 8, only=None) -> dict:
    """Largest exponents from the equations (recomputed; printed beside the stored ones): the
    mean of ``batches`` QR runs from points spread over the attractor, with its standard error.
    ``only``: the systems to compute (default all)."""
    ref = {"logistic": math.log(2.0)}
    henon = _submit(benettin_lle, ts.HenonMap(), renorm_interval=1, n_renorm=100_000, t_transient=100, seed=0) \
        if only is None or "henon" in only else None
    names = [n for n in ts.FLOWS if only is None or n in only]
    t0 = time.perf_counter()
    plan, starts = {}, {}
    for name in names:
        t_total = (8000.0 if ts.FLOWS[name].kind == "Lorenz-type" else 20000.0) * t_scale
        # The batches are consecutive, non-overlapping stretches of one long trajectory (batch
        # means). Starts a few samples apart would be the same numerical trajectory shifted by
        # those samples (the RK4 map is deterministic), so their spread would not be a standard
        # error: that made 8 batches of Lorenz look like 0.9119 +- 0.0007.
        plan[name] = (t_total, t_total / batches)
        starts[name] = _submit(ts.flow_series, name, batches, t_total / batches + 30.0, full=True)
    runs = {name: [_submit(ts.flow_lyapunov_spectrum, name, t_total=plan[name][1], t_transient=10.0, x0=x0)
                   for x0 in starts[name].result()] for name in names}
    for name in names:
        fl = ts.FLOWS[name]
        vals = np.array([f.result()[0] for f in runs[name]])
        ref[name] = float(vals.mean())
        ref[name + "_stderr"] = float(vals.std(ddof=1) / np.sqrt(batches))
        _say(f"reference {name}: {ref[name]:.4f} +- {ref[name + '_stderr']:.4f} (stored {fl.reference}, "
             f"literature {fl.literature}; {plan[name][0]:g} time units; {time.perf_counter() - t0:.0f} s so far)")
    if henon is not None:
        ref["henon"] = henon.result().exponent
    return ref


#: time between the end of one flow record and the start of the next [time units]
RECORD_GAP = 37.0


def records(system: str, n_real: int, n: int | None = None) -> list[np.ndarray]:
    """The ``n_real`` records of a system (all state components for a flow). Maps: other
    initial conditions. Flows: disjoint stretches of one trajectory, ``RECORD_GAP`` time units
    apart (several Lyapunov times, so the records are as good as independent), cut from one
    integration: the same bytes as integrating each record's start afresh (the same RK4 steps
    from the same state), at a cost linear in ``n_real``. Until 2026-12-16 the flow records
    started 37 time units apart, so at dt = 0.1 (records of 500 time units) the five overlapped:
    one trajectory of 650 time units, and their scatter was no scatter between records."""
    n = n or (500 if system in MAPS else 5000)
    if system == "logistic":
        return [ts.logistic_series(n, x0=0.1013 + 0.0371 * (s % 20) + 0.0017 * (s // 20)) for s in range(n_real)]
    if system == "henon":
        return [ts.henon_series(n, x0=(0.1 + 0.02 * (s % 20), 0.1 + 0.01 * (s // 20))) for s in range(n_real)]
    fl = ts.FLOWS[system]
    stride = n + int(round(RECORD_GAP / fl.dt))
    x = ts.flow_series(system, (n_real - 1) * stride + n, transient=fl.transient, full=True)
    return [x[k * stride:k * stride + n] for k in range(n_real)]


_RECORDS: dict = {}


def prefetch_records(systems, n_real: int) -> None:
    """Start every system's integration on the executor (the records are cached for the tables)."""
    for system in systems:
        if system not in _RECORDS:
            _RECORDS[system] = _submit(records, system, n_real)


def _series(system: str, seed: int, component: int = 0):
    """Record ``seed`` of a system, the observed component: (x, dt)."""
    x = _RECORDS[system].result()[seed]
    if system in MAPS:
        return x, 1.0
    return x[:, component], ts.FLOWS[system].dt


def _estimate(x, dt, noise, rng, **kw):
    """A future of (mle, verdict, mle_jacobian) of one record (the noise is drawn here, in order)."""
    if noise:
        x = x + noise * x.std() * rng.standard_normal(x.size)
    return _submit(_estimate_one, x, dt, **kw)


def _estimate_one(x, dt, **kw):
    r = lyapunov_rosenstein(x, dt, jacobian=True, **kw)
    return r.mle, r.exponential_divergence, r.mle_jacobian, r.mle_line, r.parameters["fit_model"] == "line + offset"


#: the noise options, each where its "auto" applies: Schreiber's noise reduction on the maps, the
#: Savitzky-Golay prefilter on the flows
NOISE_OPTIONS = {"map": {"denoise": "auto"}, "flow": {"prefilter": "auto"}}


def chaotic_rows(ref: dict, n_real: int, systems=None, components=(0,), noises=NOISE, options=False,
                 **kw) -> list[dict]:
    """Rows of the table; ``options=True``: with the noise option that applies to the system
    (``NOISE_OPTIONS``)."""
    pending = []
    systems = [*MAPS, *ts.FLOWS] if systems is None else systems
    for system in systems:
        kind = "map" if system in MAPS else "flow"
        kw_s = {**kw, **NOISE_OPTIONS[kind]} if options else kw
        for comp in components:
            recs = [_series(system, s, comp) for s in range(n_real)]
            for noise in noises:
                rng = np.random.default_rng(1000 + int(noise * 1000))
                pending.append((system, kind, comp, noise, recs, [_estimate(x, dt, noise, rng, **kw_s) for x, dt in recs]))
    rows = []
    for system, kind, comp, noise, recs, futures in pending:
        est = [f.result() for f in futures]
        mle = np.array([e[0] for e in est])
        jac = np.array([e[2] for e in est])
        line = np.array([e[3] for e in est])
        rows.append({"system": system, "component": "xyzw"[comp], "noise": noise,
                     "kind": "noisy" if noise else kind, "ref": ref[system],
                     "ref_se": ref.get(system + "_stderr"),
                     "mean": float(mle.mean()), "sd": float(mle.std(ddof=1)) if mle.size > 1 else 0.0,
                     "first": float(mle[0]), "diverging": int(sum(e[1] for e in est)),
                     "n": len(est), "N": recs[0][0].size, "dt": recs[0][1],
                     "jac_mean": float(jac.mean()), "jac_sd": float(jac.std(ddof=1)) if jac.size > 1 else 0.0,
                     "line_mean": float(line.mean()), "offset_fits": int(sum(e[4] for e in est))})
        _say(f"{system} {rows[-1]['component']} noise {noise:.0%}: mean {rows[-1]['mean']:.4f} "
             f"(ref {ref[system]:.4f}, {rows[-1]['mean'] / ref[system] - 1:+.1%})")
    return rows


def _regular_one(x, step):
    r = lyapunov_rosenstein(x, step, jacobian=True)
    o = lyapunov_rosenstein(x, step, prefilter="auto", denoise="auto")
    return r.mle, r.verdict_rise, r.exponential_divergence, r.mle_jacobian, o.verdict_rise, \
        o.exponential_divergence


def regular_rows(n_real: int = 1) -> list[dict]:
    """The regular controls; the two with noise drawn ``n_real`` times (seeds 7, 8, ...)."""
    n, dt = 5000, 0.01
    cases = {**ts.regular_controls(n, dt), "logistic r = 3.55 (period 8, N = 2000)": ts.logistic_series(2000, r=3.55)}
    noisy = [name for name in cases if "noise" in name]
    draws = {name: [cases[name]] for name in cases}
    for k in range(1, n_real):
        again = ts.regular_controls(n, dt, seed=7 + k)
        for name in noisy:
            draws[name].append(again[name])
    pending = {name: [_submit(_regular_one, x, 1.0 if "logistic" in name else dt) for x in xs]
               for name, xs in draws.items()}
    out = []
    for name, futures in pending.items():
        est = [f.result() for f in futures]
        col = lambda k: np.array([e[k] for e in est], float)      # noqa: E731
        out.append({"system": name, "n": len(est), "mle": float(np.mean(col(0))), "rise": float(np.max(col(1))),
                    "diverging": int(sum(e[2] for e in est)), "jacobian": float(np.mean(col(3))),
                    "rise_options": float(np.max(col(4))), "diverging_options": int(sum(e[5] for e in est))})
    return out


#: the surrogate test of the stochastic table: IAAFT null (a linear Gaussian process), 39
#: surrogates, one-sided at 5 %: under the null about 1 record in 20 is rejected by chance
SURROGATES = {"null": "iaaft", "n_surrogates": 39, "alpha": 0.05}


def _stochastic_one(x, dt, seed):
    """(rise, verdict, verdict with the noise options, null rejected, refusals) of one series; an
    estimate the estimator refuses (a record too short for its mean period once prefiltered: red
    noise's mean period is long) has no verdict of divergence and is counted as refused."""
    def verdict(**kw):
        try:
            r = lyapunov_rosenstein(x, dt, **kw)
        except AnalysisInputError:
            return float("nan"), False, 1
        return r.verdict_rise, r.exponential_divergence, 0
    rise, div, ref0 = verdict()
    _, div_o, ref1 = verdict(prefilter="auto", denoise="auto")
    s = surrogate_test(x, seed=seed, **SURROGATES)
    return rise, div, div_o, s.rejected, ref0 + ref1


def stochastic_rows(n_real: int, chaotic=("rossler", "rossler_classic", "sprott_jerk", "lorenz", "lorenz_wolf",
                                           "rossler_hyper"), noise: float = 0.05) -> list[dict]:
    """Linear stochastic series (``ts.stochastic_controls``, ``n_real`` draws each) and, for
    contrast, the chaotic flows' records at ``noise``: the divergence verdict and the surrogate
    test on each."""
    pending = {}
    for k in range(n_real):
        for name, x in ts.stochastic_controls(5000, seed=k).items():
            pending.setdefault((name, "stochastic"), []).append(_submit(_stochastic_one, x, 1.0, k))
    for system in chaotic:
        rng = np.random.default_rng(3000 + int(noise * 1000))
        for k in range(n_real):
            x, dt = _series(system, k)
            x = x + noise * x.std() * rng.standard_normal(x.size)
            pending.setdefault((system, "chaotic"), []).append(_submit(_stochastic_one, x, dt, k))
    out = []
    for (name, kind), futures in pending.items():
        est = [f.result() for f in futures]
        out.append({"system": name, "kind": kind, "n": len(est), "rise": float(np.nanmax([e[0] for e in est])),
                    "diverging": int(sum(e[1] for e in est)), "diverging_options": int(sum(e[2] for e in est)),
                    "rejected": int(sum(e[3] for e in est)), "refused": int(sum(e[4] for e in est))})
    return out


def _name(row):
    fl = ts.FLOWS.get(row["system"])
    if fl is None:
        return {"logistic": "logistic r = 4", "henon": "Hénon a = 1.4, b = 0.3"}[row["system"]]
    p = ", ".join(f"{k} = {v:g}" for k, v in fl.params.items())
    return f"{row['system'].replace('_', ' ')} ({fl.kind}; {p})"


def _se(row) -> float:
    """Standard error of a row's mean, relative to its reference."""
    return row["sd"] / math.sqrt(row["n"]) / row["ref"] if row["n"] > 1 else float("nan")


def _count(k: int, n: int) -> str:
    """``k/n`` records with the verdict divergent (a regular control's must be 0: bold otherwise)."""
    text = f"{k}/{n}" if n > 1 else ("yes" if k else "no")
    return f"**{text}**" if k else text


def format_tables(rows, held_out, regular, transverse=None, prefiltered=None, stochastic=None) -> str:
    lines = ["| system | observed | noise | N | reference (± s.e.) | mean ± sd (n) | error of the mean (± s.e.) | target | "
             "verdict divergent | inside | offset fits | straight line only (error) |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    n_in = 0
    for r in rows:
        err = r["mean"] / r["ref"] - 1
        tgt = TARGET[r["kind"]]
        ok = abs(err) <= tgt and r["diverging"] == r["n"]
        n_in += ok
        se = r.get("ref_se")
        lines.append(f"| {_name(r)} | {r['component']} | {r['noise']:.0%} | {r['N']} | {r['ref']:.4f}"
                     f"{'' if not se else f' ± {se:.4f}'} | "
                     f"{r['mean']:.4f} ± {r['sd']:.4f} ({r['n']}) | {err:+.1%} ± {_se(r):.1%} | {tgt:.0%} | "
                     f"{r['diverging']}/{r['n']} | {'yes' if ok else '**no**'} | {r['offset_fits']}/{r['n']} | "
                     f"{r['line_mean']:.4f} ({r['line_mean'] / r['ref'] - 1:+.1%}) |")
    lines.append("")
    lines.append(f"{n_in} of {len(rows)} rows inside their target. \"offset fits\": records on which the default "
                 "`fit=\"auto\"` fitted line + offset (the curve bent upward); the last column is Rosenstein's "
                 "straight line (`fit=\"line\"`, `mle_line`) on the same records.")
    lines += ["", "The same records, the exponent from local linear maps on the same embedding (`jacobian=True`, "
              "`mle_jacobian`; Sano & Sawada 1985), a cross-check with no verdict of its own:", "",
              "| system | noise | Rosenstein (error) | local Jacobian: mean ± sd (error) | inside |", "|---|---|---|---|---|"]
    n_jac = 0
    for r in rows:
        err = r["jac_mean"] / r["ref"] - 1
        ok = abs(err) <= TARGET[r["kind"]]
        n_jac += ok
        lines.append(f"| {_name(r)} | {r['noise']:.0%} | {r['mean']:.4f} ({r['mean'] / r['ref'] - 1:+.1%}) | "
                     f"{r['jac_mean']:.4f} ± {r['jac_sd']:.4f} ({err:+.1%}) | {'yes' if ok else '**no**'} |")
    lines += ["", f"{n_jac} of {len(rows)} rows inside their target with the local Jacobian estimate."]
    if transverse:
        lines += ["", "The same clean flow rows with `distance=\"transverse\"` (the separation's component "
                  "along the flow removed):", "",
                  "| system | full distance (error) | transverse (error) |", "|---|---|---|"]
        for r, t in zip([r for r in rows if r["kind"] == "flow"], transverse):
            lines.append(f"| {_name(r)} | {r['mean']:.4f} ({r['mean'] / r['ref'] - 1:+.1%}) | "
                         f"{t['mean']:.4f} ({t['mean'] / t['ref'] - 1:+.1%}) |")
    if prefiltered:
        with_opt = {(p["system"], p["noise"]): p for p in prefiltered}
        shown = [r for r in rows if (r["system"], r["noise"]) in with_opt]
        lines += ["", "The same rows with the noise option that applies: `denoise=\"auto\"` on the maps (Schreiber's "
                  "simple nonlinear noise reduction, the noise level estimated from the data) and "
                  "`prefilter=\"auto\"` on the flows (a Savitzky-Golay FIR filter over a fifth of the mean period):", "",
                  "| system | noise | option | default (error) | with the option: mean ± sd (error) | verdict divergent | inside |",
                  "|---|---|---|---|---|---|---|"]
        n_pf = n_def = 0
        for r in shown:
            p = with_opt[(r["system"], r["noise"])]
            err = p["mean"] / p["ref"] - 1
            tgt = TARGET[r["kind"]]
            ok = abs(err) <= tgt and p["diverging"] == p["n"]
            n_pf += ok
            n_def += abs(r["mean"] / r["ref"] - 1) <= tgt and r["diverging"] == r["n"]
            opt = "denoise" if r["system"] in MAPS else "prefilter"
            lines.append(f"| {_name(r)} | {r['noise']:.0%} | {opt} | {r['mean']:.4f} ({r['mean'] / r['ref'] - 1:+.1%}) | "
                         f"{p['mean']:.4f} ± {p['sd']:.4f} ({err:+.1%} ± {_se(p):.1%}) | {p['diverging']}/{p['n']} | "
                         f"{'yes' if ok else '**no**'} |")
        lines += ["", f"{n_pf} of {len(shown)} rows inside their target with the option ({n_def} without)."]
    if held_out:
        lines += ["", "Held-out rows (no target; how far the recipe carries):", "",
                  "| system | observed | noise | reference | mean ± sd (n) | error | verdict divergent |",
                  "|---|---|---|---|---|---|---|"]
        for r in held_out:
            lines.append(f"| {_name(r)} | {r['component']} | {r['noise']:.0%} | {r['ref']:.4f} | "
                         f"{r['mean']:.4f} ± {r['sd']:.4f} ({r['n']}) | {r['mean'] / r['ref'] - 1:+.1%} | "
                         f"{r['diverging']}/{r['n']} |")
    n_draws = max(r["n"] for r in regular)
    lines += ["", "Regular controls (N = 5000, dt = 0.01; the two with noise drawn "
              f"{n_draws} times): the verdict must be false, also with "
              "`prefilter=\"auto\", denoise=\"auto\"`. The rises are those the verdict judged (`verdict_rise`).", "",
              "| signal | slope [1/s] | largest rise [e-folds] | verdict divergent | with the noise options: largest rise, "
              "verdict | local Jacobian [1/s] |", "|---|---|---|---|---|---|"]
    for r in regular:
        mle = "—" if not np.isfinite(r["mle"]) else f"{r['mle']:.3f}"
        rise = "—" if not np.isfinite(r["rise"]) else f"{r['rise']:.2f}"
        ro = "—" if not np.isfinite(r["rise_options"]) else f"{r['rise_options']:.2f}"
        lines.append(f"| {r['system']} | {mle} | {rise} | {_count(r['diverging'], r['n'])} | "
                     f"{ro}, {_count(r['diverging_options'], r['n'])} | "
                     f"{'—' if not np.isfinite(r['jacobian']) else format(r['jacobian'], '.3f')} |")
    if stochastic:
        lines += ["", "Linear stochastic series (N = 5000, unit sampling interval; "
                  f"{stochastic[0]['n']} draws each) and, for contrast, the chaotic flows' records at 5 % noise: "
                  "the divergence verdict, and the surrogate test against a linear Gaussian process "
                  f"(`surrogate_test`, IAAFT, {SURROGATES['n_surrogates']} surrogates, one-sided at "
                  f"{SURROGATES['alpha']:.0%}: under the null about one record in 20 is rejected by chance). The rise is "
                  "the one the verdict judged (`verdict_rise`), without the noise options.", "",
                  "| series | largest rise [e-folds] | verdict divergent | with the noise options | "
                  "linear Gaussian null rejected |", "|---|---|---|---|---|"]
        for r in stochastic:
            name = r["system"] if r["kind"] == "stochastic" else f"{_name(r)}, 5 % noise (chaotic)"
            refused = f" ({r['refused']} refused: too short once prefiltered)" if r["refused"] else ""
            lines.append(f"| {name} | {r['rise']:.2f} | {r['diverging']}/{r['n']} | "
                         f"{r['diverging_options']}/{r['n']}{refused} | {r['rejected']}/{r['n']} |")
    return "\n".join(lines)


def write_docs(table: str, header: str) -> None:
    text = DOCS.read_text()
    block = f"{BEGIN}\n{header}\n\n{table}\n{END}"
    if BEGIN in text:
        text = re.sub(re.escape(BEGIN) + ".*?" + re.escape(END), lambda _: block, text, flags=re.S)
    else:
        raise SystemExit(f"{DOCS}: no {BEGIN} ... {END} markers to write between")
    DOCS.write_text(text)
    _say(f"wrote the table into {DOCS}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--realisations", type=int, default=20,
                    help="records per row (default 20: the error of a row's mean is then about a fifth of one record's scatter)")
    ap.add_argument("--write-docs", action="store_true")
    ap.add_argument("--fast", action="store_true", help="shorter references and 3 realisations (a look, not the docs)")
    ap.add_argument("--jobs", type=int, default=1, help="local worker processes (default 1: this process)")
    ap.add_argument("--systems", help="comma-separated systems (logistic, henon, " + ", ".join(ts.FLOWS)
                    + "): only their rows, for exploring (not with --write-docs)")
    args = ap.parse_args(argv)
    n_real = 3 if args.fast else args.realisations
    systems = None
    if args.systems:
        systems = args.systems.split(",")
        bad = [s for s in systems if s not in (*MAPS, *ts.FLOWS)]
        if bad or args.write_docs:
            raise SystemExit(f"--systems: unknown {bad}" if bad else "--systems gives part of the table; "
                             "--write-docs needs all of it")
    global _EX
    _EX = make_executor(args.jobs)
    t0 = time.perf_counter()
    prefetch_records(systems or [*MAPS, *ts.FLOWS], n_real)
    ref = references(0.3 if args.fast else 1.0, only=systems)
    flows = [s for s in (systems or ts.FLOWS) if s in ts.FLOWS]
    rows = chaotic_rows(ref, n_real, systems=systems)
    transverse = chaotic_rows(ref, n_real, systems=flows, noises=(0.0,), distance="transverse")
    with_options = (chaotic_rows(ref, n_real, systems=[s for s in MAPS if s in (systems or MAPS)], options=True)
                    + chaotic_rows(ref, n_real, systems=flows, noises=NOISE[1:], options=True))
    held = chaotic_rows(ref, n_real, systems=[s for s in ("rossler", "rossler_classic", "lorenz")
                                              if s in (systems or ts.FLOWS)], components=(1, 2), noises=(0.0,)) \
        if (systems is None or flows) else []
    table = format_tables(rows, held, regular_rows(n_real), transverse, with_options,
                          stochastic_rows(n_real, chaotic=flows) if flows else None)
    header = (f"Generated by `python benchmarks/accuracy_lyapunov.py --write-docs` "
              f"({n_real} records per row, {args.jobs} process{'es' if args.jobs > 1 else ''}, "
              f"{time.perf_counter() - t0:.0f} s).")
    print(header)
    print()
    print(table)
    if args.write_docs:
        write_docs(table, header)
    _EX.close()


if __name__ == "__main__":
    main()
