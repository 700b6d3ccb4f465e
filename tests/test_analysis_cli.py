"""``flexchaos lyapunov`` / ``flexchaos zero-one``: JSON output and clear errors (exit 2, no traceback)."""

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
import xarray as xr

from flexchaos.analysis import testsystems as ts
from flexchaos.cli import main

EXE = Path(sys.executable).with_name("flexchaos")
LYAP_KEYS = {"mle", "exponential_divergence", "delay", "embedding_dimension", "mean_period",
             "fit_range", "r2", "divergence_rise", "n_points"}


@pytest.fixture(scope="module")
def files(tmp_path_factory):
    d = tmp_path_factory.mktemp("series")
    henon = ts.henon_series(600)
    np.save(d / "henon.npy", henon)
    t = np.arange(600) * 1.0
    np.savetxt(d / "henon.csv", np.column_stack([t, henon, henon ** 2]), delimiter=",",
               header="time,x,x2", comments="")
    ds = xr.Dataset({"x": ("time", henon), "y": ("time", np.roll(henon, 1))}, coords={"time": t})
    ds.to_netcdf(d / "henon.nc", engine="h5netcdf")
    bad = henon.copy()
    bad[77] = np.nan
    np.save(d / "nan.npy", bad)
    np.save(d / "short.npy", henon[:40])
    np.save(d / "henon2000.npy", ts.henon_series(2000))
    np.save(d / "complex.npy", henon + 1j)
    np.save(d / "text.npy", np.array(["a", "b"] * 300))
    np.save(d / "huge.npy", henon * 1e200)
    np.save(d / "tiny.npy", henon * 1e-300)
    t_uneven = t * (1 + 1e-3 * np.sin(t))
    np.savetxt(d / "uneven.csv", np.column_stack([t_uneven, henon]), delimiter=",", header="time,x", comments="")
    return d


def _json(capsys, argv):
    assert main(argv) == 0
    return json.loads(capsys.readouterr().out)


def test_lyapunov_json_from_npy_csv_nc(files, capsys):
    a = _json(capsys, ["lyapunov", str(files / "henon.npy"), "--dt", "1", "--json"])
    assert LYAP_KEYS <= a.keys()
    assert a["exponential_divergence"] is True
    assert abs(a["mle"] / ts.HENON_LLE - 1) < 0.10
    b = _json(capsys, ["lyapunov", str(files / "henon.csv"), "--dt", "1", "--json"])
    assert b["column"] == "x" and b["mle"] == a["mle"]            # first non-time column
    c = _json(capsys, ["lyapunov", str(files / "henon.nc"), "--dt", "1", "--column", "x", "--json"])
    assert c["mle"] == a["mle"]


def test_lyapunov_dt_from_the_files_time(files, capsys):
    """Without --dt the step comes from the file's time: a .nc time coordinate or a .csv time
    column (the README's ``flexchaos lyapunov run.nc --column x``); the same result as with it."""
    a = _json(capsys, ["lyapunov", str(files / "henon.nc"), "--column", "x", "--json"])
    b = _json(capsys, ["lyapunov", str(files / "henon.nc"), "--column", "x", "--dt", "1", "--json"])
    c = _json(capsys, ["lyapunov", str(files / "henon.csv"), "--json"])
    assert a["dt"] == b["dt"] == c["dt"] == 1.0 and a["mle"] == b["mle"] == c["mle"]


def test_lyapunov_text_output(files, capsys):
    assert main(["lyapunov", str(files / "henon.npy"), "--dt", "0.5"]) == 0
    out = capsys.readouterr().out
    assert "1/s" in out and "exponential divergence" in out


def test_lyapunov_fit_option(files, capsys, series):
    """--fit: on a spiral flow whose divergence curve bends upward (Rössler's classic, a shipped
    record) the default fits line + offset and prints the straight line's slope beside it;
    --fit line gives that slope as the exponent; a fit model that does not exist exits 2."""
    np.save(files / "rossler.npy", series("rossler_classic_x"))
    a = _json(capsys, ["lyapunov", str(files / "rossler.npy"), "--dt", "0.1", "--json"])
    b = _json(capsys, ["lyapunov", str(files / "rossler.npy"), "--dt", "0.1", "--fit", "line", "--json"])
    assert a["parameters"]["fit_model"] == "line + offset" and b["parameters"]["fit_model"] == "line"
    assert b["mle"] == a["mle_line"] < a["mle"]
    assert main(["lyapunov", str(files / "rossler.npy"), "--dt", "0.1"]) == 0
    assert f"fit: line + offset (the straight line's slope {a['mle_line']:.4g} 1/s)" in capsys.readouterr().out
    with pytest.raises(SystemExit) as exc:
        main(["lyapunov", str(files / "rossler.npy"), "--dt", "0.1", "--fit", "cubic"])
    assert exc.value.code == 2 and "invalid choice: 'cubic'" in capsys.readouterr().err


