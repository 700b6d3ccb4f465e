"""``flexchaos report``: every installed backend on one model -> data, figures, checks, verdict.

Parts (each timed, progress on stderr): modes at the test pose; f1 along the trajectory vs R and
ω (Fig. 5); the response at the paper's settings (Figs. 6-8); phase portraits and Poincaré maps
(Figs. 9-10); Rosenstein exponents (Fig. 11); a bifurcation diagram over the excitation
frequency (Fig. 12); exponents vs R and ω (Figs. 13-14); and beside the paper's indicators the
model-based exponent (Benettin), the 0-1 test and a surrogate test. Sweeps go through
``analysis.run_sweep`` (``jobs``/``scheduler``; resumable: each point is kept in
``DIR/sweeps/``). Output: ``index.html`` (self-contained), ``report.md``, ``summary.json``,
NetCDF files and ``figures/*.png``."""

from __future__ import annotations

import json
import os
import time
from dataclasses import dataclass, field, replace
from pathlib import Path

import numpy as np

from ..backends import create, unavailable_reason
from ..errors import FlexchaosError, SimulationError
from ..models import load_model
from ..models.loader import resolve
from ..results import jsonable, package_versions, save
from ..analysis.indicators import CHANNELS, rosenstein_sets, zero_one_channels
from . import page, tasks
from . import report_figures as F
from .tolerances import check

PAPER_MLE = {"x": 0.4036, "y": 0.1910, "rz": 0.1755, "combined": 0.3058}
MIN_PERIODS = 8          # trajectory periods after the transient in the exponent-vs-ω sweep
# the order in which the background process (--jobs >= 2) runs each backend's sweeps: the longest points first
SWEEP_ORDER = ("mle_w", "bif", "mle_R", "f1_R")


@dataclass(frozen=True)
class Preset:
    t_end: float                         # main run [s]
    t_transient: float                   # dropped before chaos indicators [s]
    radii: tuple                         # Fig. 5a / 13
    omegas: tuple                        # Fig. 5b / 14
    n_poses: int                         # poses per revolution for the mean f1
    bif_freqs: tuple                     # Fig. 12 [Hz]
    # periods sampled per bifurcation point, after a transient of t_transient seconds rounded up to
    # whole periods (the transient decays in time, at ζ1ω1 = 0.86 1/s, not per period)
    bif_samples: int
    benettin: dict = field(default_factory=dict)         # per backend ("fe") and for the others ("other")
    sweep_backends: tuple = ("fe",)      # backends that run the sweeps (others: main run only)
    n_surrogates: int = 19
    # record length of the exponent sweeps (Figs. 13-14) [s]; None: t_end. At least MIN_PERIODS
    # trajectory periods follow the transient whatever this is
    sweep_t_end: float | None = None
    # 0-1 test once per trajectory period (Gottwald & Melbourne: ~1000 samples of a suitably sampled
    # series; the main run's few hundred decorrelated samples give no verdict): a run of this many
    # periods after the transient, for these backends (fe: ~0.03 s per simulated second); 0: not run
    zero_one_periods: int = 0
    zero_one_backends: tuple = ("fe",)

    def bif_transient_periods(self, f: float) -> int:
        """Whole periods at ``f`` [Hz] dropped before the bifurcation samples: t_transient rounded up."""
        return max(1, int(np.ceil(self.t_transient * f - 1e-9)))


