"""Sweeps: results independent of worker count, failed points recorded, an interrupted sweep
resumed (a killed process, and a partial folder resumed on a dask LocalCluster) equals an
uninterrupted run, bifurcation diagrams."""

import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest
import xarray as xr

from flexchaos.analysis.sweep import FailedPoint, bifurcation, point_seeds, run_sweep
from flexchaos.analysis.testsystems import demo_point

PARAMS = [{"r": float(r), "n": 300} for r in np.linspace(3.5, 4.0, 8)]


def test_seeds_are_independent_of_order_and_count():
    a = point_seeds(42, 10)
    assert len(set(a)) == 10 and point_seeds(42, 10) == a
    assert point_seeds(42, 12)[:10] == a       # spawn keys: adding points keeps the first seeds


def test_same_results_with_one_and_two_workers(tmp_path):
    r1 = run_sweep(demo_point, PARAMS, tmp_path / "a", jobs=1, seed=5, progress=False)
    r2 = run_sweep(demo_point, PARAMS, tmp_path / "b", jobs=2, seed=5, progress=False)
    assert r1 == r2
    assert r1[-1]["lle"] == pytest.approx(np.log(2), abs=0.05)
    assert len(list((tmp_path / "a").glob("point_*.json"))) == len(PARAMS)
    assert not list((tmp_path / "a").glob("*.part"))


def test_failed_point_is_recorded_and_the_sweep_goes_on(tmp_path):
    params = [dict(p) for p in PARAMS[:4]]
    params[1]["fail"] = True
    res = run_sweep(demo_point, params, tmp_path, progress=False)
    assert isinstance(res[1], FailedPoint) and "asked to fail" in res[1].error
    assert all(isinstance(r, dict) for i, r in enumerate(res) if i != 1)
    rec = json.loads((tmp_path / "point_00001.json").read_text())
    assert rec["status"] == "failed" and "ValueError" in rec["error"]
    # rerun keeps the record unless asked to retry
    again = run_sweep(demo_point, params, tmp_path, progress=False)
    assert isinstance(again[1], FailedPoint)


def test_a_folder_with_another_sweep_is_refused(tmp_path):
    run_sweep(demo_point, PARAMS[:2], tmp_path, progress=False)
    with pytest.raises(ValueError, match="different sweep"):
        run_sweep(demo_point, PARAMS[:3], tmp_path, progress=False)


def _counting_params(log_dir, n=10, sleep=0.0):
    return [{"r": float(r), "n": 300, "sleep": sleep, "log_dir": str(log_dir)} for r in np.linspace(3.6, 4.0, n)]


def _strip(results):
    return [r for r in results]


def test_killed_sweep_resumes_to_the_uninterrupted_result(tmp_path):
    log_ref, log_int = tmp_path / "log_ref", tmp_path / "log_int"
    log_ref.mkdir(), log_int.mkdir()
    ref = run_sweep(demo_point, _counting_params(log_ref), tmp_path / "ref", seed=9, progress=False)

    params = _counting_params(log_int, sleep=0.3)
    script = textwrap.dedent(f"""
        import json, sys
        from flexchaos.analysis.sweep import run_sweep
        from flexchaos.analysis.testsystems import demo_point
        run_sweep(demo_point, json.loads(sys.argv[1]), sys.argv[2], jobs=1, seed=9, progress=False)
    """)
    out = tmp_path / "interrupted"
    proc = subprocess.Popen([sys.executable, "-c", script, json.dumps(params), str(out)],
                            start_new_session=True)
    try:
        deadline = time.time() + 60
        while len(list(out.glob("point_*.json"))) < 3 and time.time() < deadline:
            time.sleep(0.05)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    done_before = len(list(out.glob("point_*.json")))
    assert 3 <= done_before < len(params)
    computed_before = len(list(log_int.iterdir()))

    resumed = run_sweep(demo_point, params, out, seed=9, progress=False)
    recomputed = len(list(log_int.iterdir())) - computed_before
    assert recomputed == len(params) - done_before          # only the missing points
    assert resumed == ref


