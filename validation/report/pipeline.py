"""``flexchaos report``: every installed backend on one model -> data, figures, checks, verdict.

The report is the sections of :mod:`.sections` that apply to the model, in order (each one
timed, progress on stderr). Sweeps go through ``analysis.run_sweep`` (``jobs``/``scheduler``;
resumable: each point is kept in ``DIR/sweeps/``); with ``jobs >= 2`` they start in the background
as soon as the backends are built (:mod:`.prefetch`). Output: ``index.html`` (self-contained),
``report.md``, ``summary.json``, NetCDF files and ``figures/*.png``."""

from __future__ import annotations

import json
import os
import time
from pathlib import Path

from ...backends import create, unavailable_reason
from ...errors import FlexchaosError
from ...models import load_model
from ...models.loader import resolve
from ...results import jsonable, package_versions
from . import page
from .figures import say, write_text
from .presets import plan as make_plan
from .section import Context, Parts, Timer
from .sections import SECTIONS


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
            # the sweeps started early (--jobs >= 2: validation/report/prefetch.py) and packed perfectly
            # beside the serial parts: a lower bound
            "projected_wall_s_overlapped": max(serial, (serial + W) / cores),
            "largest_parts": sorted(((k, v["projected_s"]) for k, v in parts.items()), key=lambda kv: -kv[1])[:8],
            "parts": dict(sorted(parts.items(), key=lambda kv: -kv[1]["projected_s"]))}


def run_report(model="controllable_robot", backends=("fe", "exudyn", "mujoco"), preset="quick", out="out/report",
               jobs: int = 1, scheduler=None) -> dict:
    m = load_model(model)
    P = make_plan(m, preset)
    out = Path(out)
    try:
        (out / "figures").mkdir(parents=True, exist_ok=True)
        probe = out / ".write-test"
        probe.write_text("")
        probe.unlink()
    except OSError as exc:
        raise FlexchaosError(f"cannot write to the output folder {out}: {exc.strerror or exc}") from None
    model_ref = str(resolve(model)) if not hasattr(model, "hash") else m.name
    _refuse_other_model(out, m)
    t_start = time.perf_counter()
    walls = Parts()
    S = {"model": m.name, "model_hash": m.hash, "preset": preset, "preset_settings": jsonable(P.recorded())}
    if m.publication is not None:
        S["paper"] = {"f1_computed_hz": m.test_pose.computed_hz, "f1_measured_hz": m.test_pose.measured_hz,
                      "mle_rosenstein": dict(m.publication.rosenstein_mle)}
    S["references"] = [{"quantity": r.quantity + (f" (mode {r.mode})" if r.quantity in ("frequency_hz", "damping_ratio")
                                                   else f" ({r.channel})" if r.channel else ""),
                        "value": r.value, "label": r.label, "source": r.source} for r in m.references]
    S.update({"backends": {}, "skipped": {}, "checks": [], "wall_s_parts": walls, "cpu_s_parts": walls.cpu,
              "cpu_s_workers": walls.workers, "jobs": jobs, "load_average": [round(v, 2) for v in os.getloadavg()]})
    sims = {}
    for name in backends:
        why = unavailable_reason(name)
        if why:
            say(f"skipping {name}: {why}")
            S["skipped"][name] = why
            continue
        with Timer(walls, f"{name}: build"):
            sims[name] = create(name, m)
        S["backends"][name] = {}
    if not sims:
        raise FlexchaosError("no backend could run: " + "; ".join(f"{k}: {v}" for k, v in S["skipped"].items()))
    ctx = Context(model=m, model_ref=model_ref, plan=P, out=out, S=S, sims=sims, jobs=jobs, scheduler=scheduler,
                  walls=walls)
    active = [s for s in SECTIONS if s.applies(ctx)]
    S["sections"] = [s.name for s in active]
    # the sweeps do not depend on the main runs: with local workers they start now, in the background
    # (prefetch.py), and the sections' own run_sweep calls read their points from disk
    items = [it for s in active for it in s.sweeps(ctx)]
    if jobs > 1 and scheduler is None and items:
        from .prefetch import Prefetch
        ctx.prefetch_keys = [k for k, _ in items]
        ctx.prefetch = Prefetch([it for _, it in items], jobs)
        say(f"sweeps started in the background ({len(items)} sweeps, {jobs} workers)")
    try:
        for s in active:
            if s.applies(ctx):      # asked again: a backend whose response run failed may change what applies
                s.compute(ctx)
    finally:
        if ctx.prefetch is not None:
            ctx.prefetch.stop()
    S["provenance"] = {"versions": package_versions("exudyn", "mujoco", "pin", "numba"),
                       "model_hash": m.hash, "model": model_ref,
                       "settings": {n: json.loads(ds.attrs["settings"]) for n, ds in ctx.responses.items()},
                       "seeds": {"zero_one": 0, "surrogates": 0, "benettin": 0, "sweeps": 0}}
    if jobs > 1 and scheduler is None:      # the local sweep workers' thread pools (analysis.sweep.WORKER_THREADS)
        from ...analysis.sweep import worker_threads
        S["provenance"]["sweep_workers"] = {"jobs": jobs, "threads": worker_threads()}
    S["wall_s"] = time.perf_counter() - t_start
    S["cpu_s_process"] = time.process_time()
    S["cost"] = cost_projection(S, cores=2, inline=jobs == 1 and scheduler is None)
    figs = ctx.figs
    write_text(out / "summary.json", json.dumps(jsonable(S), indent=2, allow_nan=False))
    write_text(out / "report.md", page.markdown(S, figs, out))
    write_text(out / "index.html", page.html_page(S, figs, out))
    say(f"written to {out} in {S['wall_s']:.1f} s")
    return S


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
