"""Hardening, bad command-line input (issue 7, items 1 and 2): every one below used to end in a
Python traceback (or was silently accepted); each is now ``flexchaos: error: ...`` naming the
argument, exit status 2."""

from __future__ import annotations

import contextlib
import io
import subprocess
import sys

import pytest

from flexchaos.cli import main

CASES = [
    (["modes", "--pose", "[1,2,3,4,5,6,7]"], "--pose: needs 5 or 6 joint angles, got 7"),     # was ValueError (broadcast)
    (["modes", "--pose", "[1,2]"], "--pose: needs 5 or 6 joint angles, got 2"),               # was silently accepted
    (["modes", "--pose", '{"x": 1}'], "--pose: must name each motor once: missing ['left_motor', 'right_motor'], "
                                      "unknown ['x']"),                                          # was KeyError
    (["modes", "--pose", '["a", 0, 0, 0, 0]'], "--pose[0]: must be a number, got 'a'"),        # was ValueError
    (["modes", "--pose", "[0, NaN, 0, 0, 0]"], "--pose[1]: must be a finite number, got nan"),  # was ValidationError
    (["modes", "--pose", "3"], "--pose must be 'test', a JSON list"),                             # was AttributeError-ish
    (["modes", "--n", "0"], "--n must be at least 1, got 0"),                                     # was silently 1 mode
    (["modes", "--option", "refine=abc"], "backend 'fe': bad option (invalid literal for int()"),  # was ValueError
    (["simulate", "--t-end", "1e9", "--quiet", "--out", "never.nc"], "out of memory"),          # was _ArrayMemoryError
]


def _err(argv):
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        rc = main(argv)
    return rc, err.getvalue()


@pytest.mark.parametrize("argv, expected", CASES, ids=[" ".join(c[0][:3]) for c in CASES])
def test_bad_cli_input_is_a_clear_error(argv, expected, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    rc, err = _err(argv)
    assert rc == 2 and err.startswith("flexchaos: error: ") and expected in err, err
    assert not (tmp_path / "never.nc").exists()


def test_bad_pose_through_the_real_console_script():
    r = subprocess.run([sys.executable, "-m", "flexchaos", "modes", "--pose", '{"x": 1}'], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "--pose: must name each motor once" in r.stderr


def test_good_poses_still_work():
    rc, _ = _err(["modes", "--pose", "[0, 1.3, -0.5, 0, 0]", "--n", "2"])
    assert rc == 0
    rc, _ = _err(["modes", "cantilever", "--pose", '{"clamp": 10}', "--n", "1"])
    assert rc == 0