PRESETS = {
    "quick": Preset(t_end=40.0, t_transient=10.0, radii=(0.02, 0.05, 0.08, 0.11), omegas=(0.5, 1.0, 1.5708, 2.0, 3.0),
                    n_poses=8, bif_freqs=tuple(np.round(np.linspace(0.02, 0.16, 8), 4)), bif_samples=20,
                    benettin={
                        # fe needs dt <= 1e-3: at 0.01 s its Newmark lets stiff modes ring (docs/fe.md)
                        "fe": {"dt": 1e-3, "t_transient": 5.0, "t_total": 20.0, "renorm_interval": 0.5},
                        # exudyn (generalized-alpha) and mujoco (discrete) damp high modes: their own step
                        "other": {"dt": None, "t_transient": 2.0, "t_total": 8.0, "renorm_interval": 0.5}},
                    zero_one_periods=1000),
    # every backend on the same grids, sized for 10 minutes on 2 cores (issue 14; 565-566 s measured on the idle machine; each part
    # is measured in summary.json "cost" and printed by benchmarks/bench_preset.py). Exudyn and
    # MuJoCo cost 0.07-0.12 s CPU per simulated second (fe 0.002), so the grids are sized by
    # simulated time: sweep records of 52 s (the 20-s transient and 8 periods at the paper's ω;
    # MIN_PERIODS periods at every ω), 8 excitation frequencies over 0.02-0.16 Hz with 6 periods
    # each after the transient (one 200-s period at 0.005 Hz costs as much as a whole exponent
    # sweep), fe's Floquet map 20 x 20 (verdict.SETTINGS). The denser grids: "paper-dense" (hours)
    "paper": Preset(t_end=200.0, t_transient=20.0, radii=(0.01, 0.03, 0.05, 0.07, 0.09, 0.11, 0.13),
                    omegas=(0.25, 0.5, 0.75, 1.0, 1.25, 1.5708, 1.75, 2.0, 2.5, 3.0), n_poses=16,
                    bif_freqs=tuple(np.round(np.linspace(0.02, 0.16, 8), 4)), bif_samples=6, sweep_t_end=52.0,
                    benettin={
                        "fe": {"dt": 1e-3, "t_transient": 5.0, "t_total": 60.0, "renorm_interval": 0.5},
                        "other": {"dt": None, "t_transient": 5.0, "t_total": 30.0, "renorm_interval": 0.5}},
                    sweep_backends=("fe", "exudyn", "mujoco"), n_surrogates=39, zero_one_periods=1000),
    # a tiny run of every part, for the tests
    "smoke": Preset(t_end=8.0, t_transient=2.0, radii=(0.03, 0.05), omegas=(1.0, 1.5708), n_poses=3,
                    bif_freqs=(0.1, 0.16), bif_samples=3,
                    benettin={"fe": {"dt": 1e-3, "t_transient": 1.0, "t_total": 4.0, "renorm_interval": 0.5},
                              "other": {"dt": None, "t_transient": 1.0, "t_total": 2.0, "renorm_interval": 0.5}},
                    n_surrogates=9, zero_one_periods=30),  # 30 periods: the 'too short' path
}

# denser sweeps: 200-s records, 32 excitation frequencies down to 0.005 Hz with 40 periods each,
# the 30 x 30 Floquet map (verdict.SETTINGS); fe alone takes a few minutes, exudyn and mujoco hours
PRESETS["paper-dense"] = replace(PRESETS["paper"], bif_freqs=tuple(np.round(np.linspace(0.005, 0.16, 32), 4)),
                                 bif_samples=40, sweep_t_end=None)


class _Timer:
    """Times one part of the report: its wall time into ``store`` (summary ``wall_s_parts``), this
    process's CPU time into ``store.cpu`` (``cpu_s_parts``) and, for a part that runs sweep points
    in worker processes (``.workers(folder)``), the points' own CPU seconds into ``store.workers``
    (``cpu_s_workers``: sum, largest, count). From these the summary's ``cost`` projects the wall
    time on idle cores, whatever the machine's load was."""

    def __init__(self, store, name):
        self.store, self.name, self.dirs = store, name, []

    def __enter__(self):
        F.say(f"{self.name} ...")
        self.t0, self.c0 = time.perf_counter(), time.process_time()
        return self

    def workers(self, folder):
        self.dirs.append(folder)

    def __exit__(self, *exc):
        dt = time.perf_counter() - self.t0
        self.store[self.name] = self.store.get(self.name, 0.0) + dt
        cpu = getattr(self.store, "cpu", None)
        if cpu is not None:
            cpu[self.name] = cpu.get(self.name, 0.0) + time.process_time() - self.c0
        if self.dirs and getattr(self.store, "workers", None) is not None:
            from ..analysis import sweep_cpu
            pts = [c for d in self.dirs for c in sweep_cpu(d)]
            self.store.workers[self.name] = [float(sum(pts)), float(max(pts, default=0.0)), len(pts)]
        if exc[0] is None:
            F.say(f"{self.name}: {dt:.1f} s")


class _Parts(dict):
    """Wall seconds per part (the dict), with this process's CPU seconds (``cpu``) and the sweep
    workers' (``workers``) beside it."""

    def __init__(self):
        super().__init__()
        self.cpu, self.workers = {}, {}