def test_zero_one_json(files, capsys):
    z = _json(capsys, ["zero-one", str(files / "henon2000.npy"), "--json"])
    assert z["K"] > 0.9 and z["verdict"] == "chaotic" and "subsample" in z


def test_zero_one_says_too_short_instead_of_a_number(files, capsys):
    """600 points: Gottwald & Melbourne's ~1000 are not there, so no K is printed."""
    z = _json(capsys, ["zero-one", str(files / "henon.npy"), "--json"])
    assert z["K"] is None and z["verdict"] == "too short" and z["n_used"] == 600
    assert main(["zero-one", str(files / "henon.npy")]) == 0
    out = capsys.readouterr().out
    assert "no K: too short" in out and "K =" not in out
    assert "at least 1000" in out


def test_dt_from_a_cf_time_coordinate_is_in_seconds(files, tmp_path, capsys):
    """A time coordinate with CF units ("seconds since ...") is decoded to datetimes, whose float
    value is nanoseconds: --dt defaulted to 1e9 s. It is the step in seconds now."""
    ds = xr.open_dataset(files / "henon.nc", engine="h5netcdf").load()
    ds["time"].attrs["units"] = "seconds since 2000-01-01"
    ds.to_netcdf(tmp_path / "cf.nc", engine="h5netcdf")
    assert xr.open_dataset(tmp_path / "cf.nc", engine="h5netcdf")["time"].dtype.kind == "M"
    a = _json(capsys, ["lyapunov", str(tmp_path / "cf.nc"), "--column", "x", "--json"])
    b = _json(capsys, ["lyapunov", str(files / "henon.nc"), "--column", "x", "--dt", "1", "--json"])
    assert a["dt"] == 1.0 and a["mle"] == b["mle"]


def test_zero_one_once_per_forcing_period(tmp_path, capsys):
    t = np.arange(0, 4000.0, 0.01)
    x = np.sin(2 * np.pi * 0.25 * t) + 0.3 * np.sin(2 * np.pi * 1.1 * t)    # forced at T = 4 s
    np.save(tmp_path / "forced.npy", x)
    z = _json(capsys, ["zero-one", str(tmp_path / "forced.npy"), "--subsample", "period",
                       "--period", "4", "--dt", "0.01", "--json"])
    assert z["subsample"] == 400 and z["n_used"] == 1000 and "forcing period" in z["sampling"]
    assert z["K"] < 0.1 and z["verdict"] == "regular"
    assert main(["zero-one", str(tmp_path / "forced.npy"), "--subsample", "period", "--period", "4.003",
                 "--dt", "0.01"]) == 2
    assert "not a whole number of samples" in capsys.readouterr().err


@pytest.mark.parametrize("argv,message", [
    (["lyapunov", "{d}/missing.csv", "--dt", "1"], "missing.csv: no such file"),
    (["lyapunov", "{d}/henon.csv", "--dt", "1", "--column", "q"], "no column 'q'; available: time, x, x2"),
    (["lyapunov", "{d}/henon.nc", "--dt", "1", "--column", "z"], "no variable 'z'; available: x, y"),
    (["lyapunov", "{d}/henon.nc", "--dt", "1"], "choose one with --column"),
    (["lyapunov", "{d}/nan.npy", "--dt", "1"], "first at index 77"),
    (["lyapunov", "{d}/short.npy", "--dt", "1", "--delay", "1", "--dim", "2"], "needs at least"),
    (["lyapunov", "{d}/henon.npy", "--dt", "1", "--prefilter", "4"], "prefilter must be None, 'auto' or an odd width"),
    (["lyapunov", "{d}/henon.npy", "--dt", "1", "--prefilter", "wide"], "--prefilter must be 'auto' or an odd integer"),
    (["lyapunov", "{d}/henon.npy", "--dt", "1", "--denoise", "1.5"], "--denoise must be 'auto' or a noise level"),
    (["lyapunov", "{d}/henon.npy", "--dt", "1", "--denoise", "strong"], "--denoise must be 'auto' or a noise level"),
    (["lyapunov", "{d}/henon.npy"], "henon.npy: no time coordinate or time column"),
    (["lyapunov", "{d}/uneven.csv"], "its time values are not uniformly spaced"),
    (["zero-one", "{d}/short.npy"], "needs at least 100"),
    # not real numbers: refused, not cast (an imaginary part dropped) or a numpy traceback
    (["lyapunov", "{d}/complex.npy", "--dt", "1"], "complex.npy holds complex numbers"),
    (["zero-one", "{d}/text.npy"], "text.npy holds values of type <U1"),
    # magnitudes whose squares overflow or underflow: named, not "the series is constant"
    (["lyapunov", "{d}/huge.npy", "--dt", "1"], "values reach 1.28e+200"),
    (["zero-one", "{d}/tiny.npy"], "values span only"),
    (["zero-one", "{d}/henon.csv", "--column", "nope"], "available: time, x, x2"),
])
def test_errors_are_clear(files, capsys, argv, message):
    argv = [a.format(d=files) for a in argv]
    assert main(argv) == 2
    err = capsys.readouterr().err
    assert err.startswith("flexchaos: error: ") and message in err and "Traceback" not in err


