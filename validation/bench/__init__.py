"""``flexchaos bench``: classic flexible-multibody benchmarks on every backend.

Each case is a neutral model (``models/cantilever.yaml``, ``models/bench_*.yaml``), a quantity
extracted from the backends' ordinary outputs (``modes`` / ``simulate``), and a reference:

* ``cantilever``: f1..f3 vs Euler–Bernoulli (β_nL = 1.875104, 4.694091, 7.854757).
* ``rotating_beam``: chordwise λ1 at δ = 0, 2, 4, 6, 10 vs :mod:`.bench_reference` (cubic Hermite
  FE of the rotating-frame equation; agrees with Wright et al. 1982 to their 4 decimals). δ = 0
  from ``modes``; δ > 0 from the free vibration after a smooth spin-up to Ω (ramp 4δ/Ω₀,
  Ω₀ = √(EI/ρAL⁴)), fitted by a sinusoid of the hub-frame transverse tip deflection.
* ``spin_up``: minimum hub-frame transverse tip deflection and its time for ωs = 4, 6 rad/s vs
  the first-order (stiffened) model of Kane et al. 1987, solved in :mod:`.bench_reference`.
* ``slider_crank``: max |midpoint transverse deflection| / L over four revolutions vs a converged
  run of the nonlinear exudyn model (no literature value is used: labelled as such).
* ``clearance_slider_crank``: the rigid slider-crank of Flores & Ambrósio 2004 with the rod–slider
  clearance at its chaotic (c = 0.5 mm) and periodic (c = 0.05 mm) configuration: Benettin's and
  Rosenstein's exponents and the 0-1 test's K (``mle_benettin``, ``mle_rosenstein``,
  ``zero_one_K``, and the same with ``_periodic``) vs the independent ODE of
  :mod:`.clearance_reference` through the same estimators (:mod:`.clearance_chaos`).

``fe`` runs twice: as the paper's KED model and with ``geometric_stiffness=True`` (backend name
``fe+gs``). Every backend runs at a few discretisations (coarse to fine); the table reports the
finest, the work-precision figure all of them. A backend that cannot build a case (a declared
missing feature, :class:`~flexchaos.errors.UnsupportedFeature`, or a missing engine) is recorded
as skipped with the reason; a run that diverges is recorded with ``value = None`` and the time it
blew up; any other error is recorded as a failure with its message (never as a skip) and makes
``flexchaos bench`` exit with status 1.
"""

from __future__ import annotations

import json
import math
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...errors import BackendUnavailable, DivergenceError, FlexchaosError, UnsupportedFeature
from ...models.loader import load_model
from ...models.motion import plan_motion
from . import reference as ref

CASES = ("cantilever", "rotating_beam", "spin_up", "slider_crank", "clearance_slider_crank")
#: the cases ``flexchaos bench`` runs without ``--case``: the clearance case's chaos indicators need
#: some 2000 revolutions per configuration and backend (minutes on the reference, hours on fe), so
#: it runs when asked for
DEFAULT_CASES = CASES[:4]
BETA_L = (1.875104068711961, 4.694091132974175, 7.854757438237613)
DELTAS = (0, 2, 4, 6, 10)
SPIN_SPEEDS = (4.0, 6.0)

from .levels import CASE_LEVELS, LEVELS, SLIDER_CRANK_REFERENCE  # noqa: E402,F401  (the levels: levels.py)


def log(msg):
    print(f"bench: {msg}", file=sys.stderr, flush=True)


@dataclass
class Run:
    """One backend at one discretisation on one case: values per quantity and the wall time."""
    backend: str
    level: int
    options: dict
    values: dict = field(default_factory=dict)     # quantity -> value or None (diverged)
    notes: dict = field(default_factory=dict)
    wall_s: float = 0.0
    skipped: str | None = None     # a declared missing feature or engine
    failed: str | None = None      # any other error, with its message


def _create(backend, model, options):
    from ...backends import create
    return create("fe" if backend == "fe+gs" else backend, model, **options)


def _grid_dt(t_end, dt):
    """A step that divides t_end exactly (every backend samples t = k dt up to t_end)."""
    return t_end / max(1, round(t_end / dt))


def _hub_transverse(ds):
    """Elastic tip displacement normal to the rigid beam line (hub frame), from a response."""
    th = np.arctan2(ds.rigid_y.values, ds.rigid_x.values)
    return -np.sin(th) * ds.x.values + np.cos(th) * ds.y.values