def cost_projection(S: dict, cores: int = 2, inline: bool = False) -> dict:
    """The report's cost from its measured CPU seconds, and the wall time it projects on ``cores``
    idle cores: every part runs one after the other in this process (its CPU seconds), except
    that a part's sweep points share the cores (their CPU sum over ``cores``, but no less than the
    largest point). Measured CPU rather than wall time, so that the projection does not depend on
    what else loaded the machine (contention still inflates CPU time somewhat). ``inline``: the
    sweep points ran in this process (``jobs=1``), so its CPU seconds already hold theirs."""
    own, workers = dict(S.get("cpu_s_parts", {})), S.get("cpu_s_workers", {})
    if inline:
        own = {k: max(v - workers.get(k, [0.0])[0], 0.0) for k, v in own.items()}
    # this process's whole CPU time (imports, untimed figures and pages too) where it was recorded
    whole = S.get("cpu_s_process")
    if whole is not None:
        own["(untimed: imports, figures, pages)"] = max(
            whole - (sum(v[0] for v in workers.values()) if inline else 0.0) - sum(own.values()), 0.0)
    serial = float(sum(own.values()))
    pooled = {k: max(v[0] / cores, v[1]) for k, v in workers.items()}
    parts = {k: {"cpu_s": round(own.get(k, 0.0), 2), "worker_cpu_s": round(workers.get(k, [0.0])[0], 2),
                 "projected_s": round(own.get(k, 0.0) + pooled.get(k, 0.0), 2)} for k in set(own) | set(pooled)}
    W = float(sum(v[0] for v in workers.values()))
    return {"cores": cores, "cpu_s_this_process": serial, "cpu_s_sweep_workers": W,
            # the sweeps after the serial parts, each spread over the cores (no overlap: an upper bound)
            "projected_wall_s": serial + float(sum(pooled.values())),
            # the sweeps started early (--jobs >= 2: validation/prefetch.py) and packed perfectly
            # beside the serial parts: a lower bound
            "projected_wall_s_overlapped": max(serial, (serial + W) / cores),
            "largest_parts": sorted(((k, v["projected_s"]) for k, v in parts.items()), key=lambda kv: -kv[1])[:8],
            "parts": dict(sorted(parts.items(), key=lambda kv: -kv[1]["projected_s"]))}


def run_report(model="controllable_robot", backends=("fe", "exudyn", "mujoco"), preset="quick", out="out/report",
               jobs: int = 1, scheduler=None) -> dict:
    if preset not in PRESETS:
        raise FlexchaosError(f"unknown preset {preset!r} (choose from {', '.join(PRESETS)})")
    P = PRESETS[preset]
    out = Path(out)
    try:
        (out / "figures").mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise FlexchaosError(f"cannot write to the output folder {out}: {exc.strerror or exc}") from None
    m = load_model(model)
    model_ref = str(resolve(model)) if not hasattr(model, "hash") else m.name
    _refuse_other_model(out, m)
    t_start = time.perf_counter()
    walls = _Parts()
    S = {"model": m.name, "model_hash": m.hash, "preset": preset, "preset_settings": jsonable(P.__dict__),
         "paper": {"f1_computed_hz": m.test_pose.computed_hz, "f1_measured_hz": m.test_pose.measured_hz,
                   "mle_rosenstein": PAPER_MLE}, "backends": {}, "skipped": {}, "checks": [], "wall_s_parts": walls,
         "cpu_s_parts": walls.cpu, "cpu_s_workers": walls.workers,
         "jobs": jobs, "load_average": [round(v, 2) for v in os.getloadavg()]}
    figs: dict = {}
    sims, responses = {}, {}
    for name in backends:
        why = unavailable_reason(name)
        if why:
            F.say(f"skipping {name}: {why}")
            S["skipped"][name] = why
            continue
        with _Timer(walls, f"{name}: build"):
            sims[name] = create(name, m)
        S["backends"][name] = {}
    if not sims:
        raise FlexchaosError("no backend could run: " + "; ".join(f"{k}: {v}" for k, v in S["skipped"].items()))

    # the sweeps do not depend on the main runs: with local workers they start now, in the background
    # (validation/prefetch.py), and the calls below read their points from disk
    sweep_names = [n for n in sims if n in P.sweep_backends]
    specs = _sweep_specs(P, sweep_names, {"model": model_ref, "model_hash": m.hash}, out, m.solver.dt)
    from . import verdict
    stab = verdict.stability_spec(preset, out) if "fe" in sims else None
    # first what the report needs before its sweep section (the robot with a clearance, the stability
    # map), then the sweeps, those with the longest points first (the exponents vs ω start with the
    # slowest motion's long record) and the f1 sweeps' short points last: the two workers stay busy
    # to the end instead of one finishing a long point alone
    order = ([("fe", "clearance_map")] if "fe" in sims else []) + ([("fe", "stability")] if stab else []) \
        + [(n, k) for k in dict.fromkeys([*SWEEP_ORDER, *(k for n in sweep_names for k in specs[n])])
           for n in sweep_names if k in specs[n]]
    prefetch = None
    if jobs > 1 and scheduler is None and order:
        from ..analysis import run_sweep
        from . import robot_clearance
        from .prefetch import Prefetch
        from .stability import stability_map
        items = []
        for n, k in order:
            if k == "clearance_map":
                items.append((robot_clearance.for_report, (m, preset, out), {"jobs": jobs}))
            elif k == "stability":
                items.append((stability_map, (model_ref, *stab), {"jobs": jobs}))
            else:
                _, func, params, folder = specs[n][k]
                items.append((run_sweep, (func, params, folder), {"jobs": jobs, "progress": False}))
        prefetch = Prefetch(items, jobs)
        F.say(f"sweeps started in the background ({len(items)} sweeps, {jobs} workers)")
    try:
        return _run_report_body(S, m, P, preset, sims, figs, walls, out, model_ref, jobs, scheduler, t_start,
                                sweep_names, specs, order, prefetch)
    finally:
        if prefetch is not None:
            prefetch.stop()


