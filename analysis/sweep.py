"""Parameter sweeps and bifurcation diagrams through one executor interface.

* local processes (``jobs=N``, :class:`concurrent.futures.ProcessPoolExecutor`; ``jobs=1`` runs
  in-process) or a ``dask.distributed`` cluster (``scheduler="tcp://..."`` or a Client);
  the same code path (submit + as-completed) for both;
* every point's result is written to the sweep folder as soon as it finishes (temporary file +
  ``os.replace``), so an interrupted sweep resumes with only the missing points;
* per-point seeds from ``numpy.random.SeedSequence(seed).spawn(n)``: results do not depend on the
  worker count or order;
* a failed point is recorded (``status: failed`` with its reason) and the sweep goes on;
* a point whose worker died (killed process, lost dask worker) is not the point's failure: it is
  submitted again on a fresh executor (``max_retries``) and never written as failed;
* a point file is used only if it is a well-formed record for the same parameters and seed; a
  file cut short by an older crash, or written for other settings, is recomputed.

Folder layout: ``sweep.json`` (parameters, seed, function name), ``point_00000.json`` per point
(dict results inline) and ``point_00000.nc`` for Dataset results.
"""

from __future__ import annotations

import functools
import json
import sys
import time
import traceback
from concurrent.futures import ProcessPoolExecutor, as_completed
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Callable, Sequence

import numpy as np

from ._util import AnalysisInputError, jsonable

MANIFEST = "sweep.json"
COSTS = "cpu_s.jsonl"      # what each point cost (see sweep_cpu); not a result


# --------------------------------------------------------------------------- executors

class _InlineExecutor:
    """jobs=1: run each point in this process when its result is asked for."""

    class _Done:
        def __init__(self, fn, args):
            self._fn, self._args = fn, args

        def result(self):
            return self._fn(*self._args)

    def submit(self, fn, *args):
        return self._Done(fn, args)

    def as_completed(self, futures):
        return iter(futures)

    def close(self):
        pass


#: the thread pools of the numerical libraries in each local worker process: ``jobs`` workers are
#: meant to fill ``jobs`` cores, so a worker's BLAS threads would only compete with the other
#: workers (OpenBLAS threads spin while they wait: on 2 cores, 2 workers with 2 BLAS threads each
#: spent up to 10x the CPU time of one thread on Exudyn's eigenvalue problems). A variable already
#: set in the environment is left as it is. One thread also makes a worker's numbers independent
#: of the machine's core count (a threaded BLAS splits its work, and its rounding, by the threads).
WORKER_THREADS = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}


def worker_threads() -> dict:
    """The thread settings local worker processes run with (:data:`WORKER_THREADS` unless the
    environment sets them): what a report records in its provenance."""
    import os
    return {k: os.environ.get(k, v) for k, v in WORKER_THREADS.items()}


def _start_forkserver():
    """Start this process's fork server (once) with :func:`worker_threads` in its environment:
    the workers fork from it, so they import numpy and its BLAS with these settings. The
    environment of this process itself is restored at once."""
    import os
    from multiprocessing import forkserver
    saved = {k: os.environ.get(k) for k in WORKER_THREADS}
    try:
        os.environ.update(worker_threads())
        forkserver.ensure_running()
    finally:
        for k, v in saved.items():
            if v is None:
                os.environ.pop(k, None)
            else:
                os.environ[k] = v


class _PoolExecutor:
    def __init__(self, jobs: int):
        import multiprocessing as mp
        # forkserver: workers fork from a server that has imported numpy, scipy and flexchaos once,
        # instead of each spawned worker importing them again (about 1-2 s each on this machine)
        methods = mp.get_all_start_methods()
        if "forkserver" in methods:
            ctx = mp.get_context("forkserver")
            ctx.set_forkserver_preload(["numpy", "scipy.spatial", "flexchaos.analysis", "flexchaos.results"])
            _start_forkserver()
        else:
            ctx = mp.get_context("spawn")
        self._pool = ProcessPoolExecutor(max_workers=jobs, mp_context=ctx)

    def submit(self, fn, *args):
        return self._pool.submit(fn, *args)

    def as_completed(self, futures):
        return as_completed(futures)

    def close(self):
        self._pool.shutdown(wait=True, cancel_futures=True)