def fit_frequency(t, y, w_guess):
    """Angular frequency of a sampled free vibration: least-squares fit of A sin ωt + B cos ωt + C,
    started from the zero-crossing estimate (or ``w_guess``)."""
    from scipy.optimize import least_squares
    y = y - y.mean()
    s = np.signbit(y)
    idx = np.nonzero(s[1:] != s[:-1])[0]
    tz = t[idx] - y[idx] * (t[idx + 1] - t[idx]) / (y[idx + 1] - y[idx])
    w0 = math.pi * (len(tz) - 1) / (tz[-1] - tz[0]) if len(tz) > 4 else w_guess

    def res(p):
        return p[1] * np.sin(p[0] * t) + p[2] * np.cos(p[0] * t) + p[3] - y

    X = np.stack([np.sin(w0 * t), np.cos(w0 * t), np.ones_like(t)], 1)
    c = np.linalg.lstsq(X, y, rcond=None)[0]
    return float(least_squares(res, np.r_[w0, c], x_scale="jac", xtol=1e-14, ftol=1e-14).x[0])


# ---------------------------------------------------------------- cases: reference + one run
def cantilever_reference():
    m = load_model("cantilever")
    b = m.members[0]
    c = math.sqrt(m.bending_stiffness(b) / m.mass_per_length(b)) / (2 * math.pi * b.length**2)
    return {f"f{i + 1}_hz": bl**2 * c for i, bl in enumerate(BETA_L)}, "Euler-Bernoulli, beta_n L = 1.875104, 4.694091, 7.854757"


def run_cantilever(backend, options, spp):
    sim = _create(backend, load_model("cantilever"), options)
    f = sim.modes(n=3).frequency_hz.values
    return {f"f{i + 1}_hz": float(f[i]) for i in range(3)}, {}


def _beam_scale(m):
    b = m.members[0]
    return math.sqrt(m.bending_stiffness(b) / (m.mass_per_length(b) * b.length**4))


def rotating_reference():
    lam = {f"lambda1_delta{d}": float(ref.rotating_beam_lambda(d)[0]) for d in DELTAS}
    return lam, "cubic Hermite FE of the rotating-frame equation, 40 elements (validation/bench_reference.py; Wright et al. 1982)"


def run_rotating(backend, options, spp, deltas=DELTAS):
    base = load_model("bench_rotating_beam")
    w0 = _beam_scale(base)
    lam_ref = rotating_reference()[0]
    out, notes = {}, {}
    for d in deltas:
        key = f"lambda1_delta{d}"
        if d == 0:
            out[key] = 2 * math.pi * float(_create(backend, base, options).modes(n=1).frequency_hz[0]) / w0
            continue
        Ts = 4 * d / w0
        T = 2 * math.pi / (lam_ref[key] * w0)
        t_end = Ts + 12 * T
        m = base.with_updates(trajectory={"omega": d * w0, "ramp_time": Ts, "t_end": t_end})
        sim = _create(backend, m, options)
        try:
            ds = sim.simulate(dt=_grid_dt(t_end, T / spp))
        except DivergenceError as exc:
            out[key], notes[key] = None, f"diverged at t = {exc.t:.3g} s"
            continue
        t = ds.time.values
        after = t > Ts
        out[key] = fit_frequency(t[after], _hub_transverse(ds)[after], lam_ref[key] * w0) / w0
    return out, notes


def spin_up_reference():
    vals = {}
    for ws in SPIN_SPEEDS:
        t, w = ref.spin_up_reference(ws, t_end=load_model("bench_spin_up").trajectory.t_end)
        vals[f"tip_min_m_ws{ws:g}"], vals[f"t_min_s_ws{ws:g}"] = ref.minimum_with_time(t, w)
    return vals, "first-order (stiffened) rotating-beam model of Kane et al. 1987, 10-mode Galerkin, DOP853 rtol 1e-10"


def run_spin_up(backend, options, spp):
    base = load_model("bench_spin_up")
    T1 = 2 * math.pi / (BETA_L[0] ** 2 * _beam_scale(base))
    out, notes = {}, {}
    for ws in SPIN_SPEEDS:
        m = base.with_updates(trajectory={"omega": ws})
        sim = _create(backend, m, options)
        try:
            ds = sim.simulate(dt=_grid_dt(m.trajectory.t_end, T1 / spp))
        except DivergenceError as exc:
            for k in (f"tip_min_m_ws{ws:g}", f"t_min_s_ws{ws:g}"):
                out[k], notes[k] = None, f"diverged at t = {exc.t:.3g} s"
            continue
        out[f"tip_min_m_ws{ws:g}"], out[f"t_min_s_ws{ws:g}"] = ref.minimum_with_time(ds.time.values, _hub_transverse(ds))
    return out, notes


