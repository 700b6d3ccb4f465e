"""Result files follow the CF basics and open without xarray (issue 15): every kind flexchaos
writes (response, modes, frames) read with netCDF4-python and with h5py, and ncdump when it is
installed."""

from __future__ import annotations

import shutil
import subprocess

import numpy as np
import pytest

from flexchaos.results import CF_CONVENTIONS, load, save


@pytest.fixture(scope="module")
def files(tmp_path_factory, fe_robot):
    from flexchaos.validation.drawing import motion_frames
    d = tmp_path_factory.mktemp("nc")
    return {"response": save(fe_robot.simulate(t_end=0.5), d / "response.nc"),
            "modes": save(fe_robot.modes(n=4), d / "modes.nc"),
            "frames": save(motion_frames(fe_robot, n_frames=4), d / "frames.nc")}


KINDS = ["response", "modes", "frames"]


@pytest.mark.parametrize("kind", KINDS)
def test_netcdf4_reads_every_kind_with_the_cf_basics(files, kind):
    netCDF4 = pytest.importorskip("netCDF4")
    ref = load(files[kind])
    with netCDF4.Dataset(files[kind]) as nc:
        assert nc.getncattr("Conventions") == CF_CONVENTIONS and nc.getncattr("kind") == kind
        assert "flexchaos" in nc.getncattr("title") and "flexchaos" in nc.getncattr("history")
        assert set(ref.variables) <= set(nc.variables)
        for name, v in nc.variables.items():
            attrs = set(v.ncattrs())
            assert "long_name" in attrs, name
            if v.dtype != str:
                assert "units" in attrs and "_FillValue" not in attrs, name
                assert np.array_equal(np.asarray(v[:]), ref[name].values), name
                assert v.getncattr("units") == ref[name].attrs["units"]
            else:
                assert list(v[:]) == list(ref[name].values)


@pytest.mark.parametrize("kind", KINDS)
def test_h5py_reads_the_same_numbers(files, kind):
    import h5py
    ref = load(files[kind])
    with h5py.File(files[kind], "r") as f:
        assert f.attrs["Conventions"] == CF_CONVENTIONS
        for name in ref.data_vars:
            assert np.array_equal(f[name][()], ref[name].values), name
            assert f[name].attrs["long_name"] == ref[name].attrs["long_name"]


@pytest.mark.skipif(shutil.which("ncdump") is None, reason="ncdump is not installed (apt-get install netcdf-bin)")
@pytest.mark.parametrize("kind", KINDS)
def test_ncdump_reads_the_header(files, kind):
    r = subprocess.run(["ncdump", "-h", str(files[kind])], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0, r.stderr
    assert f':Conventions = "{CF_CONVENTIONS}"' in r.stdout and "long_name" in r.stdout


def test_identical_inputs_still_give_identical_bytes(fe_robot, tmp_path):
    a = save(fe_robot.modes(n=2), tmp_path / "a.nc").read_bytes()
    b = save(fe_robot.modes(n=2), tmp_path / "b.nc").read_bytes()
    assert a == b


def _in_memory(fe_robot):
    from flexchaos.validation.drawing import motion_frames
    return {"response": fe_robot.simulate(t_end=0.3), "modes": fe_robot.modes(n=3),
            "frames": motion_frames(fe_robot, n_frames=3)}


def test_in_memory_datasets_carry_the_cf_attributes_from_creation(fe_robot):
    """long_name was on the variables only, not on the coordinates (time) nor on frequency_hz,
    until the Dataset was saved: now every variable and coordinate has it at creation, and the
    file adds nothing to them."""
    for kind, ds in _in_memory(fe_robot).items():
        for name, da in list(ds.data_vars.items()) + list(ds.coords.items()):
            assert "long_name" in da.attrs, (kind, name)
            if da.dtype.kind in "fiu":
                assert "units" in da.attrs, (kind, name)
    ds = _in_memory(fe_robot)["modes"]
    assert ds.frequency_hz.attrs == {"units": "Hz", "long_name": "natural frequency at the frozen pose"}


def _check_run_attrs(ds):
    import json
    s = json.loads(ds.attrs["settings"])
    for key in ("radius", "omega", "dt", "t_end"):
        assert isinstance(ds.attrs[key], float) and ds.attrs[key] == s[key], key
    assert ds.attrs["method"] == s["method"]
    assert ds.attrs["run_attribute_units"] == "radius: m, omega: rad/s, dt: s, t_end: s"


def test_the_response_carries_its_run_parameters_as_numbers(fe_robot, tmp_path):
    ds = fe_robot.simulate(radius=0.04, omega=2.0, t_end=0.3, dt=0.01)
    _check_run_attrs(ds)
    assert (ds.attrs["radius"], ds.attrs["omega"], ds.attrs["t_end"]) == (0.04, 2.0, 0.3)
    back = load(save(ds, tmp_path / "r.nc"))
    _check_run_attrs(back)
    netCDF4 = pytest.importorskip("netCDF4")
    with netCDF4.Dataset(tmp_path / "r.nc") as nc:                 # numbers in the file too, not strings
        assert float(nc.getncattr("omega")) == 2.0 and not isinstance(nc.getncattr("omega"), str)


def test_a_motor_trajectory_has_no_radius_attribute():
    from flexchaos.backends import create
    ds = create("fe", "crank_rocker").simulate(t_end=0.01)
    assert "radius" not in ds.attrs and ds.attrs["omega"] > 0 and ds.attrs["dt"] == 5e-4


@pytest.mark.parametrize("backend", [pytest.param("mujoco", marks=pytest.mark.mujoco),
                                     pytest.param("exudyn", marks=pytest.mark.exudyn)])
def test_engine_responses_carry_the_run_parameters(backend):
    pytest.importorskip(backend)
    from flexchaos.backends import create
    ds = create(backend, "controllable_robot").simulate(t_end=0.05)
    _check_run_attrs(ds)
    assert "long_name" in ds.time.attrs
