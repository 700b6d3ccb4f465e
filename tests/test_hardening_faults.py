"""Hardening, missing pieces (issue 7, item 7): an engine that is not installed, an unwritable
output folder, a full disk (a real 64 KiB tmpfs when this runs as root and may mount, and a
failing writer everywhere) -- each a clear message, exit 2, nothing already written lost."""

from __future__ import annotations

import contextlib
import errno
import io
import json
import os
import subprocess
import sys

import numpy as np
import pytest

from flexchaos.models import load_model
import xarray as xr

from flexchaos import backends
from flexchaos.cli import main
from flexchaos.errors import BackendUnavailable, FlexchaosError
from flexchaos.results import load, save


def _run(argv):
    out, err = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
        rc = main(argv)
    return rc, out.getvalue(), err.getvalue()


@pytest.fixture
def no_exudyn(monkeypatch):
    """The registry sees no exudyn engine (as on a machine without the extra)."""
    real = backends.importlib.util.find_spec
    monkeypatch.setattr(backends.importlib.util, "find_spec",
                        lambda name, *a: None if name == "exudyn" else real(name, *a))


def _full_disk(written, delegate=False):
    """A file wrapper whose write stores ``written(data)`` and then fails with ENOSPC; with
    ``delegate`` every other attribute is the wrapped file's."""
    class Full:
        def __init__(self, fh):
            self.fh = fh

        def __enter__(self):
            return self

        def __exit__(self, *a):
            self.fh.close()

        def write(self, data):
            self.fh.write(written(data))
            raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

        def __getattr__(self, k):
            if not delegate:
                raise AttributeError(k)
            return getattr(self.fh, k)
    return Full


def test_engine_not_installed_names_the_extra(no_exudyn, tmp_path):
    with pytest.raises(BackendUnavailable, match=r"needs the exudyn engine, which is not installed: "
                                                 r"pip install 'flexchaos\[exudyn\]'"):
        backends.create("exudyn", "controllable_robot")
    rc, _, err = _run(["simulate", "--backend", "exudyn", "--t-end", "1", "--out", str(tmp_path / "r.nc")])
    assert rc == 2 and "pip install 'flexchaos[exudyn]'" in err and "Traceback" not in err
    assert not (tmp_path / "r.nc").exists()
    rc, _, err = _run(["modes", "--backend", "exudyn"])
    assert rc == 2 and "not installed" in err
    assert "exudyn" not in backends.available() and "fe" in backends.available()


def test_report_skips_a_backend_without_its_engine(no_exudyn, tmp_path):
    from flexchaos.validation.report import run_report
    with pytest.raises(FlexchaosError, match="no backend could run: exudyn: backend 'exudyn' needs the exudyn"):
        run_report("controllable_robot", backends=("exudyn",), preset="smoke", out=tmp_path)