def _slider_crank_period():
    m = load_model("bench_slider_crank")
    rod = m.member("rod_a")
    L = 2 * rod.length
    w1 = (math.pi / L) ** 2 * math.sqrt(m.bending_stiffness(rod) / m.mass_per_length(rod))   # pinned-pinned rod
    return m, L, 2 * math.pi / w1


def run_slider_crank(backend, options, spp):
    m, L, T1 = _slider_crank_period()
    if backend.startswith("fe"):
        options = {**options, "share_collinear_curvature": True}   # the two rod halves are one beam
    sim = _create(backend, m, options)
    try:
        ds = sim.simulate(dt=_grid_dt(m.trajectory.t_end, T1 / spp))
    except DivergenceError as exc:
        return {"mid_max_over_L": None}, {"mid_max_over_L": f"diverged at t = {exc.t:.3g} s"}
    t = ds.time.values
    psi = plan_motion(m, t).linkage.member_angle("rod_a")[0]
    w = -np.sin(psi) * ds.x.values + np.cos(psi) * ds.y.values
    return {"mid_max_over_L": float(np.abs(w).max() / L)}, {}


_REF_CACHE: dict = {}


def slider_crank_reference():
    if "slider_crank" not in _REF_CACHE:
        b, opts, spp = SLIDER_CRANK_REFERENCE
        log(f"slider_crank reference: {b} {opts}, {spp} steps per rod period")
        _REF_CACHE["slider_crank"] = run_slider_crank(b, opts, spp)[0]
    return _REF_CACHE["slider_crank"], (f"converged run of the nonlinear exudyn model (refine={SLIDER_CRANK_REFERENCE[1]['refine']}, "
                                        f"{SLIDER_CRANK_REFERENCE[2]} steps per rod period), not a literature value")


CLEARANCE_QUANTITIES = ("mle_benettin", "zero_one_K", "mle_rosenstein")
#: the long record's statistics (clearance_chaos.long_statistics) recorded as quantities beside them
CLEARANCE_STATISTICS = ("impacts_per_rev", "contact_share", "mean_force", "impact_velocity_p10", "impact_velocity_p50",
                        "impact_velocity_p90", "peak_force_p50", "peak_force_p90", "peak_force_max", "poincare_cells")


#: the clearance case's configurations (``--config``) and the suffix of their quantities
CLEARANCE_CONFIGS = {"chaotic": "", "periodic": "_periodic"}


def _clearance_values(source_for, settings=None, configs=None) -> tuple[dict, dict]:
    """The indicators' values (and verdicts as notes) of the chaotic and the periodic
    configuration (``configs``: names of CLEARANCE_CONFIGS, default both)."""
    from . import clearance_chaos as cc
    settings = cc.Settings() if settings is None else settings
    values, notes = {}, {}
    chosen = CLEARANCE_CONFIGS if configs is None else {k: CLEARANCE_CONFIGS[k] for k in configs}
    for suffix, cfg in (("", cc.CHAOTIC), ("_periodic", cc.PERIODIC)):
        if suffix not in chosen.values():
            continue
        res = cc.indicators(source_for(cfg), settings, progress=log)
        for q in CLEARANCE_QUANTITIES + CLEARANCE_STATISTICS:
            v = res[q] if q in CLEARANCE_QUANTITIES else res["statistics"][q]
            values[q + suffix] = None if v is None or not math.isfinite(v) else float(v)
        notes["statistics" + suffix] = res["statistics"]        # with the Poincaré histogram (docs script)
        notes["wall_s" + suffix] = res["wall_s"]
        notes["approach_held" + suffix] = res["approach_held"]    # v⁻ after the transient (clearance_compare)
        notes["zero_one_K" + suffix] = f"{res['zero_one_verdict']} ({res['zero_one_points']} once-per-revolution samples)"
        notes["mle_rosenstein" + suffix] = (f"divergence {res['rosenstein_divergence']}"
                                            + (f": {'; '.join(res['rosenstein_notes'])}" if res["rosenstein_notes"] else ""))
        notes["mle_benettin" + suffix] = (f"stderr {res['mle_benettin_stderr']:.3g} 1/s; surrogate (pps) p = "
                                          f"{res['surrogate_p']:.3g}, rejected {res['surrogate_rejected']}")
    return values, notes


