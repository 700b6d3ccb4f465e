"""Hardening, interruption, determinism and provenance (issue 7, items 4 and 6).

A real ``flexchaos report --preset smoke --backends fe`` subprocess is killed with SIGKILL and
run again: it completes, the sweep points finished before the kill are not recomputed (same
bytes, same mtime), and every output equals an uninterrupted run byte for byte (NetCDF data,
sweep points, figures; summary.json apart from wall times). Truncated files from an older crash
(point records, the sweep manifest, NetCDF results, figures) are detected and recomputed, never
read as data. The same command twice gives byte-identical NetCDF files; every result file
records model hash, backend, versions, settings (and the sweep points their seeds); a report
refuses an output folder holding another model's results."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

from flexchaos.errors import FlexchaosError
from flexchaos.models import load_model
from flexchaos.models.loader import BUNDLED_DIR

REPORT = [sys.executable, "-m", "flexchaos", "report", "--preset", "smoke", "--backends", "fe"]
N_POINTS = 10         # smoke: 2 radii (f1), 2 radii + 2 omegas (exponents), 2 bifurcation frequencies, 2 stability-map rows
TRIALS: list = []     # (moment, finished points at the kill, recomputed after, outcome)


def _report(out, timeout=600):
    r = subprocess.run(REPORT + ["--out", str(out)], capture_output=True, text=True, timeout=timeout)
    assert r.returncode == 0, r.stderr[-3000:]
    return r


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("reference")
    _report(out)
    return out


def _points(out):
    return {p.relative_to(out): (p.stat().st_mtime_ns, p.read_bytes())
            for p in sorted((Path(out) / "sweeps").rglob("point_*"))}


def _timing(key: str) -> bool:
    """A summary key that records how long something took or how loaded the machine was."""
    return "wall" in key or key.startswith("cpu_s") or key in ("cost", "load_average")


def _strip_walls(o):
    if isinstance(o, dict):
        return {k: _strip_walls(v) for k, v in o.items() if not _timing(k)}
    if isinstance(o, list):
        return [_strip_walls(v) for v in o]
    return o


def assert_same_outputs(a: Path, b: Path):
    """Everything the report computes is byte-identical; summary.json apart from its timings."""
    sa = _strip_walls(json.loads((a / "summary.json").read_text()))
    sb = _strip_walls(json.loads((b / "summary.json").read_text()))
    assert sa == sb
    kept = (".nc", ".png", ".gif", ".json")
    files = sorted(p.relative_to(a) for p in a.rglob("*") if p.is_file() and p.suffix in kept and p.name != "summary.json")
    assert files == sorted(p.relative_to(b) for p in b.rglob("*") if p.is_file() and p.suffix in kept
                           and p.name != "summary.json")
    assert sorted(f.name for f in files if f.suffix == ".nc") == ["fe_frames.nc", "fe_modes.nc", "fe_response.nc"]
    assert len([f for f in files if f.name.startswith("point_")]) == N_POINTS
    for f in files:
        assert (a / f).read_bytes() == (b / f).read_bytes(), f
    assert not list(b.rglob("*.part"))


def _kill_at(out, marker, extra_wait=0.0, min_points=0):
    """Start the report, SIGKILL its process group when ``marker`` shows on stderr (and at least
    ``min_points`` sweep points are on disk); returns the point files at that moment."""
    proc = subprocess.Popen(REPORT + ["--out", str(out)], stderr=subprocess.PIPE, stdout=subprocess.DEVNULL,
                            text=True, start_new_session=True)
    seen = threading.Event()

    def watch():
        for line in proc.stderr:
            if marker in line:
                seen.set()
        seen.set()

    threading.Thread(target=watch, daemon=True).start()
    try:
        assert seen.wait(300), f"{marker!r} never appeared"
        deadline = time.time() + 120
        while len(_points(out)) < min_points and time.time() < deadline and proc.poll() is None:
            time.sleep(0.02)
        time.sleep(extra_wait)
        assert proc.poll() is None, f"the report finished before the kill at {marker!r}"
    finally:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.wait()
    assert proc.returncode == -signal.SIGKILL
    return _points(out)


def _trial(tmp_path, reference, moment, marker, **kw):
    out = tmp_path / "killed"
    before = _kill_at(out, marker, **kw)
    _report(out)
    after = _points(out)
    kept = all(after[p] == v for p, v in before.items())       # same bytes and mtime: not recomputed
    recomputed = sum(1 for p in after if p not in before or after[p] != before[p])
    TRIALS.append((moment, len(before), recomputed, "ok" if kept else "finished points recomputed"))
    assert kept, f"finished points were recomputed after a kill at {moment}"
    assert recomputed == N_POINTS - len(before)
    assert_same_outputs(reference, out)
    return len(before)


def _sweep_folder(out, label):
    """The report keys sweep folders by a digest of their parameters: '<label>-<digest>'."""
    (name,) = [p.name for p in (out / "sweeps").glob(f"{label}-*")]
    return name


def test_report_killed_during_the_sweeps_resumes_to_the_uninterrupted_result(tmp_path, reference):
    # 4 points (2 stability-map rows, 2 f1 radii) exist when the exponent sweep starts: kill after its first
    n = _trial(tmp_path, reference, "during the exponent sweeps", "fe: exponents vs R ...", min_points=5)
    assert 5 <= n < N_POINTS


@pytest.mark.slow
@pytest.mark.parametrize("moment, marker, kw", [
    ("building", "fe: build ...", {}),
    ("during the main response", "fe: response", {"extra_wait": 0.3}),
    ("during Benettin", "fe: model-based exponent", {"extra_wait": 1.0}),
    ("inside the f1 sweep", "fe: f1 along the trajectory", {"min_points": 3}),
    ("inside the bifurcation sweep", "fe: bifurcation over", {"min_points": 9}),
])
def test_report_killed_at_several_moments(tmp_path, reference, moment, marker, kw):
    _trial(tmp_path, reference, moment, marker, **kw)


@pytest.mark.slow
def test_report_killed_twice_then_completed(tmp_path, reference):
    out = tmp_path / "killed"
    first = _kill_at(out, "fe: exponents vs R ...", min_points=5)
    second = _kill_at(out, "fe: exponents vs ω ...", min_points=len(first) + 2)
    assert all(second[p] == v for p, v in first.items())
    _report(out)
    after = _points(out)
    assert all(after[p] == v for p, v in second.items())
    TRIALS.append(("killed twice", len(second), N_POINTS - len(second), "ok"))
    assert_same_outputs(reference, out)


def test_truncated_files_from_an_older_crash_are_recomputed_not_read(tmp_path, reference):
    from flexchaos.validation.report import run_report
    out = tmp_path / "crashed"
    shutil.copytree(reference, out)
    sd = {label: "sweeps/" + _sweep_folder(out, label) for label in ("fe_mle_R", "fe_mle_w", "fe_f1_R", "fe_bifurcation")}
    cut = {
        sd["fe_mle_R"] + "/point_00001.json": None,     # a point record cut short
        sd["fe_bifurcation"] + "/sweep.json": None,     # the manifest cut short
        "fe_response.nc": None, "fe_modes.nc": None,  # results cut short
        "figures/fig5_f1.png": None,
    }
    for rel in cut:
        p = out / rel
        data = p.read_bytes()
        p.write_bytes(data[: len(data) // 2])
    (out / (sd["fe_f1_R"] + "/.point_00000.json.x1.part")).write_text('{"status": "ok", "res')   # a write in flight
    stale = out / (sd["fe_mle_w"] + "/point_00000.json")           # a record for another seed
    rec = json.loads(stale.read_text())
    rec["seed"] += 1
    rec["result"]["x"]["mle"] = 123.0
    stale.write_text(json.dumps(rec))
    nores = out / (sd["fe_mle_w"] + "/point_00001.json")           # well-formed JSON but no result
    rec = json.loads(nores.read_text())
    del rec["result"]
    nores.write_text(json.dumps(rec))
    before = _points(out)
    run_report("controllable_robot", backends=("fe",), preset="smoke", out=out)
    (out / (sd["fe_f1_R"] + "/.point_00000.json.x1.part")).unlink()   # left alone, never read as data
    after = _points(out)
    redone = sorted(str(p) for p in after if after[p] != before.get(p))
    assert redone == [sd["fe_mle_R"] + "/point_00001.json", sd["fe_mle_w"] + "/point_00000.json",
                      sd["fe_mle_w"] + "/point_00001.json"]
    assert_same_outputs(reference, out)


def test_same_command_twice_gives_byte_identical_netcdf(tmp_path):
    cmd = [sys.executable, "-m", "flexchaos", "simulate", "--t-end", "2", "--quiet"]
    for name in ("a.nc", "b.nc"):
        subprocess.run(cmd + ["--out", str(tmp_path / name)], check=True, capture_output=True, timeout=120)
    assert (tmp_path / "a.nc").read_bytes() == (tmp_path / "b.nc").read_bytes()


def test_every_result_file_records_its_provenance(reference):
    from flexchaos.results import load
    m = load_model("controllable_robot")
    for f in sorted(reference.glob("*.nc")):
        a = load(f).attrs
        assert a["model_hash"] == m.hash and a["backend"] == "fe" and a["model_name"] == m.name
        versions = json.loads(a["versions"])
        assert {"flexchaos", "numpy", "scipy", "xarray"} <= set(versions)
        assert a["kind"] != "response" or "numba" in versions          # the engine of the run
        assert json.loads(a["settings"]), f
        assert "wall_s" not in a                      # no wall-clock time in a result file
    for f in sorted(reference.rglob("point_*.json")):
        rec = json.loads(f.read_text())
        assert rec["params"]["model_hash"] == m.hash and rec["params"]["backend"] == "fe"
        assert isinstance(rec["seed"], int)
    S = json.loads((reference / "summary.json").read_text())
    assert S["model_hash"] == m.hash and S["provenance"]["seeds"] and S["provenance"]["versions"]["numpy"]
    assert S["provenance"]["settings"]["fe"]["dt"] == 0.01


def test_report_refuses_to_mix_results_of_another_model(tmp_path, reference):
    out = tmp_path / "other"
    shutil.copytree(reference, out)
    d = yaml.safe_load((BUNDLED_DIR / "controllable_robot.yaml").read_text())
    d["damping"]["ratio"] = 0.03                     # another model: another hash
    model = tmp_path / "robot_3pc.yaml"
    model.write_text(yaml.safe_dump(d, sort_keys=False))
    before = {p: p.read_bytes() for p in out.rglob("*") if p.is_file()}
    r = subprocess.run([sys.executable, "-m", "flexchaos", "report", str(model), "--preset", "smoke", "--backends", "fe",
                        "--out", str(out)], capture_output=True, text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr
    assert "holds results for another model" in r.stderr and load_model(model).hash in r.stderr
    assert load_model("controllable_robot").hash in r.stderr
    assert {p: p.read_bytes() for p in out.rglob("*") if p.is_file()} == before       # nothing touched
    # only the sweeps left (summary and NetCDF gone): still refused, through the sweep manifests
    for p in list(out.glob("*.nc")) + [out / "summary.json"]:
        p.unlink()
    from flexchaos.validation.report import run_report
    with pytest.raises(FlexchaosError, match=r"another model \(sweeps/fe_\w+-[0-9a-f]{8}/sweep.json: hash "):
        run_report(str(model), backends=("fe",), preset="smoke", out=out)


def test_zz_trial_log():
    """The kill/resume trials of this run (printed with -s)."""
    for t in TRIALS:
        print("kill trial:", t)
    assert all(t[3] == "ok" for t in TRIALS)