class _DaskExecutor:
    def __init__(self, scheduler):
        from distributed import Client, as_completed as dask_completed
        self._as_completed = dask_completed
        if isinstance(scheduler, Client):
            self._client, self._own = scheduler, False
        else:
            self._client, self._own = Client(scheduler), True

    def submit(self, fn, *args):
        return self._client.submit(fn, *args, pure=False)

    def as_completed(self, futures):
        return self._as_completed(futures)

    def close(self):
        if self._own:
            self._client.close()


class _SharedPool:
    """One pool of ``jobs`` local processes for every sweep run inside :func:`shared_pool`: the
    workers and what they import or build (engines, compiled kernels, ``tasks.simulator``'s
    cache) outlive a sweep. It behaves as a pool of its own towards each sweep (:meth:`use`):
    a sweep that ends normally leaves the workers running; one that ends with points still
    pending (an exception, an interrupt) shuts the pool down, and so does a pool broken by a
    dead worker, so the next submission starts a fresh one (the lost points' retry too)."""

    def __init__(self, jobs: int):
        self.jobs, self._pool, self.started = int(jobs), None, 0

    def use(self):
        return _SharedUse(self)

    def _submit(self, fn, *args):
        from concurrent.futures.process import BrokenProcessPool
        if self._pool is None:
            self._pool, self.started = _PoolExecutor(self.jobs), self.started + 1
        try:
            return self._pool.submit(fn, *args)
        except BrokenProcessPool:      # a worker died in an earlier sweep: a fresh pool
            self.discard()
            return self._submit(fn, *args)

    def discard(self):
        if self._pool is not None:
            pool, self._pool = self._pool, None
            pool.close()


class _SharedUse:
    """One sweep's view of a :class:`_SharedPool`."""

    def __init__(self, shared: _SharedPool):
        self._shared, self._futures = shared, []

    def submit(self, fn, *args):
        fut = self._shared._submit(fn, *args)
        self._futures.append(fut)
        return fut

    def as_completed(self, futures):
        return as_completed(futures)

    def close(self):
        from concurrent.futures.process import BrokenProcessPool
        broken = False
        for f in self._futures:
            if not f.done():
                broken = True           # the sweep stopped early: its points must not run on
            elif not f.cancelled() and isinstance(f.exception(), BrokenProcessPool):
                broken = True
        if broken:
            self._shared.discard()


_SHARED: _SharedPool | None = None


class shared_pool:
    """``with shared_pool(jobs):`` every :func:`run_sweep` with that ``jobs`` (local processes, no
    scheduler) inside the block uses one pool instead of starting its own, so the workers'
    start-up (imports, compiled kernels, the backends they build) is paid once, not once per
    sweep. Results and files are the same as with a pool per sweep (each point's seed and
    parameters are its own); each point's CPU seconds stay its worker's (the first point of a
    worker carries the worker's start-up, now once per worker). Nested blocks reuse the outer
    pool; the pool is shut down when the outermost block ends."""

    def __init__(self, jobs: int):
        self.jobs = int(jobs)
        self._owner = False

    def __enter__(self):
        global _SHARED
        if _SHARED is None and self.jobs > 1:
            _SHARED, self._owner = _SharedPool(self.jobs), True
        return _SHARED

    def __exit__(self, *exc):
        global _SHARED
        if self._owner:
            pool, _SHARED = _SHARED, None
            pool.discard()


def make_executor(jobs: int = 1, scheduler=None):
    """The executor for ``jobs`` local processes, or a dask cluster if ``scheduler`` is given;
    inside :class:`shared_pool` with the same ``jobs``, a sweep's view of that one pool."""
    if scheduler is not None:
        return _DaskExecutor(scheduler)
    if jobs is None or int(jobs) <= 1:
        return _InlineExecutor()
    if _SHARED is not None and _SHARED.jobs == int(jobs):
        return _SHARED.use()
    return _PoolExecutor(int(jobs))


# --------------------------------------------------------------------------- points