def _run_report_body(S, m, P, preset, sims, figs, walls, out, model_ref, jobs, scheduler, t_start,
                     sweep_names, specs, order, prefetch):
    responses = {}
    with _Timer(walls, "linkage figure"):
        figs["linkage"] = F.linkage(m, out)
    with _Timer(walls, "engine-native exports"):
        S["exports"] = _exports(sims, out)

    # 1. modes at the test pose
    modes_all = {}
    for name, sim in sims.items():
        t0 = time.perf_counter()
        with _Timer(walls, f"{name}: modes"):
            md = sim.modes(n=6)
        save(md, out / f"{name}_modes.nc")
        modes_all[name] = md
        f = [float(v) for v in md.frequency_hz.values]
        B = S["backends"][name]
        B["f1_test_pose_hz"], B["frequencies_hz"] = f[0], f
        B["wall_s"] = time.perf_counter() - t0
        suffix = "" if name == "fe" else f".{name}"
        S["checks"].append(check("f1 at the test pose vs the paper's computed 6.84 Hz", name, f[0],
                                 m.test_pose.computed_hz, f"f1_paper_computed{suffix}"))
        S["checks"].append(check("f1 at the test pose vs the paper's measured 6.836 Hz", name, f[0],
                                 m.test_pose.measured_hz, f"f1_paper_measured{suffix}"))
    if "fe" in sims:
        for name in sims:
            if name != "fe":
                S["checks"].append(check("f1 at the test pose vs fe", name, S["backends"][name]["f1_test_pose_hz"],
                                         S["backends"]["fe"]["f1_test_pose_hz"], f"f1_vs_fe.{name}"))

    with _Timer(walls, "mode-shape figure"):
        figs["modes"], S["mode_mac"] = F.modes(m, modes_all, out)
    for pair, d in S["mode_mac"].items():
        a, _, b = pair.partition(" vs ")
        if a == "fe":
            for k, v in enumerate(d["diagonal"]):
                S["checks"].append(check(f"mode {k + 1} shape vs fe (MAC)", b, v, 1.0, "mode_mac_vs_fe"))

    # 2. the response at the paper's settings
    for name, sim in list(sims.items()):
        t0 = time.perf_counter()
        try:
            with _Timer(walls, f"{name}: response ({P.t_end:g} s)"):
                ds = sim.simulate(t_end=P.t_end, progress=True)
        except SimulationError as exc:     # diverged: this backend is reported as failed, the others go on
            F.say(f"{name}: the response run failed: {exc}")
            S["skipped"][name] = f"the response run failed: {exc}"
            del sims[name], S["backends"][name]
            S["checks"] = [c for c in S["checks"] if c["backend"] != name]
            continue
        ds.attrs["wall_s"] = time.perf_counter() - t0
        save(ds, out / f"{name}_response.nc")
        responses[name] = ds
        S["backends"][name]["wall_s"] += time.perf_counter() - t0
        S["backends"][name]["response"] = _response_summary(ds, P)
    if not sims:
        raise FlexchaosError("no backend produced a response: " + "; ".join(f"{k}: {v}" for k, v in S["skipped"].items()))
    if "fe" in responses:
        ref = S["backends"]["fe"]["response"]
        for name in responses:
            if name == "fe":
                continue
            r = S["backends"][name]["response"]
            for v in ("x", "y"):
                S["checks"].append(check(f"RMS of wrist {v} vs fe", name, r["rms"][v], ref["rms"][v], f"rms_vs_fe.{name}"))
            S["checks"].append(check("dominant response frequency vs fe", name, r["dominant_hz"], ref["dominant_hz"],
                                     f"dominant_frequency_vs_fe.{name}"))
    with _Timer(walls, "animation"):
        figs["animation"], S["animation"] = F.animation(m, sims, out)
    figs["response"] = F.response(responses, out)
    figs["phase"] = F.phase(responses, P, out)

    # 3. chaos indicators on the main run
    from ..analysis import benettin_lle, surrogate_test
    ros_all = {}
    # per backend, the Rosenstein curves already computed on its response: the paper-style estimates
    # and the sensitivity rows that embed the same series the same way reuse them (the same numbers)
    ros_cache = {name: {} for name in responses}
    for name, ds in responses.items():
        with _Timer(walls, f"{name}: Rosenstein, 0-1 test, surrogates"):
            d = ds.sel(time=slice(P.t_transient, None))
            B = S["backends"][name]
            # an input the estimator refuses (e.g. too short) is said, not hidden
            ros, errors = rosenstein_sets(d, keep_errors=True, cache=ros_cache[name])
            if errors:
                B["rosenstein_errors"] = errors
            ros_all[name] = ros
            B["mle_rosenstein"] = {k: _f(ros[k].mle) if k in ros else None for k in (*CHANNELS, "combined")}
            B["rosenstein"] = {k: _ros_summary(r) for k, r in ros.items()}
            B["zero_one"] = {"main_run": {c: _zero_one_summary(z) for c, z in zero_one_channels(d, seed=0).items()}}
            B["zero_one_K"] = {c: B["zero_one"]["main_run"][c]["K"] for c in CHANNELS}
            sur = surrogate_test(d, channel="x", null="iaaft", n_surrogates=P.n_surrogates, seed=0)
            B["surrogate_x"] = {"p_value": sur.p_value, "rejected": bool(sur.rejected), "rank": int(sur.rank),
                                "n_surrogates": sur.n_surrogates, "null": sur.null}
    figs["divergence"] = F.divergence(ros_all, out, PAPER_MLE)
    for name, sim in sims.items():
        if name not in P.zero_one_backends or P.zero_one_periods < 1:
            continue
        with _Timer(walls, f"{name}: 0-1 test once per period ({P.zero_one_periods} periods)"):
            B = S["backends"][name]
            try:
                strobe = _zero_one_stroboscopic(sim, P)
            except SimulationError as exc:
                B["zero_one"]["once_per_period"] = {"error": str(exc)}
                continue
            B["zero_one"]["once_per_period"] = strobe
            B["zero_one_K"] = {c: strobe[c]["K"] for c in CHANNELS}
    for name, sim in sims.items():
        with _Timer(walls, f"{name}: model-based exponent (Benettin)"):
            b = P.benettin.get(name, P.benettin["other"])
            try:
                system = sim.dynamical_system(t_end=b["t_transient"] + b["t_total"] + 1.0, dt=b["dt"])
                res = benettin_lle(system, renorm_interval=b["renorm_interval"], t_total=b["t_total"],
                                   t_transient=b["t_transient"], t_align=b["t_total"] / 2, seed=0)
                S["backends"][name]["mle_model"] = res.exponent
                S["backends"][name]["benettin"] = {"exponent": res.exponent, "running_final": float(res.running[-1]),
                                                   "stderr": res.stderr, "t_align": res.t_align,
                                                   **{k: v for k, v in b.items()}}
            except (NotImplementedError, SimulationError) as exc:
                S["backends"][name]["mle_model"] = None
                S["backends"][name]["benettin"] = {"error": str(exc)}
    if "fe" in sims and S["backends"]["fe"].get("mle_model") is not None:
        decay = tasks.modal_decay_rate(sims["fe"])
        S["backends"]["fe"]["modal_decay_rate"] = decay
        S["checks"].append(check("model-based exponent vs −ζ1ω1 of the frozen structure", "fe",
                                 S["backends"]["fe"]["mle_model"], decay, "model_lle_vs_modal_decay.fe"))

    # 3b. the ground truth (validation/verdict.py): Floquet exponents, the paper-style Rosenstein, fe's stability map
    from . import verdict

    def timer(label):
        return _Timer(walls, label)
    verdict.floquet_indicators(S, sims, preset, timer=timer)
    ros_paper = verdict.paper_style_rosenstein(S, responses, ros_all, P.t_transient, caches=ros_cache)
    figs["divergence_paper_style"] = verdict.fig_paper_style(ros_paper, out, F.save, F.figure_class())
    if "fe" in sims:
        with _Timer(walls, "fe: Fig. 5 computed (frozen poses, Floquet frequency)"):
            gs = None if preset == "smoke" else create("fe", m, geometric_stiffness=True)
            verdict.fig5_computed(S, sims["fe"], model_ref, m.hash, P.radii, P.omegas, P.n_poses, gs_sim=gs)
        figs["fig5_computed"] = verdict.fig_fig5(S, out, F.save, F.figure_class())
        # Fig. 5 over a fixed window, and the assumptions table (validation/fig5_window.py, assumptions.py)
        from . import assumptions, fig5_window
        with _Timer(walls, "fe: Fig. 5 over a fixed window"):
            fig5_window.fig5_window(S, sims["fe"], P.radii, P.omegas, P.n_poses)
        S["assumptions"] = assumptions.for_report(m, preset, P, timer=timer)
        figs["fig5_window"] = fig5_window.fig_fig5_window(S, out, F.save, F.figure_class())
        from . import robot_clearance
        if prefetch is not None:        # its points: computed in the background, read here
            prefetch.wait(order.index(("fe", "clearance_map")))
        with _Timer(walls, "fe: the robot with a clearance joint (load boundary, map)") as t:
            cm = robot_clearance.for_report(m, preset, out, jobs=jobs, scheduler=scheduler)
            for d in sorted((out / "sweeps" / "clearance_map" / "points" / "runs").glob("*")):
                t.workers(d)           # its map points' CPU seconds (run_sweep folders)
        if cm is not None:
            S["clearance_map"] = cm
            figs["clearance_map"] = robot_clearance.fig_clearance_map(S, out, F.save, F.figure_class())
    for name, ds in responses.items():
        with _Timer(walls, f"{name}: Rosenstein sensitivity"):
            S["backends"][name]["rosenstein_sensitivity"] = verdict.rosenstein_sensitivity(
                ds, t_transient=P.t_transient, quick=preset == "smoke", cache=ros_cache.pop(name))
    if "fe" in sims:     # fe's stability map (a sweep: the prefetch may have computed it)
        if prefetch is not None and ("fe", "stability") in order:
            prefetch.wait(order.index(("fe", "stability")))
        verdict.stability(S, preset, model_ref, out, jobs=jobs, scheduler=scheduler, timer=timer, sim=sims["fe"])
        figs["stability"] = verdict.fig_stability(S, out, F.save, F.figure_class())

    # 4. sweeps: f1 along the trajectory (Fig. 5), exponents vs R and ω (Figs. 13-14), bifurcation (Fig. 12)
    from ..analysis import run_sweep
    sw = {}
    for name in [n for n in sweep_names if n in sims]:     # not a backend whose response failed
        sw[name] = {}
        for key, (label, func, params, folder) in specs[name].items():
            if prefetch is not None:
                prefetch.wait(order.index((name, key)))
            with _Timer(walls, f"{name}: {label}") as t:
                t.workers(folder)
                sw[name][key] = run_sweep(func, params, folder, jobs=jobs, scheduler=scheduler, progress=True)
        S["backends"][name]["sweeps"] = _sweep_summary(sw[name], P)
    figs.update(F.sweeps(sw, P, out))

    # 5. verdict, provenance, output
    S["verdict"] = verdict.verdicts(S)
    S["provenance"] = {"versions": package_versions("exudyn", "mujoco", "pin", "numba"),
                       "model_hash": m.hash, "model": model_ref, "settings": {n: json.loads(ds.attrs["settings"])
                                                                          for n, ds in responses.items()},
                       "seeds": {"zero_one": 0, "surrogates": 0, "benettin": 0, "sweeps": 0}}
    if jobs > 1 and scheduler is None:      # the local sweep workers' thread pools (analysis.sweep.WORKER_THREADS)
        from ..analysis.sweep import worker_threads
        S["provenance"]["sweep_workers"] = {"jobs": jobs, "threads": worker_threads()}
    S["wall_s"] = time.perf_counter() - t_start
    S["cpu_s_process"] = time.process_time()
    S["cost"] = cost_projection(S, cores=2, inline=jobs == 1 and scheduler is None)
    F.write_text(out / "summary.json", json.dumps(jsonable(S), indent=2, allow_nan=False))
    F.write_text(out / "report.md", page.markdown(S, figs, out))
    F.write_text(out / "index.html", page.html_page(S, figs, out))
    F.say(f"written to {out} in {S['wall_s']:.1f} s")
    return S


