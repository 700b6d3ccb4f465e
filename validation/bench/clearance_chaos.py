"""Chaos found and confirmed on the slider-crank with a rod–slider clearance (issue 13, part 3).

Two configurations of the Flores & Ambrósio 2004 mechanism (``models/clearance_slider_crank.yaml``,
5000 rpm, c_r = 0.9, frictionless) are the mechanism's positive and negative control:

* ``CHAOTIC``: the published base case, radial clearance c = 0.5 mm: the journal flies, hits
  and rattles (about 12 impacts per revolution);
* ``PERIODIC``: c = 0.05 mm, ten times smaller: the journal stays on the bearing wall
  (continuous contact) and the motion repeats every revolution.

Every indicator of the issue is applied to the same records, by the same function, on the
independent reference (:mod:`.clearance_reference`) and on any backend that builds the model:

* Benettin's exponent (two trajectories of the backend's dynamical system, renormalised every
  quarter revolution, separation measured in metres at the journal where the system says how);
* the 0-1 test on the journal's offset e_x sampled once per revolution (1000 revolutions after
  100 of transient);
* Rosenstein on the journal's path (e_x, e_y) sampled 200 times per revolution over 150
  revolutions (the multichannel embedding);
* a surrogate test with the pseudo-periodic null (Small, Yu & Harrison 2001) on e_x sampled 50
  times per revolution: the null is a periodic orbit perturbed by noise, the regular behaviour of
  a periodically forced system. IAAFT is *not* suited: its null is a stationary linear process,
  which a forced periodic orbit is not, so it rejects the periodic control as well (measured:
  ``python -m flexchaos.validation.bench.clearance_chaos``); the once-per-revolution series is not
  usable either: at five e-folds per revolution nothing is predictable one revolution ahead from
  1000 points, so no statistic separates the chaotic map from its surrogates.

``python -m flexchaos.validation.bench.clearance_chaos [--out DIR]`` computes the indicators of both
configurations on the reference, the Benettin table (initial separation, renormalisation
interval, integrator tolerance, contact stiffness) and the bifurcation diagram over the
clearance, and writes ``clearance_chaos.json`` and ``bifurcation_clearance.png``.
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import FlexchaosError
from .clearance_reference import Mechanism, Reference

MODEL = "clearance_slider_crank"
#: the controls: changes to the model's clearance
CHAOTIC = {"radial": 5.0e-4}
PERIODIC = {"radial": 5.0e-5}


@dataclass(frozen=True)
class Settings:
    """Record lengths and estimator settings (in revolutions of the crank)."""
    transient: int = 100            # revolutions dropped before any indicator
    strobe: int = 1000              # once-per-revolution samples for the 0-1 test
    dense: int = 150                # revolutions of the Rosenstein record
    dense_per_rev: int = 200        # its samples per revolution
    surrogate_per_rev: int = 50     # the surrogate test's samples per revolution (4000 points: 80 revolutions)
    surrogate_points: int = 4000
    n_surrogates: int = 39          # the smallest rank p-value is 1/40 = 0.025 < 0.05
    benettin_d0: float = 1e-8       # weighted state norm (metres at the journal for the reference)
    benettin_per_rev: int = 4       # renormalisations per revolution
    benettin_revs: int = 200
    seed: int = 0


SHORT = Settings(transient=20, strobe=1000, dense=30, surrogate_points=1500, n_surrogates=19, benettin_revs=25)


def _mechanism(config: dict, **changes) -> Mechanism:
    return Mechanism.from_model(**{**config, **changes})


class ReferenceSource:
    """The indicators' view of the reference: records of the journal offset and a dynamical system."""
    name = "reference"

    def __init__(self, config: dict, *, rtol: float = 1e-9, h_max: float | None = None, **changes):
        self.mech = _mechanism(config, **changes)
        self.radial = self.mech.law.radial
        self.ref = Reference(self.mech, rtol=rtol, h_max=h_max)
        self.period = self.mech.period
        self._start = None

    def _after_transient(self, n):
        if self._start is None or self._start[0] != n:
            run = self.ref.run(n * self.period, self.period)
            self._start = (n, run.final_state, run.final_vminus)
        return self._start

    def record(self, n_transient: int, n_rev: int, per_rev: int):
        """(t, e (n, 2)) after ``n_transient`` revolutions, ``per_rev`` samples per revolution."""
        _, y0, vm = self._after_transient(n_transient)
        T = self.period
        run = self.ref.run(n_transient * T + n_rev * T, T / per_rev, y0=y0, t0=n_transient * T, vminus0=vm)
        return run.t, run.e

    def sampled(self, n_transient: int, n_rev: int, per_rev: int) -> dict:
        """The contact variables ``per_rev`` times per revolution over ``n_rev`` revolutions after
        ``n_transient`` and the impacts, in the layout of the backends' ``sample`` (impact rows as
        :data:`flexchaos.results.IMPACT_VARS`; the reference does not keep the peak penetration)."""
        _, y0, vm = self._after_transient(n_transient)
        T = self.period
        run = self.ref.run(n_transient * T + n_rev * T, T / per_rev, y0=y0, t0=n_transient * T, vminus0=vm)
        i = run.impacts
        imp = np.column_stack([np.zeros(len(i)), i[:, 0], i[:, 1], i[:, 4], i[:, 2], np.full(len(i), np.nan)])
        return {"t": run.t, "ex": run.e[:, :1], "ey": run.e[:, 1:], "delta": run.delta[:, None], "fn": run.fn[:, None],
                "impacts": imp}

    def system(self, n_transient: int, n_rev: int = 0):
        """A dynamical system at the end of the transient (``n_rev``: revolutions it will run)."""
        _, y0, vm = self._after_transient(n_transient)
        ds = self.ref.dynamical_system()
        ds.set_state(np.r_[n_transient * self.period, y0, vm])
        return ds