@dataclass(frozen=True)
class FailedPoint:
    """A point whose function raised; ``error`` is ``"Type: message"``."""

    index: int
    params: dict
    error: str
    traceback: str = ""

    def to_dict(self):
        return {"status": "failed", "index": self.index, "params": self.params, "error": self.error,
                "traceback": self.traceback}


_STARTED = False   # has this worker process run a point yet?


def _run_point(func, params, seed, index):
    """Top-level (picklable) worker: returns ("ok", result, cpu_s) or ("failed", message,
    traceback, cpu_s); cpu_s is the worker's CPU time for the point (``time.process_time``), and
    for the first point of a worker process its start-up too (the imports, since the process began)."""
    global _STARTED
    import multiprocessing as mp
    c0 = time.process_time()
    start = 0.0 if _STARTED or mp.parent_process() is None else c0
    _STARTED = True
    try:
        return ("ok", func(params, seed), time.process_time() - c0 + start)
    except Exception as exc:   # a failed point is a result, not a crash
        return ("failed", f"{type(exc).__name__}: {exc}", traceback.format_exc(limit=5),
                time.process_time() - c0 + start)


def point_seeds(seed: int, n: int) -> list[int]:
    """Independent 63-bit integer seeds for ``n`` points from ``SeedSequence(seed).spawn(n)``."""
    return [int(s.generate_state(1, dtype=np.uint64)[0] >> np.uint64(1))
            for s in np.random.SeedSequence(seed).spawn(n)]


def _atomic_write_bytes(path: Path, data: bytes):
    """Temporary file + fsync + rename; a full disk or unwritable folder is a FlexchaosError."""
    from flexchaos.results import write_bytes_atomic
    write_bytes_atomic(path, data)


def _point_path(out: Path, i: int, ext: str = "json") -> Path:
    return out / f"point_{i:05d}.{ext}"


def _write_point(out: Path, i: int, params: dict, seed: int, outcome):
    if outcome[0] == "ok":
        res = outcome[1]
        if hasattr(res, "to_netcdf"):      # an xarray Dataset
            from flexchaos.results import save
            save(res, _point_path(out, i, "nc"))
            rec = {"status": "ok", "index": i, "params": params, "seed": seed, "dataset": _point_path(out, i, "nc").name}
        else:
            if hasattr(res, "to_dict"):
                res = res.to_dict()
            rec = {"status": "ok", "index": i, "params": params, "seed": seed, "result": jsonable(res)}
    else:
        rec = {"status": "failed", "index": i, "params": params, "seed": seed, "error": outcome[1],
               "traceback": outcome[2]}
    _atomic_write_bytes(_point_path(out, i), json.dumps(rec).encode())
    # the point's cost beside it, not in it: results are byte-identical between runs, timings are
    # not. One line per computed point in one file of the folder (this process is its only writer;
    # a recomputed point's later line wins, a line cut short by a crash is skipped)
    try:
        with open(out / COSTS, "a") as fh:
            fh.write(json.dumps({"index": i, "cpu_s": round(float(outcome[-1]), 6)}) + "\n")
    except OSError as exc:
        from flexchaos.errors import FlexchaosError
        raise FlexchaosError(f"cannot write {out / COSTS}: {exc.strerror or exc}") from None


def _read_point(out: Path, i: int, params=None, seed=None):
    """The stored result of point ``i``, or None when it must be (re)computed: no file, a file cut
    short by an older crash (invalid JSON or NetCDF), a malformed record, or one written for other
    parameters or another seed than ``params``/``seed`` (when given)."""
    p = _point_path(out, i)
    try:
        rec = json.loads(p.read_text())
    except (OSError, ValueError):
        return None
    if not isinstance(rec, dict) or rec.get("index") != i or rec.get("status") not in ("ok", "failed"):
        return None
    if params is not None and rec.get("params") != jsonable(params):
        return None
    if seed is not None and rec.get("seed") != seed:
        return None
    if rec["status"] == "failed":
        if not isinstance(rec.get("error"), str):
            return None
        return FailedPoint(i, rec.get("params", {}), rec["error"], rec.get("traceback", ""))
    if "dataset" in rec:
        from flexchaos.results import load
        try:
            return load(out / str(rec["dataset"]))
        except Exception:
            return None
    return rec["result"] if "result" in rec else None