def run_clearance(backend, options, spp, configs=None):
    from .clearance_chaos import BackendSource
    return _clearance_values(lambda cfg: BackendSource("fe" if backend == "fe+gs" else backend, cfg, options=options,
                                                       steps_per_rev=spp), configs=configs)


def clearance_reference():
    if "clearance" not in _REF_CACHE:
        from .clearance_chaos import ReferenceSource
        log("clearance_slider_crank reference: the rigid ODE (validation/clearance_reference.py)")
        _REF_CACHE["clearance"] = _clearance_values(ReferenceSource)[0]
    return _REF_CACHE["clearance"], ("independent ODE of the rigid mechanism (validation/clearance_reference.py, "
                                     "Dormand-Prince with located contacts) through the same estimators")


RUNNERS = {"cantilever": (run_cantilever, cantilever_reference), "rotating_beam": (run_rotating, rotating_reference),
           "spin_up": (run_spin_up, spin_up_reference), "slider_crank": (run_slider_crank, slider_crank_reference),
           "clearance_slider_crank": (run_clearance, clearance_reference)}


# ---------------------------------------------------------------- driver
def backend_list(requested=None) -> list[str]:
    from ... import backends
    names = [requested] if requested else [b for b in ("fe", "exudyn", "mujoco") if b in backends.names()]
    out = []
    for b in names:
        if b not in LEVELS:
            raise FlexchaosError(f"bench: unknown backend {b!r} (choose from {', '.join(LEVELS)})")
        out.append(b)
        if b == "fe" and requested is None:
            out.append("fe+gs")
    return out


def run_case(case, backend, levels=None, configs=None) -> list[Run]:
    """All discretisation levels of one backend on one case (``levels``: indices into LEVELS;
    ``configs``: the clearance case's configurations to run, default all)."""
    from ... import backends
    runner = RUNNERS[case][0]
    why = backends.unavailable_reason("fe" if backend == "fe+gs" else backend)
    table = CASE_LEVELS.get(case, LEVELS)[backend]
    runs = []
    for i in (range(len(table)) if levels is None else [k for k in levels if k < len(table)]):
        opts, spp = table[i]
        r = Run(backend, i, opts)
        if why:
            r.skipped = why
            runs.append(r)
            break
        log(f"{case} on {backend}, level {i} ({opts}, {spp} steps per period)")
        t0 = time.perf_counter()
        try:
            r.values, r.notes = runner(backend, opts, spp, **({"configs": configs} if configs else {}))
        except (UnsupportedFeature, BackendUnavailable) as exc:     # declared: the backend cannot build this case
            r.skipped = str(exc)
            runs.append(r)
            break
        except Exception as exc:      # an error of the backend or of flexchaos: a failure, never a skip
            r.failed = str(exc) if isinstance(exc, FlexchaosError) else f"{type(exc).__name__}: {exc}"
            log(f"{case} on {backend}, level {i} FAILED: {r.failed}")
        r.wall_s = time.perf_counter() - t0
        runs.append(r)
    return runs


def rel_error(value, reference):
    """|value − reference| / |reference|; 0 for 0 against 0 (e.g. no impacts in the periodic
    clearance control), None where it is undefined (a missing value, or a nonzero value against 0)."""
    if value is None or reference is None:
        return None
    if reference == 0:
        return 0.0 if value == 0 else None
    return abs(value - reference) / abs(reference)


def records(case, runs, reference) -> list[dict]:
    """The table rows of the finest completed level of each backend."""
    rows = []
    for b in dict.fromkeys(r.backend for r in runs):
        mine = [r for r in runs if r.backend == b]
        done = [r for r in mine if r.skipped is None and r.failed is None]
        for r in mine:
            if r.failed is not None:
                rows.append({"case": case, "backend": b, "quantity": None, "value": None, "reference": None,
                             "rel_error": None, "wall_s": round(r.wall_s, 3), "level": r.level, "options": r.options,
                             "failed": r.failed})
        if not done:
            if mine[0].skipped is not None:
                rows.append({"case": case, "backend": b, "quantity": None, "value": None, "reference": None,
                             "rel_error": None, "wall_s": None, "skipped": mine[0].skipped})
            continue
        r = done[-1]
        for q, ref_v in reference.items():
            v = r.values.get(q)
            rec = {"case": case, "backend": b, "quantity": q, "value": v, "reference": ref_v,
                   "rel_error": rel_error(v, ref_v), "wall_s": round(r.wall_s, 3), "level": r.level,
                   "options": r.options}
            if q in r.notes:
                rec["note"] = r.notes[q]
            rows.append(rec)
    return rows