# ---------------------------------------------------------------------------- helpers
def _refuse_other_model(out: Path, m):
    """An output folder holds the results of one model: refuse to resume or mix in another."""
    found = []
    summary = out / "summary.json"
    if summary.is_file():
        try:
            old = json.loads(summary.read_text())
            found.append((summary, old.get("model"), old.get("model_hash")))
        except (OSError, ValueError):
            pass                 # unreadable: rewritten at the end of this run
    for manifest in sorted((out / "sweeps").glob("*/sweep.json")):
        try:
            params = json.loads(manifest.read_text()).get("params") or []
        except (OSError, ValueError, AttributeError):
            continue             # run_sweep checks every point of such a folder itself
        hashes = {p.get("model_hash") for p in params if isinstance(p, dict)}
        found += [(manifest, None, h) for h in hashes if h is not None]
    for nc in sorted(out.glob("*.nc")):
        try:
            import xarray as xr
            with xr.open_dataset(nc, engine="h5netcdf") as ds:
                found.append((nc, ds.attrs.get("model_name"), ds.attrs.get("model_hash")))
        except Exception:
            continue             # a truncated file from a crash: rewritten by this run
    for path, name, h in found:
        if h is not None and h != m.hash:
            raise FlexchaosError(
                f"{out} holds results for another model ({path.relative_to(out)}: "
                f"{'model ' + repr(name) + ', ' if name else ''}hash {h}); this run is for model {m.name!r} "
                f"(hash {m.hash}). Results of different models are never mixed: use another --out or remove {out}")