def sweep_cpu(out_dir) -> list[float]:
    """The CPU seconds each point of the sweep folder ``out_dir`` took where it was computed
    (``time.process_time`` in its worker; the folder's ``cpu_s.jsonl``, the last line per point),
    in point order; points without one are left out. What a sweep costs, whatever ran it: a pool,
    dask, or this process."""
    by_point = {}
    try:
        lines = (Path(out_dir) / COSTS).read_text().splitlines()
    except OSError:
        return []
    for line in lines:
        try:
            rec = json.loads(line)
            by_point[int(rec["index"])] = float(rec["cpu_s"])
        except (ValueError, KeyError, TypeError):
            continue
    return [by_point[i] for i in sorted(by_point)]


def _difference(old, new) -> str:
    """What differs between a folder's manifest and the requested sweep, in words."""
    if not isinstance(old, dict):
        return "an unreadable manifest"
    if old.get("seed") != new["seed"]:
        return f"seed {old.get('seed')} instead of {new['seed']}"
    op, np_ = old.get("params") or [], new["params"]
    if len(op) != len(np_):
        return f"{len(op)} points instead of {len(np_)}"
    for k, (a, b) in enumerate(zip(op, np_)):
        if a != b:
            keys = sorted(key for key in set(a) | set(b) if a.get(key) != b.get(key))
            return (f"point {k} differs in {', '.join(keys)}: "
                    + "; ".join(f"{key} {a.get(key)!r} there, {b.get(key)!r} here" for key in keys[:3]))
    return "other parameters"


def _func_name(func) -> str:
    f = func.func if isinstance(func, functools.partial) else func
    return f"{getattr(f, '__module__', '?')}.{getattr(f, '__qualname__', repr(f))}"


def run_sweep(func: Callable[[dict, int], Any], params: Sequence[dict], out_dir, *, jobs: int = 1,
              scheduler=None, seed: int = 0, progress: bool = True, retry_failed: bool = False,
              max_retries: int = 2) -> list:
    """Run ``func(params[i], seed_i)`` for every point, resumably, and return the results in order.

    Parameters
    ----------
    func : callable
        A picklable top-level function (or ``functools.partial`` of one) returning a
        JSON-serialisable dict (or an object with ``to_dict``) or an :class:`xarray.Dataset`.
    params : list of dict
        JSON-serialisable parameters, one dict per point.
    out_dir : path
        The sweep folder; created if needed. A folder holding a different sweep (other params
        or seed) is refused.
    jobs : int
        Local worker processes (1: in this process).
    scheduler : str or distributed.Client, optional
        A dask scheduler address; then ``jobs`` is ignored.
    seed : int
        Root of the per-point seeds.
    progress : bool
        Points done / total on stderr: a tqdm bar on a terminal, start and end lines otherwise.
    retry_failed : bool
        Recompute points recorded as failed (default: keep the record).
    max_retries : int
        Points whose worker died (a killed process, a lost dask worker; the pool is rebuilt) are
        submitted again up to this many times. A point that still has no result is returned as a
        :class:`FailedPoint` but not written, so a rerun computes it.

    Returns
    -------
    list
        One entry per point: the dict / Dataset result, or a :class:`FailedPoint`.
    """
    params = [dict(p) for p in params]
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    manifest = {"params": jsonable(params), "seed": int(seed), "func": _func_name(func), "n_points": len(params)}
    mpath = out / MANIFEST
    old = None
    if mpath.exists():
        try:
            old = json.loads(mpath.read_text())
        except (OSError, ValueError):   # cut short by an older crash: every point is checked below
            old = None
    if old is not None:
        if not isinstance(old, dict) or old.get("params") != manifest["params"] or old.get("seed") != manifest["seed"]:
            raise AnalysisInputError(f"{out}: holds a different sweep ({_difference(old, manifest)}); "
                                     f"use a new folder or remove this one")
    else:
        _atomic_write_bytes(mpath, json.dumps(manifest, indent=1).encode())
    seeds = point_seeds(seed, len(params))
    results: list = [None] * len(params)
    todo = []
    for i in range(len(params)):
        r = _read_point(out, i, params[i], seeds[i]) if _point_path(out, i).exists() else None
        if r is None or (retry_failed and isinstance(r, FailedPoint)):
            todo.append(i)
        else:
            results[i] = r
    from ..progress import bar as progress_bar     # a bar on a terminal, phase lines in a log file
    bar = progress_bar(len(params), "sweep", unit="pt", enabled=progress, initial=len(params) - len(todo))
    pending, attempt = list(todo), 0
    try:
        while pending:
            lost = []
            ex = make_executor(jobs, scheduler)
            try:
                futures = {ex.submit(_run_point, func, params[i], seeds[i], i): i for i in pending}
                for fut in ex.as_completed(list(futures)):
                    i = futures[fut]
                    try:
                        outcome = fut.result()
                    except Exception as exc:     # the worker died (killed process, lost node): not the point's fault
                        lost.append((i, f"{type(exc).__name__}: {exc}"))
                        continue
                    _write_point(out, i, params[i], seeds[i], outcome)
                    results[i] = _read_point(out, i, params[i], seeds[i])   # what a resumed run will read
                    bar.update(1)
            finally:
                ex.close()
            attempt += 1
            pending = [i for i, _ in lost]
            if lost and attempt <= max_retries:
                print(f"sweep: {len(lost)} point(s) lost with their worker ({lost[0][1]}); retrying "
                      f"(attempt {attempt + 1} of {max_retries + 1})", file=sys.stderr, flush=True)
                continue
            for i, why in lost:    # not written: a rerun computes them again
                results[i] = FailedPoint(i, params[i], f"worker lost {attempt} times: {why}")
            pending = []
    finally:
        bar.close()
    return results


