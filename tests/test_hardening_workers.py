"""Hardening, distributed and local worker faults (issue 7, items 4 and 5).

A worker process killed with SIGKILL in the middle of a sweep -- one of a dask LocalCluster's
worker processes, or one process of the local pool (``jobs=2``) -- does not lose the sweep: its
points are submitted again and the result equals the serial one, with no point recorded as
failed. Before the retry, one killed pool process broke the pool and every pending point was
written as a permanent failure. A sweep killed as a whole (``jobs=2``) resumes with only the
missing points."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import textwrap
import threading
import time

import numpy as np
import psutil
import pytest

from flexchaos.analysis.sweep import FailedPoint, run_sweep
from flexchaos.analysis.testsystems import demo_point


def _params(log_dir, n=10, sleep=0.4):
    return [{"r": float(r), "n": 300, "sleep": sleep, "log_dir": str(log_dir)} for r in np.linspace(3.6, 4.0, n)]


def _serial(tmp_path, params, seed):
    return run_sweep(demo_point, params, tmp_path / "serial", seed=seed, progress=False)


def _in_thread(fn):
    box = {}

    def run():
        try:
            box["result"] = fn()
        except BaseException as exc:   # re-raised in the test
            box["error"] = exc

    th = threading.Thread(target=run, daemon=True)
    th.start()
    return th, box


def _wait_points(out, n, timeout=120):
    deadline = time.time() + timeout
    while len(list(out.glob("point_*.json"))) < n and time.time() < deadline:
        time.sleep(0.02)
    assert len(list(out.glob("point_*.json"))) >= n


def test_dask_worker_killed_mid_sweep_is_retried_and_equals_serial(tmp_path):
    distributed = pytest.importorskip("distributed")
    log = tmp_path / "log"
    log.mkdir()
    params = _params(log)
    ref = _serial(tmp_path, params, seed=11)
    out = tmp_path / "dask"
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None,
                                  silence_logs=50) as cluster, distributed.Client(cluster) as client:
        pids = list(client.run(os.getpid).values())
        th, box = _in_thread(lambda: run_sweep(demo_point, params, out, seed=11, progress=False,
                                               scheduler=cluster.scheduler_address))
        _wait_points(out, 2)
        os.kill(pids[0], signal.SIGKILL)            # one worker process dies mid-sweep
        th.join(180)
    assert not th.is_alive() and "error" not in box, box.get("error")
    res = box["result"]
    assert not any(isinstance(r, FailedPoint) for r in res)
    assert res == ref
    for f in out.glob("point_*.json"):
        assert json.loads(f.read_text())["status"] == "ok"


def _pool_workers(me):
    """Pool worker processes: spawned ones, or those forked from the fork server."""
    out = []
    for c in me.children(recursive=True):
        cmd = " ".join(c.cmdline())
        if "resource_tracker" in cmd:
            continue
        parent = c.parent()
        if "spawn" in cmd or ("forkserver" in cmd and parent is not None and "forkserver" in " ".join(parent.cmdline())):
            out.append(c)
    return out


def test_local_pool_process_killed_mid_sweep_is_retried_and_equals_serial(tmp_path, capfd):
    log = tmp_path / "log"
    log.mkdir()
    params = _params(log)
    ref = _serial(tmp_path, params, seed=12)
    out = tmp_path / "pool"
    me = psutil.Process()
    th, box = _in_thread(lambda: run_sweep(demo_point, params, out, jobs=2, seed=12, progress=False))
    _wait_points(out, 2)
    workers = _pool_workers(me)
    assert workers, [c.cmdline() for c in me.children(recursive=True)]
    os.kill(workers[0].pid, signal.SIGKILL)
    th.join(180)
    assert not th.is_alive() and "error" not in box, box.get("error")
    res = box["result"]
    assert not any(isinstance(r, FailedPoint) for r in res), [r for r in res if isinstance(r, FailedPoint)]
    assert res == ref
    assert "lost with their worker" in capfd.readouterr().err
    for f in out.glob("point_*.json"):
        assert json.loads(f.read_text())["status"] == "ok"


def test_a_point_that_always_kills_its_worker_is_not_recorded(tmp_path):
    """After max_retries it is returned as failed (with the reason) but not written: a rerun
    computes it again instead of reading a failure that was not the point's fault."""
    params = [{"r": 3.7, "n": 50}, {"r": 3.8, "n": 50, "kill_worker": True}]
    res = run_sweep(_suicidal_point, params, tmp_path, jobs=2, progress=False, max_retries=1)
    assert isinstance(res[0], dict)
    assert isinstance(res[1], FailedPoint) and "worker lost 2 times" in res[1].error
    assert not (tmp_path / "point_00001.json").exists() and (tmp_path / "point_00000.json").exists()


def _suicidal_point(params, seed):
    if params.get("kill_worker"):
        os.kill(os.getpid(), signal.SIGKILL)
    return demo_point(params, seed)


def test_whole_pool_sweep_killed_resumes_with_the_missing_points_only(tmp_path):
    log_ref, log = tmp_path / "lr", tmp_path / "l"
    log_ref.mkdir(), log.mkdir()
    ref = run_sweep(demo_point, _params(log_ref, sleep=0.0), tmp_path / "ref", seed=9, progress=False)
    params = _params(log, sleep=0.4)
    script = textwrap.dedent("""
        import json, sys
        from flexchaos.analysis.sweep import run_sweep
        from flexchaos.analysis.testsystems import demo_point
        if __name__ == "__main__":
            run_sweep(demo_point, json.loads(sys.argv[1]), sys.argv[2], jobs=2, seed=9, progress=False)
    """)
    (tmp_path / "run.py").write_text(script)
    out = tmp_path / "killed"
    proc = subprocess.Popen([sys.executable, str(tmp_path / "run.py"), json.dumps(params), str(out)],
                            start_new_session=True)
    try:
        _wait_points(out, 3)
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    done = {p.name: p.read_bytes() for p in out.glob("point_*.json")}
    assert 3 <= len(done) < len(params)
    n_before = len(list(log.iterdir()))
    resumed = run_sweep(demo_point, params, out, jobs=2, seed=9, progress=False)
    recomputed = len(list(log.iterdir())) - n_before
    assert recomputed == len(params) - len(done)
    assert all((out / k).read_bytes() == v for k, v in done.items())
    assert [{k: v for k, v in r.items()} for r in resumed] == ref