def _digest(params) -> str:
    import hashlib
    return hashlib.sha256(json.dumps(jsonable(params), sort_keys=True).encode()).hexdigest()[:8]


def _zero_one_summary(z) -> dict:
    return {"K": _f(z.K), "verdict": z.verdict, "n_used": int(z.n_used), "sampling": z.sampling,
            "notes": list(z.notes)}


def _zero_one_stroboscopic(sim, P) -> dict:
    """The 0-1 test on the wrist response sampled once per trajectory period T = 2 pi / omega over
    ``P.zero_one_periods`` periods after the transient (the stroboscopic map of the forced system)."""
    from ..analysis._util import AnalysisInputError
    from ..analysis.phase import stroboscopic
    from ..analysis.zero_one import zero_one_test
    omega = sim.model.trajectory.omega
    period = 2 * np.pi / omega
    t_end = P.t_transient + (P.zero_one_periods + 1) * period
    ds = sim.simulate(t_end=t_end, progress=True)
    st = stroboscopic(ds["time"].values, np.column_stack([ds[c].values for c in CHANNELS]), omega=omega,
                      t_transient=P.t_transient)
    how = f"once per trajectory period T = {period:.4g} s after {P.t_transient:g} s, {st.values.shape[0]} periods"
    out = {}
    for k, c in enumerate(CHANNELS):
        try:
            out[c] = {**_zero_one_summary(zero_one_test(st.values[:, k], subsample=1, seed=0)), "sampling": how}
        except AnalysisInputError as exc:     # fewer samples than the test takes at all
            out[c] = {"K": None, "verdict": "too short", "n_used": int(st.values.shape[0]), "sampling": how,
                      "notes": [str(exc)]}
    return out