def test_partial_sweep_resumed_on_dask_local_cluster(tmp_path):
    distributed = pytest.importorskip("distributed")
    log = tmp_path / "log"
    log.mkdir()
    params = _counting_params(log, n=8)
    ref = run_sweep(demo_point, params, tmp_path / "ref", seed=3, progress=False)
    part = tmp_path / "part"
    run_sweep(demo_point, params, part, seed=3, progress=False)
    for i in (1, 4, 6):                          # as if interrupted before these finished
        (part / f"point_{i:05d}.json").unlink()
    (part / ".point_00004.json.abc.part").write_text("{truncated")   # a write cut short
    n_before = len(list(log.iterdir()))
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  dashboard_address=None) as cluster:
        resumed = run_sweep(demo_point, params, part, seed=3, progress=False,
                            scheduler=cluster.scheduler_address)
    assert len(list(log.iterdir())) - n_before == 3
    assert resumed == ref


def _ds_point(params, seed):
    t = np.arange(50) * 0.1
    return xr.Dataset({"x": ("time", params["a"] * np.sin(t))}, coords={"time": t})


def test_dataset_results_are_written_as_netcdf(tmp_path):
    res = run_sweep(_ds_point, [{"a": 1.0}, {"a": 2.0}], tmp_path, progress=False)
    assert (tmp_path / "point_00001.nc").exists()
    assert float(res[1]["x"].max()) == pytest.approx(2 * float(res[0]["x"].max()))
    again = run_sweep(_ds_point, [{"a": 1.0}, {"a": 2.0}], tmp_path, progress=False)
    xr.testing.assert_identical(again[1], res[1])


def _forced_linear(value, seed):
    """x'' + 0.2 x' + 4 x = cos(value t): a period-1 steady state (one Poincaré point)."""
    from flexchaos.analysis.testsystems import damped_driven_oscillator_series
    dt = 0.01
    x = damped_driven_oscillator_series(20000, dt, omega_n=2.0, zeta=0.05, forcing=((1.0, value / (2 * np.pi)),))
    return np.arange(20000) * dt, x


def _period_of(value):
    return 2 * np.pi / value


def test_bifurcation_of_a_linear_forced_oscillator_is_one_point_per_value(tmp_path):
    values = [0.8, 1.2, 1.6]
    bif = bifurcation(_forced_linear, values, tmp_path, period=_period_of, t_transient=150.0, progress=False)
    assert not bif.failed
    for p in bif.points:
        assert len(p) >= 3 and np.ptp(p) < 1e-3
    xs, ys = bif.flat()
    assert xs.size == ys.size == sum(len(p) for p in bif.points)


def test_each_point_records_the_cpu_seconds_it_took(tmp_path):
    from flexchaos.analysis.sweep import sweep_cpu
    run_sweep(demo_point, PARAMS[:3], tmp_path / "a", jobs=1, seed=5, progress=False)
    run_sweep(demo_point, PARAMS[:3], tmp_path / "b", jobs=2, seed=5, progress=False)
    inline, pooled = sweep_cpu(tmp_path / "a"), sweep_cpu(tmp_path / "b")
    assert len(inline) == len(pooled) == 3 and all(c >= 0 for c in inline + pooled)
    # in a worker process the first point of each worker carries the worker's start-up (its imports)
    assert max(pooled) > max(inline)
    assert sweep_cpu(tmp_path / "nothing") == []


def _pid_point(params, seed):
    """demo_point's result and the worker's process id (which pool ran it)."""
    import os
    return {**demo_point(params, seed), "pid": os.getpid()}


def _kill_point(params, seed):
    import os
    import signal
    if params.get("kill_worker"):
        os.kill(os.getpid(), signal.SIGKILL)
    return _pid_point(params, seed)