def work_precision_figure(case, runs, reference, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, ax = plt.subplots(figsize=(5.5, 4))
    for b in dict.fromkeys(r.backend for r in runs):
        pts = []
        for r in runs:
            if r.backend != b or r.skipped or r.failed:
                continue
            errs = [rel_error(r.values.get(q), v) for q, v in reference.items()]
            errs = [e for e in errs if e is not None]
            if errs:
                pts.append((r.wall_s, max(max(errs), 1e-12)))
        if pts:
            ax.loglog(*zip(*pts), "o-", label=b)
    ax.set_xlabel("wall time [s]")
    ax.set_ylabel("largest relative error over the case's quantities")
    ax.set_title(f"work-precision: {case}")
    ax.grid(True, which="both", alpha=0.3)
    if ax.get_legend_handles_labels()[0]:
        ax.legend()
    fig.tight_layout()
    fig.savefig(path, dpi=120)
    plt.close(fig)


def run_bench(cases=None, backend=None, out="out/bench", levels=None, configs=None) -> list[dict]:
    """Run cases on backends; write ``bench.json`` and one work-precision figure per case to
    ``out``; return the table records. ``configs``: the clearance case's configurations
    (CLEARANCE_CONFIGS names; default both: each takes 10-40 minutes per backend)."""
    cases = list(DEFAULT_CASES) if cases is None else list(cases)
    for c in cases:
        if c not in RUNNERS:
            raise FlexchaosError(f"bench: unknown case {c!r} (choose from {', '.join(CASES)})")
    if configs is not None:
        bad = [k for k in configs if k not in CLEARANCE_CONFIGS]
        if bad or cases != ["clearance_slider_crank"]:
            raise FlexchaosError(f"bench: --config {','.join(configs)}: "
                                 + (f"unknown configuration {bad[0]!r} (choose from {', '.join(CLEARANCE_CONFIGS)})" if bad
                                    else "only with --case clearance-slider-crank"))
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    rows, every = [], {}
    for case in cases:
        reference, source = RUNNERS[case][1]()
        runs = []
        for b in backend_list(backend):
            if b in CASE_LEVELS.get(case, LEVELS):
                runs += run_case(case, b, levels, configs)
                # what is finished so far, after every backend (a long case interrupted keeps it)
                every[case] = _runs_json(runs)
                _write(out, rows + [{**r, "reference_source": source} for r in records(case, runs, reference)], every)
        rows += [{**r, "reference_source": source} for r in records(case, runs, reference)]
        every[case] = _runs_json(runs)
        work_precision_figure(case, runs, reference, out / f"work_precision_{case}.png")
    _write(out, rows, every)
    return rows


def _runs_json(runs) -> list[dict]:
    return [{"backend": r.backend, "level": r.level, "options": r.options, "values": r.values,
             "notes": r.notes, "wall_s": r.wall_s, "skipped": r.skipped, "failed": r.failed} for r in runs]


def _write(out, rows, every):
    tmp = out / "bench.json.tmp"
    tmp.write_text(json.dumps({"records": rows, "runs": every}, indent=1, default=float))
    tmp.replace(out / "bench.json")


def format_table(rows) -> str:
    lines = [f"{'case':<14}{'backend':<8}{'quantity':<22}{'value':>13}{'reference':>13}{'rel_error':>11}{'wall_s':>8}"]
    for r in rows:
        if r.get("skipped"):
            lines.append(f"{r['case']:<14}{r['backend']:<8}skipped: {r['skipped']}")
            continue
        if r.get("failed"):
            lines.append(f"{r['case']:<14}{r['backend']:<8}FAILED (level {r['level']}): {r['failed']}")
            continue
        v = "diverged" if r["value"] is None else f"{r['value']:.6g}"
        e = "-" if r["rel_error"] is None else f"{r['rel_error']:.2e}"
        ref = "-" if r.get("reference") is None else f"{r['reference']:.6g}"     # e.g. no impacts: no velocity quantile
        lines.append(f"{r['case']:<14}{r['backend']:<8}{r['quantity']:<22}{v:>13}{ref:>13}{e:>11}{r['wall_s']:>8.2f}")
    return "\n".join(lines)