class BackendSource:
    """The same view of a backend: ``simulate`` for the records (``contact_ex``, ``contact_ey`` of
    the clearance joint) and ``dynamical_system`` for Benettin, at the step ``dt`` (shortened to
    divide the revolution)."""

    def __init__(self, backend: str, config: dict, *, dt: float | None = None, options: dict | None = None,
                 model=None, steps_per_rev: int | None = None):
        from ...backends import create
        from ...models.loader import load_model
        base = load_model(MODEL) if model is None else model
        joints = []
        for j in base.model_dump()["linkage"]["joints"]:
            if j.get("clearance"):
                j = {**j, "clearance": {**j["clearance"], **config}}
            joints.append(j)
        self.model = base.with_updates(linkage={"joints": joints})
        self.name = backend
        self.radial = float(next(j["clearance"]["radial"] for j in joints if j.get("clearance")))
        self.sim = create(backend, self.model, **(options or {}))
        self.period = 2 * math.pi / self.model.trajectory.omega
        dt = self.model.solver.dt if dt is None else float(dt)
        if steps_per_rev is not None:
            dt = self.period / steps_per_rev
        # whole steps per revolution, a multiple of 200 so that every sampling (1, 4, 50, 200 per
        # revolution) and renormalisation falls on the grid
        self.steps = 200 * max(1, math.ceil(self.period / dt / 200 - 1e-9))
        self.dt = self.period / self.steps
        self._ds = None                 # (system, last grid index it can reach)
        self._transient = None          # (revolutions, state after them)
        self._sampled = (None, None)    # (its arguments, the last sampled run)

    def _system(self, n_transient: int, n_rev: int):
        """A dynamical system at the end of the transient, prepared for ``n_rev`` more revolutions
        (one system for Benettin and the records; the transient is run once)."""
        need = (n_transient + n_rev + 1) * self.steps
        if self._ds is None or self._ds[1] < need:
            self._ds = (self.sim.dynamical_system(t_end=need * self.dt, dt=self.dt), need)
        ds = self._ds[0]
        if self._transient is None or self._transient[0] != n_transient:
            ds.advance(n_transient * self.steps * self.dt)
            self._transient = (n_transient, ds.get_state())
        else:
            ds.set_state(self._transient[1])
        return ds

    def sampled(self, n_transient: int, n_rev: int, per_rev: int) -> dict:
        """One uninterrupted run of ``n_rev`` revolutions after ``n_transient``, the contact
        variables sampled ``per_rev`` times per revolution (the system's ``sample``: a strided
        response; ``simulate`` would keep every step of 1000+ revolutions)."""
        key = (n_transient, n_rev, per_rev)
        if self._sampled[0] != key:
            ds = self._system(n_transient, n_rev)
            self._sampled = (key, ds.sample(n_rev * self.steps * self.dt, self.steps // per_rev))
        return self._sampled[1]

    def record(self, n_transient: int, n_rev: int, per_rev: int):
        rec = self.sampled(n_transient, n_rev, per_rev)
        return rec["t"], np.stack([rec["ex"][:, 0], rec["ey"][:, 0]], axis=1)

    def records(self, settings: "Settings") -> dict:
        """:func:`records` from one sampled run of the longest record at the finest rate (the
        strobe, the journal path and the surrogate series are its sub-samples, the same samples
        :func:`records` takes from separate runs of the same trajectory)."""
        s = settings
        n_sur = math.ceil(s.surrogate_points / s.surrogate_per_rev)
        n_rev = max(s.strobe, s.dense, n_sur)
        fine = s.dense_per_rev
        if fine % s.surrogate_per_rev:
            raise FlexchaosError(f"clearance_chaos: dense_per_rev {fine} must be a multiple of surrogate_per_rev "
                                 f"{s.surrogate_per_rev}")
        _, e = self.record(s.transient, n_rev, fine)
        return {"strobe": e[fine - 1::fine][: s.strobe, 0], "dense": e[: s.dense * fine],
                "surrogate": e[fine // s.surrogate_per_rev - 1::fine // s.surrogate_per_rev][: s.surrogate_points, 0],
                "dense_dt": self.period / fine}

    def system(self, n_transient: int, n_rev: int = 0):
        """The backend's dynamical system after ``n_transient`` revolutions, prepared for
        ``n_rev`` more."""
        return self._system(n_transient, n_rev)


def records(source, settings: Settings = Settings()) -> dict:
    """The three records the series indicators read: e_x once per revolution (``strobe``), the
    journal's path (e_x, e_y) densely (``dense``, step ``dense_dt``) and e_x for the surrogates
    (``surrogate``)."""
    if hasattr(source, "records"):
        return source.records(settings)
    s, T = settings, source.period
    out = {"strobe": source.record(s.transient, s.strobe, 1)[1][:, 0]}
    out["dense"] = source.record(s.transient, s.dense, s.dense_per_rev)[1]
    n_rev = math.ceil(s.surrogate_points / s.surrogate_per_rev)
    out["surrogate"] = source.record(s.transient, n_rev, s.surrogate_per_rev)[1][: s.surrogate_points, 0]
    out["dense_dt"] = T / s.dense_per_rev
    return out


def series_indicators(rec: dict, settings: Settings = Settings()) -> dict:
    """The 0-1 test, Rosenstein and the surrogate test on the records of :func:`records`."""
    from ...analysis import lyapunov_rosenstein
    from ...analysis.surrogates import surrogate_test
    from ...analysis.zero_one import zero_one_test
    s = settings
    out = {}
    z = zero_one_test(rec["strobe"], subsample=1, seed=s.seed)
    out["zero_one_K"], out["zero_one_verdict"], out["zero_one_points"] = z.K, z.verdict, int(z.n_used)
    try:
        L = lyapunov_rosenstein(rec["dense"], float(rec["dense_dt"]))
        out["mle_rosenstein"], out["rosenstein_divergence"] = L.mle, bool(L.exponential_divergence)
        out["rosenstein_rise"], out["rosenstein_r2"] = L.verdict_rise, L.verdict_r2
        out["rosenstein_notes"] = list(L.notes)
    except FlexchaosError as exc:                       # refused input (e.g. nothing but repeats)
        out["mle_rosenstein"], out["rosenstein_divergence"], out["rosenstein_notes"] = None, False, [str(exc)]
    sr = surrogate_test(rec["surrogate"], null="pps", n_surrogates=s.n_surrogates, dim=4,
                        horizon=s.surrogate_per_rev // 4, seed=s.seed, max_points=None)
    out["surrogate_null"], out["surrogate_p"], out["surrogate_rejected"] = "pps", sr.p_value, bool(sr.rejected)
    out["surrogate_statistic"] = sr.statistic
    out["surrogate_median"] = float(np.median(sr.surrogate_statistics))
    return out


def indicators(source, settings: Settings = Settings(), progress=None) -> dict:
    """Every indicator of part 3 on one configuration: numbers and verdicts (JSON-ready).
    ``progress``: called with a line at the end of each stage (a run takes 10-40 minutes on a backend)."""
    from ...analysis.benettin import benettin_lle
    s, T = settings, source.period
    out = {"source": source.name, "period": T, "settings": s.__dict__}
    t0 = time.perf_counter()

    def say(stage):
        if progress:
            progress(f"{source.name}, c = {source.radial * 1e3:g} mm: {stage} ({time.perf_counter() - t0:.0f} s)")
    ds = source.system(s.transient, s.benettin_revs)
    say(f"{s.transient} revolutions of transient")
    # the contact law's memory after the transient: the approach velocity v⁻ of the contact under
    # way (0 in free flight), which sets a lasting contact's damping (see reference_at_approach);
    # None from a system that does not report it
    held = getattr(ds, "approach_velocities", None)
    out["approach_held"] = float(held()[0]) if held is not None else None
    b = benettin_lle(ds, d0=s.benettin_d0, renorm_interval=T / s.benettin_per_rev,
                     n_renorm=s.benettin_revs * s.benettin_per_rev, seed=s.seed)
    out["mle_benettin"], out["mle_benettin_stderr"] = b.exponent, b.stderr
    out["benettin_chaotic"] = bool(b.exponent > 3 * b.stderr and b.exponent * T > 0.05)
    say(f"Benettin over {s.benettin_revs} revolutions, {b.exponent:.0f} ± {b.stderr:.0f} 1/s")
    rec = records(source, s)
    say("the records")
    out.update(series_indicators(rec, s))
    n_long = max(s.strobe, s.dense, math.ceil(s.surrogate_points / s.surrogate_per_rev))
    out["statistics"] = long_statistics(source.sampled(s.transient, n_long, s.dense_per_rev), source.radial, T,
                                        s.dense_per_rev)
    out["chaotic"] = {"benettin": out["benettin_chaotic"], "zero_one": out["zero_one_verdict"] == "chaotic",
                      "rosenstein": out["rosenstein_divergence"], "surrogate": out["surrogate_rejected"]}
    out["wall_s"] = time.perf_counter() - t0
    say(f"the series indicators: 0-1 {out['zero_one_verdict']}, Rosenstein divergence {out['rosenstein_divergence']}, "
        f"surrogates rejected {out['surrogate_rejected']}")
    return out


def reference_at_approach(config: dict, approach: float, settings: Settings = Settings(), settle: int = 20):
    """Benettin's exponent (and its standard error) of the reference with its impact memory set
    to ``approach`` [m/s] after the transient: the reference on the periodic orbit a source
    holding that v⁻ follows (it settles there over ``settle`` revolutions).

    In a lasting contact the law's damping χ K δ^n / v⁻ keeps the v⁻ of the impact that began
    the contact, a history state each source takes from its own transient; the periodic
    control's exponent depends on it steeply (docs/bench.md), so a source is compared with the
    reference at its own v⁻ as well as with the reference's."""
    from ...analysis.benettin import benettin_lle
    s = settings
    src = ReferenceSource(config)
    T = src.period
    _, y0, _ = src._after_transient(s.transient)
    t1 = (s.transient + settle) * T
    run = src.ref.run(t1, T, y0=y0, t0=s.transient * T, vminus0=float(approach))
    ds = src.ref.dynamical_system()
    ds.set_state(np.r_[t1, run.final_state, run.final_vminus])
    b = benettin_lle(ds, d0=s.benettin_d0, renorm_interval=T / s.benettin_per_rev,
                     n_renorm=s.benettin_revs * s.benettin_per_rev, seed=s.seed)
    return b.exponent, b.stderr


#: quantile levels of the impacts' approach velocities and peak forces in :func:`long_statistics`
QUANTILES = (10, 50, 90)
#: the Poincaré map's grid: square cells of POINCARE_CELL x c over the clearance disc and the
#: penetration beyond it (|e| up to 1.2 c: the largest penetration is 14 % of c at c = 0.5 mm)
POINCARE_CELL = 0.2
POINCARE_EXTENT = 1.2


def poincare_histogram(ex, ey, c: float) -> np.ndarray:
    """Counts of the once-per-revolution journal offsets (e_x, e_y)/c on the POINCARE_CELL grid
    over [−POINCARE_EXTENT, POINCARE_EXTENT]² (points beyond it in the outer cells)."""
    n = int(round(2 * POINCARE_EXTENT / POINCARE_CELL))
    edges = np.linspace(-POINCARE_EXTENT, POINCARE_EXTENT, n + 1)
    x, y = (np.clip(np.asarray(v, float) / c, -POINCARE_EXTENT, POINCARE_EXTENT) for v in (ex, ey))
    return np.histogram2d(x, y, bins=[edges, edges])[0]


def total_variation(h1, h2) -> float:
    """½ Σ |p − q| of two histograms normalised to 1: 0 the same occupation, 1 disjoint."""
    p, q = np.asarray(h1, float).ravel(), np.asarray(h2, float).ravel()
    return float(0.5 * np.abs(p / p.sum() - q / q.sum()).sum())


def long_statistics(rec: dict, c: float, period: float, per_rev: int) -> dict:
    """The cross-backend statistics of one long record (:meth:`BackendSource.sampled` or
    :meth:`ReferenceSource.sampled`, contact variables ``per_rev`` times per revolution): impacts
    per revolution, the share of samples in contact, the mean normal force over the samples, the
    impacts' approach velocities and peak forces (QUANTILES and the largest), and the Poincaré
    map's occupation (the once-per-revolution (e_x, e_y) at top dead centre on the POINCARE_CELL
    grid: occupied cells and the histogram; ``poincare_halves_tv``: the total variation between
    the record's two halves, the sampling scatter a comparison of two records meets)."""
    n_rev = len(rec["t"]) / per_rev
    imp = np.asarray(rec["impacts"], float).reshape(-1, 6)
    # impacts that start inside the record (the reference opens a row for a contact already on at
    # its start, with that contact's old v⁻; the backends' sample() records crossings only)
    imp = imp[imp[:, 1] > rec["t"][0] - period / per_rev + 1e-12 * period]
    v, peak = imp[:, 2], imp[:, 3]
    ex, ey = rec["ex"][per_rev - 1::per_rev, 0], rec["ey"][per_rev - 1::per_rev, 0]
    hist = poincare_histogram(ex, ey, c)
    half = len(ex) // 2
    out = {"revolutions": n_rev, "impacts_per_rev": len(imp) / n_rev,
           "contact_share": float(np.mean(rec["delta"][:, 0] > 0)), "mean_force": float(np.mean(rec["fn"][:, 0])),
           "max_force_sampled": float(np.max(rec["fn"][:, 0]))}
    for name, x in (("impact_velocity", v), ("peak_force", peak)):
        for q in QUANTILES:
            out[f"{name}_p{q}"] = float(np.percentile(x, q)) if x.size else None
        out[f"{name}_max"] = float(x.max()) if x.size else None
    out["poincare_cells"] = int((hist > 0).sum())
    out["poincare_histogram"] = hist.astype(int).tolist()
    out["poincare_halves_tv"] = total_variation(poincare_histogram(ex[:half], ey[:half], c),
                                                poincare_histogram(ex[half:], ey[half:], c)) if half else None
    return out


#: the Benettin table's variants (issue 13: the initial separation, the renormalisation interval,
#: the time step and the contact stiffness), each a change of the base row. The reference's step is
#: adaptive, so its tolerance and step cap stand for the time step; a backend's step is halved (fe:
#: twice the steps per revolution; mujoco and exudyn: half the contact step)
TABLE_VARIANTS = ([{"d0": d} for d in (1e-9, 1e-8, 1e-7, 1e-6)] + [{"per_rev": k} for k in (8, 2, 1)]
                  + [{"rtol": 1e-8}, {"rtol": 1e-10}, {"rtol": 1e-10, "cap": 8000}]
                  + [{"stiffness_factor": f} for f in (0.5, 2.0)])
BACKEND_TABLE_VARIANTS = ([{"d0": d} for d in (1e-9, 1e-8, 1e-7, 1e-6)] + [{"per_rev": k} for k in (8, 2, 1)]
                          + [{"step": 0.5}] + [{"stiffness_factor": f} for f in (0.5, 2.0)])


def _table_source(source: str, config: dict, p: dict):
    """The reference (its tolerance ``rtol`` and step cap T/``cap``) or a backend at the bench's
    level (its step times ``step``) for one row of the Benettin table, the contact stiffness times
    ``stiffness_factor``; and the time step as the table shows it."""
    K = Mechanism.from_model(**config).law.stiffness * p["stiffness_factor"]
    if source == "reference":
        T = Mechanism.from_model(**config).period
        src = ReferenceSource(config, rtol=p["rtol"], h_max=None if p["cap"] == 2000 else T / p["cap"],
                              **({} if p["stiffness_factor"] == 1.0 else {"stiffness": K}))
        return src, f"rtol {p['rtol']:g}, cap T/{p['cap']}"
    from .levels import CASE_LEVELS
    opts, spp = CASE_LEVELS["clearance_slider_crank"][source][0]
    cfg = config if p["stiffness_factor"] == 1.0 else {**config, "stiffness": K}
    if source == "fe":             # fe's step is the grid step
        src = BackendSource(source, cfg, options=opts, steps_per_rev=int(round(spp / p["step"])))
        return src, f"{src.dt:.3g} s"
    src = BackendSource(source, cfg, options=opts, steps_per_rev=spp)
    if p["step"] != 1.0:           # mujoco's and exudyn's is the contact step inside each output step
        src = BackendSource(source, cfg, options={**opts, "contact_step": src.sim.contact_step * p["step"]},
                            steps_per_rev=spp)
    return src, f"{src.sim.contact_step:.3g} s"


def benettin_table(settings: Settings = Settings(), config: dict = CHAOTIC, source: str = "reference",
                   n_rev: int | None = None, progress=None) -> list[dict]:
    """Benettin's exponent over the initial separation, the renormalisation interval, the time
    step and the contact stiffness (:data:`TABLE_VARIANTS` for the reference,
    :data:`BACKEND_TABLE_VARIANTS` for a backend at the bench's level), ``n_rev`` revolutions
    (default ``settings.benettin_revs``) after ``settings.transient``. Rows that differ only in
    d0 or the renormalisation share one system and its transient."""
    from ...analysis.benettin import benettin_lle
    n_rev = settings.benettin_revs if n_rev is None else int(n_rev)
    variants = TABLE_VARIANTS if source == "reference" else BACKEND_TABLE_VARIANTS
    base = {"d0": settings.benettin_d0, "per_rev": settings.benettin_per_rev, "rtol": 1e-9, "cap": 2000,
            "step": 1.0, "stiffness_factor": 1.0}
    sources, rows = {}, []
    for v in variants:
        p = {**base, **v}
        key = (p["rtol"], p["cap"], p["step"], p["stiffness_factor"])
        if key not in sources:
            sources = {key: _table_source(source, config, p)}     # one system at a time (memory)
        src, step_text = sources[key]
        T = src.period
        t0 = time.perf_counter()
        b = benettin_lle(src.system(settings.transient, n_rev), d0=p["d0"], renorm_interval=T / p["per_rev"],
                         n_renorm=n_rev * p["per_rev"], seed=settings.seed)
        rows.append({"source": source, "d0": p["d0"], "per_rev": p["per_rev"], "step": step_text,
                     "stiffness_factor": p["stiffness_factor"], "n_rev": n_rev, "exponent": b.exponent,
                     "stderr": b.stderr, "wall_s": time.perf_counter() - t0})
        if progress:
            progress(f"benettin table, {source}: row {len(rows)}/{len(variants)} ({v}): "
                     f"{b.exponent:.0f} ± {b.stderr:.0f} 1/s, {rows[-1]['wall_s']:.0f} s")
    return rows


BENETTIN_BEGIN, BENETTIN_END = "<!-- clearance-benettin:begin -->", "<!-- clearance-benettin:end -->"
#: the sources of the Benettin table, in the order the docs show them
TABLE_SOURCES = ("reference", "fe", "mujoco", "exudyn")


def format_benettin_table(rows: list[dict]) -> str:
    """The Benettin tables of every source in ``rows`` (one per source, the reference first), each
    with its spread about its median and its smallest exponent in standard errors."""
    names = sorted({r["source"] for r in rows},
                   key=lambda n: TABLE_SOURCES.index(n) if n in TABLE_SOURCES else len(TABLE_SOURCES))
    out = []
    for name in names:
        rs = [r for r in rows if r["source"] == name]
        e = np.array([r["exponent"] for r in rs])
        med = float(np.median(e))
        zs = [r["exponent"] / r["stderr"] for r in rs if r["stderr"] > 0]     # NaN: too few renormalisations
        out += [f"**{name}** ({rs[0]['n_rev']} revolutions after the transient per row; the base row: d0 = "
                f"{Settings.benettin_d0:g}, T/{Settings.benettin_per_rev}, {rs[0]['step']}, K × 1):", "",
                "| d0 | renormalised every | time step | K factor | exponent [1/s] | ± s.e. |", "|---|---|---|---|---|---|"]
        out += [f"| {r['d0']:g} | T/{r['per_rev']} | {r['step']} | {r['stiffness_factor']:g} | {r['exponent']:.0f} | "
                f"{r['stderr']:.0f} |" for r in rs]
        errs = (f"the smallest is {min(zs):.0f} standard errors above 0" if zs
                else "no standard errors (too few renormalisations)")
        out += ["", f"Every row within {100 * np.max(np.abs(e / med - 1)):.0f} % of the median ({med:.0f} 1/s); "
                f"{errs}.", ""]
    return "\n".join(out).rstrip() + "\n"


#: the literature's directions (docs/bench.md): crank speed (with gravity, which matters only where
#: a ω² approaches g) and restitution (the Flores law below c_r = 0.9) at the base clearance
SCAN = ([{"rpm": 5000, "restitution": cr, "law": "flores"} for cr in (0.9, 0.7, 0.5, 0.3)]
        + [{"rpm": r} for r in (5000, 2500, 1000, 500, 200)])


def parameter_scan(points=SCAN, *, n_transient: int = 100, n_rev: int = 100, n_strobe: int = 1000,
                   strobe_min_rpm: float = 1000.0) -> list[dict]:
    """Benettin's exponent (per second and per revolution) at c = 0.5 mm over crank speed and
    restitution, and the 0-1 test where it is affordable (from ``strobe_min_rpm``: a slow
    revolution holds many more impacts and steps)."""
    from ...analysis.benettin import benettin_lle
    from ...analysis.zero_one import zero_one_test
    rows = []
    for pt in points:
        ch = {k: v for k, v in pt.items() if k != "rpm"}
        src = ReferenceSource(CHAOTIC, omega=pt["rpm"] * math.pi / 30, **ch)
        T = src.period
        t0 = time.perf_counter()
        b = benettin_lle(src.system(n_transient), d0=1e-8, renorm_interval=T / 4, n_renorm=4 * n_rev, seed=0)
        row = {**pt, "exponent": b.exponent, "stderr": b.stderr, "per_rev": b.exponent * T}
        if pt["rpm"] >= strobe_min_rpm:
            _, e = src.record(n_transient, n_strobe, 1)
            z = zero_one_test(e[:, 0], subsample=1)
            row.update(zero_one_K=z.K, zero_one_verdict=z.verdict)
        rows.append({**row, "wall_s": time.perf_counter() - t0})
        print(rows[-1], flush=True)
    return rows


def contact_statistics(config: dict = CHAOTIC, *, n_transient: int = 100, n_rev: int = 1000) -> dict:
    """The reference's contact statistics after the transient: impacts per revolution, peak
    forces, approach velocities, the share of time in contact (sampled 200 times per revolution)."""
    src = ReferenceSource(config)
    T = src.period
    _, y0, vm = src._after_transient(n_transient)
    run = src.ref.run((n_transient + n_rev) * T, T / 200, y0=y0, t0=n_transient * T, vminus0=vm)
    imp = run.impacts
    q = [50, 90, 99]
    return {"impacts_per_rev": len(imp) / n_rev, "contact_share": float(np.mean(run.delta > 0)),
            "peak_force_max": float(imp[:, 4].max()) if len(imp) else 0.0,
            "peak_force_mean": float(imp[:, 4].mean()) if len(imp) else 0.0,
            "peak_force_percentiles": dict(zip(q, np.percentile(imp[:, 4], q).tolist())) if len(imp) else {},
            "approach_velocity_percentiles": dict(zip(q, np.percentile(imp[:, 1], q).tolist())) if len(imp) else {},
            "mean_force": float(run.fn.mean()), "max_penetration": float(run.delta.max())}


def journal_path_figure(path, *, n_transient: int = 100, n_rev: int = 3):
    """The journal centre's path in the clearance circle for both controls (reference)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    fig, axes = plt.subplots(1, 2, figsize=(9, 4.4))
    for ax, (name, cfg) in zip(axes, (("c = 0.5 mm (chaotic)", CHAOTIC), ("c = 0.05 mm (periodic)", PERIODIC))):
        src = ReferenceSource(cfg)
        t, e = src.record(n_transient, n_rev, 2000)
        c = cfg["radial"]
        th = np.linspace(0, 2 * np.pi, 400)
        ax.plot(np.cos(th), np.sin(th), "k-", lw=0.8)
        ax.plot(e[:, 0] / c, e[:, 1] / c, lw=0.6)
        ax.set_aspect("equal")
        ax.set_title(f"{name}, {n_rev} revolutions after {n_transient}")
        ax.set_xlabel("e_x / c")
        ax.set_ylabel("e_y / c")
    fig.tight_layout()
    fig.savefig(path, dpi=130)
    plt.close(fig)


def _bif_simulate(value, seed, *, n_rev, n_transient):
    src = ReferenceSource({"radial": value})
    T = src.period
    run = src.ref.run((n_transient + n_rev) * T, T)
    return run.t, run.e[:, 0] / value


def bifurcation_clearance(values, out_dir, *, n_rev: int = 150, n_transient: int = 150):
    """Once-per-revolution e_x / c (crank at top dead centre) over the clearance c at 5000 rpm
    (analysis.bifurcation)."""
    import functools

    from ...analysis.sweep import bifurcation
    T = Mechanism.from_model().period
    sim = functools.partial(_bif_simulate, n_rev=n_rev, n_transient=n_transient)
    return bifurcation(sim, values, out_dir, period=T, t_transient=(n_transient - 1) * T, channel="e_x",
                       parameter="radial", progress=False)


def benettin_table_run(source: str, n_rev: int | None = None, progress=None) -> dict:
    """:func:`benettin_table` of ``source`` with its provenance: {"rows", "wall_s", "commit" (the
    code the rows come from, recorded at the start), "versions"}."""
    import subprocess

    from ...results import package_versions
    try:
        commit = subprocess.run(["git", "rev-parse", "HEAD"], capture_output=True, text=True,
                                cwd=Path(__file__).resolve().parent).stdout.strip() or None
    except OSError:
        commit = None
    t0 = time.perf_counter()
    rows = benettin_table(source=source, n_rev=n_rev, progress=progress)
    return {"rows": rows, "wall_s": time.perf_counter() - t0, "commit": commit,
            "versions": package_versions("exudyn", "mujoco", "numba")}


def full_study(out: Path, bifurcation: bool = True) -> dict:
    """Every indicator on both controls of the reference, the IAAFT check on the dense series, the
    contact statistics, the journal-path figure, the parameter scan, the Benettin table and (with
    ``bifurcation``) the clearance bifurcation diagram, into ``out`` (``flexchaos study clearance-chaos``)."""
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    res = {}
    for name, cfg in (("chaotic", CHAOTIC), ("periodic", PERIODIC)):
        res[name] = indicators(ReferenceSource(cfg))
        print(name, json.dumps({k: v for k, v in res[name].items() if k != "settings"}, default=float), flush=True)
    # why not IAAFT: the same dense e_x series under the IAAFT null
    from ...analysis.surrogates import surrogate_test
    s = Settings()
    res["iaaft_on_dense"] = {}
    for name, cfg in (("chaotic", CHAOTIC), ("periodic", PERIODIC)):
        t, e = ReferenceSource(cfg).record(s.transient, 80, s.surrogate_per_rev)
        sr = surrogate_test(e[: s.surrogate_points, 0], null="iaaft", n_surrogates=s.n_surrogates, dim=4,
                            horizon=s.surrogate_per_rev // 4, seed=s.seed, max_points=None)
        res["iaaft_on_dense"][name] = {"p": sr.p_value, "rejected": bool(sr.rejected)}
    print("iaaft", res["iaaft_on_dense"], flush=True)
    res["contact_statistics"] = {n: contact_statistics(c) for n, c in (("chaotic", CHAOTIC), ("periodic", PERIODIC))}
    journal_path_figure(out / "journal_path.png")
    res["scan"] = parameter_scan()
    res["benettin_table"] = benettin_table()
    for r in res["benettin_table"]:
        print(r, flush=True)
    if bifurcation:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        from ...analysis.figures import bifurcation_plot
        fig, axes = plt.subplots(1, 2, figsize=(11, 4))
        for key, values, ax in (("bifurcation", np.linspace(5e-5, 5e-4, 46), axes[0]),
                                ("bifurcation_zoom", np.linspace(7e-5, 1.7e-4, 101), axes[1])):
            values = np.round(values, 9)
            bif = bifurcation_clearance(values, out / f"{key}_points")
            res[key] = {"radial": values.tolist(),
                        "distinct": [None if q is None else int(np.unique(np.round(np.asarray(q), 7)).size)
                                     for q in bif.points]}
            bifurcation_plot(bif, ax=ax, xlabel="radial clearance c [m]", ylabel="e_x / c once per revolution")
            print(key, list(zip(res[key]["radial"], res[key]["distinct"])), flush=True)
        axes[0].set_title("5000 rpm, c = 0.05 ... 0.5 mm (150 revolutions after 150)")
        axes[1].set_title("the onset, c = 0.07 ... 0.17 mm")
        fig.tight_layout()
        fig.savefig(out / "bifurcation_clearance.png", dpi=130)
    (out / "clearance_chaos.json").write_text(json.dumps(res, indent=1, default=float))
    return res