# --------------------------------------------------------------------------- bifurcation

@dataclass(frozen=True)
class Bifurcation:
    """Poincaré points per parameter value (``points[k]`` is an array for ``values[k]``)."""

    parameter: str
    values: np.ndarray
    points: list
    failed: list

    def flat(self):
        """(parameter value, point) pairs as two flat arrays, for scatter plots."""
        xs = [np.full(len(p), v) for v, p in zip(self.values, self.points) if p is not None]
        ys = [np.asarray(p) for p in self.points if p is not None]
        return (np.concatenate(xs), np.concatenate(ys)) if xs else (np.empty(0), np.empty(0))


def _bifurcation_point(params, seed, *, simulate, parameter, channel, period, t_transient, phase):
    from .phase import stroboscopic
    value = params[parameter]
    res = simulate(value, seed)
    if hasattr(res, "data_vars"):
        t, x = np.asarray(res["time"].values, float), np.asarray(res[channel].values, float)
    else:
        t, x = (np.asarray(a, float) for a in res)
    T = period(value) if callable(period) else float(period)
    pts = stroboscopic(t, x, period=T, phase=phase, t_transient=t_transient)
    return {"value": value, "period": T, "points": pts.values.tolist()}


def bifurcation(simulate: Callable, values, out_dir, *, period, t_transient: float, channel: str = "x",
                parameter: str = "value", phase: float = 0.0, jobs: int = 1, scheduler=None, seed: int = 0,
                progress: bool = True) -> Bifurcation:
    """Bifurcation diagram: for each parameter value simulate, drop the transient, and sample
    stroboscopically once per period.

    ``simulate(value, seed)`` (picklable, top level) returns a response Dataset (``channel`` is
    read) or a ``(t, x)`` pair. ``period`` is a number [s] or a picklable ``period(value)``.
    Runs through :func:`run_sweep` (resumable, parallel)."""
    values = np.asarray(values, dtype=float)
    func = functools.partial(_bifurcation_point, simulate=simulate, parameter=parameter, channel=channel,
                             period=period, t_transient=t_transient, phase=phase)
    res = run_sweep(func, [{parameter: float(v)} for v in values], out_dir, jobs=jobs, scheduler=scheduler,
                    seed=seed, progress=progress)
    points, failed = [], []
    for r in res:
        if isinstance(r, FailedPoint):
            points.append(None)
            failed.append(r)
        else:
            points.append(np.asarray(r["points"], float))
    return Bifurcation(parameter, values, points, failed)