def test_unwritable_output_folder_for_simulate_and_schema(tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("")
    rc, _, err = _run(["simulate", "--t-end", "0.5", "--quiet", "--out", str(blocker / "sub" / "r.nc")])
    # the output folder's parent is a file: refused before any work, naming the folder (docs/hardening.md)
    assert rc == 2 and f"{blocker / 'sub'}" in err and "does not exist" in err and "Traceback" not in err
    rc, _, err = _run(["schema", "--out", str(blocker / "schema.json")])
    assert rc == 2 and f"{blocker} is not a folder" in err and "Traceback" not in err
    d = tmp_path / "dir.nc"
    d.mkdir()                                         # the output name is a folder
    rc, _, err = _run(["simulate", "--t-end", "0.5", "--quiet", "--out", str(d)])
    assert rc == 2 and "is a folder, not a file" in err and d.is_dir()
    assert not list(tmp_path.rglob("*.part"))


def _ds(n=50):
    t = np.arange(n) * 0.01
    return xr.Dataset({"x": ("time", np.sin(t))}, coords={"time": t}, attrs={"backend": "test"})


def test_a_failing_writer_keeps_the_earlier_file(tmp_path, monkeypatch):
    p = tmp_path / "r.nc"
    save(_ds(), p)
    before = p.read_bytes()
    real_fdopen = os.fdopen

    Full = _full_disk(lambda data: data[: len(data) // 2], delegate=True)   # half of it, then the disk is full

    monkeypatch.setattr(os, "fdopen", lambda fd, *a, **k: Full(real_fdopen(fd, *a, **k)))
    with pytest.raises(FlexchaosError, match=r"cannot write .*r\.nc: No space left on device"):
        save(_ds(80), p)
    monkeypatch.undo()
    assert p.read_bytes() == before and load(p).sizes["time"] == 50
    assert not list(tmp_path.glob(".*part"))


@pytest.fixture
def tiny_disk(tmp_path):
    """A real 64 KiB filesystem (tmpfs); skipped where mounting is not allowed."""
    mnt = tmp_path / "disk"
    mnt.mkdir()
    if os.geteuid() != 0:
        pytest.skip("mounting a small tmpfs needs root")
    r = subprocess.run(["mount", "-t", "tmpfs", "-o", "size=64k", "tmpfs", str(mnt)], capture_output=True, text=True)
    if r.returncode != 0:
        pytest.skip(f"cannot mount a small tmpfs here: {r.stderr.strip()}")
    try:
        yield mnt
    finally:
        subprocess.run(["umount", "-l", str(mnt)], capture_output=True)


def test_full_disk_simulate_is_a_clear_error_and_keeps_the_earlier_file(tiny_disk):
    out = tiny_disk / "run.nc"
    cmd = [sys.executable, "-m", "flexchaos", "simulate", "--t-end", "1", "--quiet", "--out", str(out)]
    assert subprocess.run(cmd, capture_output=True, text=True, timeout=120).returncode == 0
    before = out.read_bytes()
    cmd[cmd.index("1")] = "40"                       # 4001 samples do not fit in what is left
    r = subprocess.run(cmd, capture_output=True, text=True, timeout=120)
    # before the fix: h5py RuntimeErrors, then SIGSEGV at exit (returncode -11 / 139)
    assert r.returncode == 2, r.stderr[-2000:]
    assert r.stderr.strip() == f"flexchaos: error: cannot write {out}: No space left on device"
    assert out.read_bytes() == before
    assert sorted(p.name for p in tiny_disk.iterdir()) == ["run.nc"]


def test_full_disk_during_a_sweep_keeps_the_finished_points(tiny_disk):
    from flexchaos.analysis.sweep import run_sweep
    from flexchaos.analysis.testsystems import demo_point
    filler = tiny_disk / "filler"
    params = [{"r": float(r), "n": 50} for r in np.linspace(3.6, 4.0, 6)]
    run_sweep(demo_point, params[:3], tiny_disk / "warm", progress=False)
    st = os.statvfs(tiny_disk)
    filler.write_bytes(b"\0" * (st.f_bavail * st.f_frsize - 8 * 1024))      # leave two 4-KiB blocks
    with pytest.raises(FlexchaosError, match="No space left on device"):
        run_sweep(demo_point, params, tiny_disk / "s", progress=False)
    kept = sorted((tiny_disk / "s").glob("point_*.json"))
    for f in kept:                                       # whatever was written reads as a result
        assert json.loads(f.read_text())["status"] == "ok"
    filler.unlink()                                      # space again: the sweep resumes
    res = run_sweep(demo_point, params, tiny_disk / "s", progress=False)
    assert res == run_sweep(demo_point, params, tiny_disk.parent / "ref", progress=False)
    assert not list(tiny_disk.rglob("*.part"))


def test_full_disk_while_writing_the_report_keeps_data_and_sweeps(tmp_path, monkeypatch):
    """The last writes (figures, summary, pages) fail: a clear error; the NetCDF data and every
    sweep point stay, and a rerun once there is room completes from them."""
    from flexchaos.validation import report as rep
    monkeypatch.setitem(rep.PRESETS, "tiny", rep.Preset.from_absolute(load_model("controllable_robot"),
        t_end=4.0, t_transient=1.0, radii=(0.05,), omegas=(1.5708,), n_poses=2, bif_freqs=(0.16,), bif_samples=1,
        benettin={"fe": {"dt": 1e-3, "t_transient": 0.5, "t_total": 1.0, "renorm_interval": 0.5},
                                           "other": {"dt": None, "t_transient": 0.5, "t_total": 1.0,
                                                     "renorm_interval": 0.5}},
        n_surrogates=9))
    from flexchaos.validation.report import figures as report_figures
    real = report_figures.write_kept

    def full(path, data):
        if path.name == "summary.json":
            raise FlexchaosError(f"cannot write {path}: No space left on device (results written so far are kept "
                                 f"in {path.parent})")
        return real(path, data)

    monkeypatch.setattr(report_figures, "write_kept", full)
    rc, _, err = _run(["report", "--backends", "fe", "--preset", "tiny", "--out", str(tmp_path)])
    assert rc == 2 and "summary.json: No space left on device" in err and "Traceback" not in err
    points = {p: p.read_bytes() for p in (tmp_path / "sweeps").rglob("point_*.json")}
    assert len(points) == 4 and (tmp_path / "fe_response.nc").is_file()
    monkeypatch.setattr(report_figures, "write_kept", real)
    S = rep.run_report("controllable_robot", backends=("fe",), preset="tiny", out=tmp_path)
    assert S["backends"]["fe"]["sweeps"] and (tmp_path / "index.html").is_file()
    assert {p: p.read_bytes() for p in points} == points       # the sweep points were reused


def test_calibrate_write_never_leaves_the_model_file_cut_short(tmp_path, monkeypatch):
    """``calibrate --write`` rewrites a hand-edited model file: a full disk mid-write keeps the
    old file whole (it used to be truncated by a plain write_text)."""
    from flexchaos.models.loader import BUNDLED_DIR
    from flexchaos.validation.calibration import Calibration, write_calibration
    model = tmp_path / "robot.yaml"
    model.write_text((BUNDLED_DIR / "controllable_robot.yaml").read_text())
    os.chmod(model, 0o640)
    before = model.read_bytes()
    cal = Calibration(0.07, 6.84, 6.84, "fe", 3)
    real_fdopen = os.fdopen

    Full = _full_disk(lambda data: data[:100])

    monkeypatch.setattr(os, "fdopen", lambda fd, *a, **k: Full(real_fdopen(fd, *a, **k)))
    with pytest.raises(FlexchaosError, match="No space left on device"):
        write_calibration(str(model), cal)
    monkeypatch.undo()
    assert model.read_bytes() == before and not list(tmp_path.glob(".*part"))
    write_calibration(str(model), cal)                       # with room: written, mode kept
    assert "stiffness_factor: 0.07  # calibrated" in model.read_text() and (model.stat().st_mode & 0o777) == 0o640
