"""Every registered backend against the shared contract (validation.conformance)."""

import json

import pytest

from flexchaos.backends import names, unavailable_reason
from flexchaos.cli import main
from flexchaos.validation.conformance import all_checks


def _id(val):
    return val.__name__.removeprefix("check_") if callable(val) else str(val)


@pytest.mark.parametrize("backend,check", list(all_checks()), ids=_id)
def test_conformance(backend, check):
    why = unavailable_reason(backend)
    if why:
        pytest.skip(why)
    check(backend)


def test_builtin_backends_registered():
    assert {"fe", "exudyn", "mujoco"} <= set(names())


def test_unknown_backend_lists_available(capsys):
    assert main(["modes", "--backend", "nope"]) == 2
    err = capsys.readouterr().err
    assert "unknown backend 'nope'" in err and "fe" in err and "Traceback" not in err


@pytest.mark.parametrize("backend", names())
def test_cli_modes_json(backend, capsys):
    why = unavailable_reason(backend)
    if why:
        pytest.skip(why)
    assert main(["modes", "--backend", backend, "--n", "2", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["backend"] == backend and len(out["frequencies_hz"]) == 2
    assert out["pose"] == {"theta": [0.0, 1.5707963267948966, 0.0, 0.0, 0.0]}


@pytest.mark.parametrize("backend", names())
def test_cli_simulate_writes_netcdf(backend, tmp_path):
    why = unavailable_reason(backend)
    if why:
        pytest.skip(why)
    from flexchaos.results import load
    out = tmp_path / "run.nc"
    assert main(["simulate", "--backend", backend, "--t-end", "0.2", "--out", str(out), "--quiet"]) == 0
    ds = load(out)
    assert ds.attrs["backend"] == backend and ds.sizes["time"] == 21


@pytest.mark.slow
@pytest.mark.parametrize("backend", names())
def test_long_run_reaches_t_end(backend):
    """The paper preset's 200 s runs: time round-off accumulated over 1e5-1e6 internal steps must
    not make a backend refuse its last sample (it did on exudyn and mujoco)."""
    why = unavailable_reason(backend)
    if why:
        pytest.skip(why)
    from flexchaos.backends import create
    ds = create(backend, "controllable_robot").simulate(t_end=200.0)
    assert ds.sizes["time"] == 20001
    assert float(ds.time[-1]) == pytest.approx(200.0)