def test_installed_command_exit_code_and_no_traceback(files):
    if not EXE.exists():
        pytest.skip("flexchaos script not installed next to the interpreter")
    ok = subprocess.run([str(EXE), "lyapunov", str(files / "henon.npy"), "--dt", "1", "--json"],
                        capture_output=True, text=True, timeout=120)
    assert ok.returncode == 0 and LYAP_KEYS <= json.loads(ok.stdout).keys()
    bad = subprocess.run([str(EXE), "lyapunov", str(files / "nan.npy"), "--dt", "1"],
                         capture_output=True, text=True, timeout=120)
    assert bad.returncode == 2 and "index 77" in bad.stderr and "Traceback" not in bad.stderr


@pytest.mark.parametrize("command", ["lyapunov", "zero-one"])
def test_analysis_commands_import_no_engine(files, command):
    """`flexchaos lyapunov` / `zero-one` on a .npy file import numpy and scipy's KD-tree only:
    no engine, pinocchio, numba, xarray, matplotlib, pydantic or scipy.signal (their imports
    were most of the command's 1.5 s; benchmarks/bench_analysis.py times it)."""
    code = ("import sys, json\nfrom flexchaos.cli import main\n"
            f"rc = main([{command!r}, {str(files / 'henon2000.npy')!r}, '--dt', '1', '--json'])\n"
            "print(json.dumps(sorted(sys.modules)))\nsys.exit(rc)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    mods = set(json.loads(out.stdout.strip().splitlines()[-1]))
    heavy = {"mujoco", "exudyn", "pinocchio", "numba", "xarray", "matplotlib", "pydantic", "scipy.signal",
             "scipy.interpolate", "pandas", "flexchaos.backends", "flexchaos.models"}
    assert not heavy & mods, sorted(heavy & mods)


def test_lyapunov_denoise_option(files, capsys):
    assert main(["lyapunov", f"{files}/henon.npy", "--dt", "1", "--denoise", "0.05", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["parameters"]["denoise"] == 0.05 and out["parameters"]["noise_level"] == [0.05]
    assert any("Schreiber" in n for n in out["notes"])


def test_lyapunov_jacobian_option(files, capsys):
    assert main(["lyapunov", f"{files}/henon.npy", "--dt", "1", "--jacobian"]) == 0
    assert "local-Jacobian cross-check:" in capsys.readouterr().out
    assert main(["lyapunov", f"{files}/henon.npy", "--dt", "1", "--jacobian", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["mle_jacobian"] > 0 and out["parameters"]["jacobian_step"] == 1


def test_lyapunov_surrogates_option(files, capsys, series):
    """--surrogates N tests the series against IAAFT surrogates (a linear Gaussian process): on a
    chaotic flow (the shipped classic Rössler record) the null is rejected; on red noise (a fixed
    draw of ``stochastic_controls``, p = 0.6 there, far from 5 %) it is not, and the text says the
    series is consistent with linear stochastic dynamics. Without the option a divergent verdict
    carries the note that divergence alone is not chaos. Fewer than 19 surrogates exit 2."""
    np.save(files / "rossler3000.npy", series("rossler_classic_x")[:3000])
    np.save(files / "red.npy", ts.stochastic_controls(3000, seed=0)["red noise, AR(1) phi = 0.999"])
    a = _json(capsys, ["lyapunov", str(files / "rossler3000.npy"), "--dt", "0.1", "--surrogates", "19", "--json"])
    assert a["surrogate_test"]["null"] == "iaaft" and a["surrogate_test"]["n_surrogates"] == 19
    assert a["surrogate_test"]["rejected"] is True and a["surrogate_test"]["p_value"] == 0.05
    b = _json(capsys, ["lyapunov", str(files / "red.npy"), "--dt", "1", "--surrogates", "19", "--json"])
    assert b["surrogate_test"]["rejected"] is False and b["surrogate_test"]["p_value"] > 0.2
    assert main(["lyapunov", str(files / "red.npy"), "--dt", "1", "--surrogates", "19"]) == 0
    assert "NOT rejected: the series is consistent with linear stochastic dynamics" in capsys.readouterr().out
    assert main(["lyapunov", str(files / "henon.npy"), "--dt", "1"]) == 0
    assert "exponential divergence alone is not chaos" in capsys.readouterr().out
    assert main(["lyapunov", str(files / "henon.npy"), "--dt", "1", "--surrogates", "5"]) == 2
    assert "--surrogates must be at least 19" in capsys.readouterr().err


def test_lyapunov_prints_one_verdict_line_with_the_rise_it_judged(series, tmp_path, capsys):
    """On a record whose divergence curve is extended for the verdict (Rössler: the first
    horizon's fitted line rises 1.15 e-folds, the judged curve 1.57), the summary printed the first
    and a note the second: now one verdict line with the judged rise and R^2; JSON adds
    verdict_rise, verdict_r2 and verdict_text beside the old keys."""
    np.save(tmp_path / "r.npy", series("rossler_classic_x"))
    d = _json(capsys, ["lyapunov", str(tmp_path / "r.npy"), "--dt", "0.01", "--json"])
    assert LYAP_KEYS <= d.keys() and {"verdict_rise", "verdict_r2", "verdict_text"} <= d.keys()
    assert abs(d["verdict_rise"] - d["divergence_rise"]) > 0.1       # the case where the two differ
    assert main(["lyapunov", str(tmp_path / "r.npy"), "--dt", "0.01"]) == 0
    lines = [l for l in capsys.readouterr().out.splitlines() if not l.strip().startswith("note:")]
    verdict = [l for l in lines if l.strip().startswith("verdict:")]
    assert len(verdict) == 1 and verdict[0].strip() == "verdict: " + d["verdict_text"]
    assert f"rise {d['verdict_rise']:.2f} e-folds, R^2 {d['verdict_r2']:.3f}" in verdict[0]
    assert sum("rise" in l for l in lines) == 1 and "exponential divergence" in verdict[0]


def test_t_start_drops_the_transient(files, tmp_path, capsys):
    a = _json(capsys, ["lyapunov", str(files / "henon.nc"), "--column", "x", "--json"])
    b = _json(capsys, ["lyapunov", str(files / "henon.nc"), "--column", "x", "--t-start", "100", "--json"])
    assert a["n_points"] == 600 and b["n_points"] == 500 and b["t_start"] == 100   # time 0, 1, ..., 599
    c = _json(capsys, ["lyapunov", str(files / "henon.npy"), "--dt", "2", "--t-start", "100", "--json"])
    assert c["n_points"] == 550                                     # no time in the file: index x --dt
    np.save(tmp_path / "h.npy", ts.henon_series(1600))
    z0 = _json(capsys, ["zero-one", str(tmp_path / "h.npy"), "--json"])
    z = _json(capsys, ["zero-one", str(tmp_path / "h.npy"), "--dt", "1", "--t-start", "700", "--json"])
    assert z0["n_points"] == 1600 and z0["verdict"] == "chaotic"
    assert z["n_points"] == 900 and z["verdict"] == "too short" and z["t_start"] == 700   # below 1000 points
    assert main(["zero-one", str(tmp_path / "h.npy"), "--dt", "1", "--t-start", "700"]) == 0
    out = capsys.readouterr().out
    assert "from t = 700 s" in out and sum(l.strip().startswith("verdict:") for l in out.splitlines()) == 1


@pytest.mark.parametrize("argv, expected", [
    (["lyapunov", "{d}/henon.nc", "--column", "x", "--t-start", "600"], "--t-start 600 s leaves no samples (the "
                                                                         "series spans 0-599 s)"),
    (["zero-one", "{d}/henon.npy", "--t-start", "5"], "--t-start needs the samples' times: the file has no time "
                                                      "coordinate or time column; give --dt"),
    (["lyapunov", "{d}/henon.npy", "--dt", "1", "--t-start", "nan"], "--t-start must be a finite time"),
])
def test_t_start_errors(files, argv, expected, capsys):
    assert main([a.format(d=files) for a in argv]) == 2
    err = capsys.readouterr().err
    assert expected in err and len(err.strip().splitlines()) == 1
