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
    # was "bad option (invalid literal for int() ...)": now the option, its type and the valid ones
    (["modes", "--option", "refine=abc"], "backend 'fe': option refine must be int, got 'abc'; valid options: "
                                          "refine (int, default 1), moment_free_ends (bool, default True)"),
    # was "FESimulator.__init__() got an unexpected keyword argument 'refin'"
    (["modes", "--option", "refin=2"], "backend 'fe': unknown option 'refin'; valid options: refine (int, default 1)"),
    (["modes", "--option", "refine=true"], "backend 'fe': option refine must be int, got True"),
    (["modes", "--backend", "mujoco", "--option", "loop_tc=fast"], "backend 'mujoco': option loop_tc must be float, "
                                                                   "got 'fast'"),
    (["modes", "--backend", "mujocoo"], "unknown backend 'mujocoo'; registered backends: fe, exudyn, mujoco"),
    # writing commands: a missing folder is an error before any work (simulate created it silently)
    (["simulate", "--t-end", "0.1", "--quiet", "--out", "no/such/never.nc"],
     "--out no/such/never.nc: the folder no/such does not exist; create it first"),
    (["schema", "--out", "no/such/s.json"], "--out no/such/s.json: the folder no/such does not exist"),
    (["draw", "--out", "no/such/l.png"], "--out no/such/l.png: the folder no/such does not exist"),
    (["bench", "--case", "cantilever", "--out", "no/such"], "--out no/such: the folder no does not exist"),
    (["draw", "--pose", "[1]", "--out", "l.png"], "--pose: needs 5 or 6 joint angles, got 1"),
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
    assert not (tmp_path / "never.nc").exists() and not (tmp_path / "no").exists()
    assert len(err.strip().splitlines()) == 1 and "Traceback" not in err


ARGPARSE_CASES = [
    (["simulate", "--out", "x.nc", "--t-end"], "simulate: argument --t-end: expected one argument"),
    (["simulate"], "simulate: the following arguments are required: --out"),
    (["validate-model"], "validate-model: the following arguments are required: MODEL"),
    (["modes", "--n", "two"], "modes: argument --n: invalid int value: 'two'"),
    (["nonsense"], "argument COMMAND: invalid choice: 'nonsense'"),
]


@pytest.mark.parametrize("argv, expected", ARGPARSE_CASES, ids=[" ".join(c[0][:2]) for c in ARGPARSE_CASES])
def test_argparse_errors_are_one_line_with_the_flexchaos_prefix(argv, expected):
    """argparse printed the usage and 'flexchaos simulate: error: ...' over 4-5 lines; now the one
    line every other error has, exit 2."""
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()), pytest.raises(SystemExit) as e:
        main(argv)
    text = err.getvalue()
    assert e.value.code == 2 and text.startswith("flexchaos: error: ") and expected in text, text
    assert len(text.strip().splitlines()) == 1 and "usage:" not in text


def _help(argv):
    out = io.StringIO()
    with contextlib.redirect_stdout(out), pytest.raises(SystemExit):
        main([*argv, "--help"])
    return " ".join(out.getvalue().split())


def test_help_texts():
    assert "(default: controllable_robot)" not in _help(["validate-model"])     # a required argument
    assert "model file or bundled name (required)" in _help(["validate-model"])
    assert "(default: controllable_robot)" in _help(["modes"])
    assert "backend whose f1 is fitted" in _help(["calibrate"])                 # --backend had no help
    assert "--pose" in _help(["draw"])                                          # draw lacked --pose
    assert "default: the one the --out extension names" in _help(["export"])


def test_draw_at_a_pose(tmp_path):
    rc, err = _err(["draw", "--pose", "[0, 1.3, -0.5, 0, 0]", "--out", str(tmp_path / "l.png")])
    assert rc == 0, err
    assert _err(["draw", "--out", str(tmp_path / "test.png")])[0] == 0
    assert (tmp_path / "l.png").read_bytes() != (tmp_path / "test.png").read_bytes()     # another pose drawn


def test_check_names_for_the_report_cli():
    from flexchaos.backends import check_names
    from flexchaos.errors import FlexchaosError
    assert check_names("fe, mujoco") == ["fe", "mujoco"]
    with pytest.raises(FlexchaosError, match="unknown backend 'mujocoo'; registered backends: fe, exudyn, mujoco"):
        check_names(["fe", "mujocoo"])
    with pytest.raises(FlexchaosError, match="no backend named"):
        check_names(" , ")


def test_a_known_but_uninstalled_backend_passes_check_names(monkeypatch):
    """Only a name that is not registered is an error; a registered backend whose engine is
    missing passes (the report skips it, naming the extra)."""
    import flexchaos.backends as reg
    monkeypatch.setitem(reg._BUILTIN, "ghost", ("flexchaos.backends.ghost", "Ghost", "no_such_engine_xyz", "ghost"))
    assert reg.check_names(["fe", "ghost"]) == ["fe", "ghost"]
    assert "pip install 'flexchaos[ghost]'" in reg.unavailable_reason("ghost")


def test_run_config_checks_backends_options_and_out(tmp_path):
    cfg = tmp_path / "c.yaml"
    cfg.write_text("model: cantilever\ntask: report\nbackends: [fe, mujocoo]\n")
    rc, err = _err(["run", str(cfg)])
    assert rc == 2 and "unknown backend 'mujocoo'" in err
    cfg.write_text("model: cantilever\ntask: modes\noptions: {refin: 2}\n")
    rc, err = _err(["run", str(cfg)])
    assert rc == 2 and "backend 'fe': unknown option 'refin'" in err
    cfg.write_text(f"model: cantilever\ntask: simulate\nout: {tmp_path}/no/such/x.nc\n")
    rc, err = _err(["run", str(cfg)])
    assert rc == 2 and f"{cfg}: out {tmp_path}/no/such/x.nc: the folder {tmp_path}/no/such does not exist" in err


def test_bad_pose_through_the_real_console_script():
    r = subprocess.run([sys.executable, "-m", "flexchaos", "modes", "--pose", '{"x": 1}'], capture_output=True,
                       text=True, timeout=120)
    assert r.returncode == 2 and "Traceback" not in r.stderr and "--pose: must name each motor once" in r.stderr


def test_good_poses_still_work():
    rc, _ = _err(["modes", "--pose", "[0, 1.3, -0.5, 0, 0]", "--n", "2"])
    assert rc == 0
    rc, _ = _err(["modes", "cantilever", "--pose", '{"clamp": 10}', "--n", "1"])
    assert rc == 0