def _f(x):
    return None if x is None or not np.isfinite(x) else float(x)


def _response_summary(ds, P):
    from ..analysis import amplitude_spectrum
    d = ds.sel(time=slice(P.t_transient, None))
    sp = amplitude_spectrum(ds["y"].values, float(ds.time[1] - ds.time[0]))
    peaks = sp.peaks(3)
    dom = float(peaks[0][0]) if len(peaks) else float("nan")
    return {"rms": {v: float(np.sqrt(np.mean(ds[v].values ** 2))) for v in CHANNELS},
            "rms_after_transient": {v: float(np.sqrt(np.mean(d[v].values ** 2))) for v in CHANNELS},
            "std_after_transient": {v: float(np.std(d[v].values)) for v in CHANNELS},
            "dominant_hz": dom, "peaks": [[float(a) for a in p[:2]] for p in peaks],
            "wall_s": ds.attrs.get("wall_s")}


def _ros_summary(r):
    return {k: _f(v) if isinstance(v, float) else v for k, v in
            {"mle": r.mle, "exponential_divergence": bool(r.exponential_divergence), "divergence_rise": r.divergence_rise,
             "r2": r.r2, "fit_range": list(r.fit_range), "delay": r.delay, "embedding_dimension": r.embedding_dimension,
             "mean_period": r.mean_period, "n_points": r.n_points}.items()}