def _folder_bytes(folder):
    return {p.name: p.read_bytes() for p in sorted(folder.glob("point_*.json"))}


def test_a_shared_pool_runs_every_sweep_on_the_same_workers_with_the_same_results(tmp_path):
    """shared_pool: the sweeps inside it share two workers (the second sweep's points run in the
    first one's processes) and give the same results as a pool per sweep; each worker's start-up
    is in the CPU seconds of its first point only."""
    from flexchaos.analysis.sweep import shared_pool, sweep_cpu
    a, b = PARAMS[:4], PARAMS[4:]
    sep = [run_sweep(_pid_point, p, tmp_path / f"sep{k}", jobs=2, seed=5, progress=False) for k, p in enumerate((a, b))]
    with shared_pool(2):
        shr = [run_sweep(_pid_point, p, tmp_path / f"shr{k}", jobs=2, seed=5, progress=False)
               for k, p in enumerate((a, b))]
    pids = [{r["pid"] for r in res} for res in shr]
    assert len(pids[0] | pids[1]) <= 2 and pids[1] <= pids[0]
    sep_pids = [{r["pid"] for r in res} for res in sep]
    assert not sep_pids[0] & sep_pids[1]                  # without it, a new pool per sweep
    strip = [[{k: v for k, v in r.items() if k != "pid"} for r in res] for res in (*sep, *shr)]
    assert strip[0] == strip[2] and strip[1] == strip[3]
    assert all(len(sweep_cpu(tmp_path / f"shr{k}")) == 4 for k in (0, 1))
    # the same results as a serial run of the same points (files: the same but for the pid)
    assert strip[2] == [{k: v for k, v in r.items() if k != "pid"}
                        for r in run_sweep(_pid_point, a, tmp_path / "serial", jobs=1, seed=5, progress=False)]


def test_a_worker_that_dies_in_a_shared_pool_is_reported_and_the_next_sweep_runs(tmp_path, capfd):
    """A point that kills its worker breaks the shared pool: the sweep retries on a fresh pool and
    reports the point as lost (not written), and the next sweep in the block runs on a new pool
    rather than hanging on the broken one."""
    from flexchaos.analysis.sweep import shared_pool
    params = [{"r": 3.7, "n": 50}, {"r": 3.8, "n": 50, "kill_worker": True}]
    with shared_pool(2) as pool:
        res = run_sweep(_kill_point, params, tmp_path / "a", jobs=2, progress=False, max_retries=1)
        after = run_sweep(_kill_point, PARAMS[:3], tmp_path / "b", jobs=2, seed=5, progress=False)
        started = pool.started
    assert isinstance(res[0], dict)
    assert isinstance(res[1], FailedPoint) and "worker lost 2 times" in res[1].error
    assert not (tmp_path / "a" / "point_00001.json").exists()
    assert "lost with their worker" in capfd.readouterr().err
    assert all(isinstance(r, dict) for r in after) and started == 3     # the first pool, its retry, the next sweep's
    assert [r["lle"] for r in after] == [r["lle"] for r in run_sweep(demo_point, PARAMS[:3], tmp_path / "c", seed=5,
                                                                     progress=False)]


def _env_point(params, seed):
    import os
    return {k: os.environ.get(k) for k in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")}


def test_local_workers_run_one_blas_thread_each_and_this_process_is_left_alone(tmp_path):
    """jobs workers fill jobs cores: each runs its BLAS with one thread (WORKER_THREADS, in the
    fork server's environment), which the report records; this process's environment is unchanged."""
    from flexchaos.analysis.sweep import WORKER_THREADS, worker_threads
    before = dict(os.environ)
    res = run_sweep(_env_point, [{"a": 1}, {"a": 2}], tmp_path, jobs=2, progress=False)
    assert dict(os.environ) == before
    expect = {k: os.environ.get(k, v) for k, v in WORKER_THREADS.items()}
    assert res == [expect, expect] and worker_threads() == expect