def _sweep_specs(P, names, base, out, dt) -> dict:
    """{backend: {key: (label, func, params, folder)}}: the report's sweeps, each in a folder keyed
    by its parameters (a changed preset computes anew beside the old points instead of being
    refused; the same one resumes)."""
    t_sweep = P.sweep_t_end or P.t_end
    specs = {}
    for name in names:
        b = {**base, "backend": name}
        # key: (label, folder name, task, params)
        d = {"f1_R": ("f1 along the trajectory vs R", "f1_R", tasks.f1_along_trajectory,
                      [{**b, "radius": float(R), "n_poses": P.n_poses} for R in P.radii]),
             "mle_R": ("exponents vs R", "mle_R", tasks.chaos_indicators,
                       [{**b, "radius": float(R), "t_end": t_sweep, "t_transient": P.t_transient} for R in P.radii]),
             # at least MIN_PERIODS trajectory periods after the transient, so that slow motions leave
             # Rosenstein enough samples beyond its temporal exclusion (one mean period)
             "mle_w": ("exponents vs ω", "mle_w", tasks.chaos_indicators,
                       [{**b, "omega": float(w), "t_end": max(t_sweep, P.t_transient + MIN_PERIODS * 2 * np.pi / w),
                         "t_transient": P.t_transient} for w in P.omegas]),
             "bif": ("bifurcation over the excitation frequency", "bifurcation", tasks.bifurcation_point,
                     [{**b, "frequency_hz": float(f), "transient_periods": P.bif_transient_periods(f),
                       "samples": P.bif_samples, "dt": dt} for f in P.bif_freqs])}
        specs[name] = {k: (label, func, params, out / "sweeps" / f"{name}_{folder}-{_digest(params)}")
                       for k, (label, folder, func, params) in d.items()}
    return specs


def _sweep_summary(sw, P):
    from ..analysis import FailedPoint

    def val(r, path):
        if isinstance(r, FailedPoint):
            return None
        for p in path:
            r = r[p]
        return r

    out = {"R": list(P.radii), "omega": list(P.omegas),
           "f1_mean_vs_R": [val(r, ["f1_mean"]) for r in sw["f1_R"]]}
    for key, res in (("R", sw["mle_R"]), ("omega", sw["mle_w"])):
        out[f"mle_vs_{key}"] = {c: [val(r, [c, "mle"]) for r in res] for c in ("x", "y", "rz", "combined")}
        out[f"divergent_vs_{key}"] = {c: [val(r, [c, "exponential_divergence"]) for r in res]
                                      for c in ("x", "y", "rz", "combined")}
    out["bifurcation"] = {"frequency_hz": list(P.bif_freqs),
                          "spread": {ch: [None if isinstance(r, FailedPoint) else
                                          float(np.ptp(np.asarray(r[ch])[r["transient_periods"]:]))
                                          for r in sw["bif"]] for ch in CHANNELS}}
    # a failed point is a gap in its figure and a line with its reason here, never a number
    out["failed_points"] = [{"sweep": key, "index": r.index, "error": r.error,
                             "params": {k: v for k, v in r.params.items() if k not in ("model", "model_hash")}}
                            for key, res in sw.items() for r in res if isinstance(r, FailedPoint)]
    return out


def _exports(sims, out):
    """{backend: file}: each engine's own form of the system at the test pose ({name}_model.xml /
    .py, see ``flexchaos export``), for MuJoCo's viewer and Exudyn's renderer; none for a model
    with clearance joints (the engines' files would have them open)."""
    from ..backends.export import EXPORTERS, export_text
    files = {}
    for name, sim in sims.items():
        if name in EXPORTERS and not sim.model.clearance_joints():
            p = out / f"{name}_model{EXPORTERS[name][2]}"
            F.write_text(p, export_text(sim))
            files[name] = p.name
    return files


# ---------------------------------------------------------------------------- documents