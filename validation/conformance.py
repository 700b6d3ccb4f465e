"""Conformance checks every backend must pass (in the manner of scikit-learn's
``check_estimator``/``parametrize_with_checks``).

Each check takes a backend name and raises ``AssertionError`` on a violation of the contract of
:class:`~flexchaos.backends.base.Simulator` and :mod:`flexchaos.results`. ``all_checks()``
yields ``(backend, check)`` pairs for pytest parametrization; ``check_backend(name)`` runs them
all (useful for a third-party backend's own test suite)."""

from __future__ import annotations

import functools
import json
import math

import numpy as np

from ..backends import create, names, unavailable_reason
from ..errors import FlexchaosError
from ..models import load_model
from ..results import RESPONSE_VARS, UNITS, load, save

SHORT_RUN = {"t_end": 0.3, "dt": 0.01}


@functools.lru_cache(maxsize=None)
def _sim(name: str, model: str = "controllable_robot"):
    return create(name, model)


@functools.lru_cache(maxsize=None)
def _short(name: str):
    return _sim(name).simulate(**SHORT_RUN)


def check_modes_contract(name):
    sim = _sim(name)
    ds = sim.modes(n=3)
    assert ds.attrs["kind"] == "modes" and ds.attrs["backend"] == name
    f = ds.frequency_hz.values
    assert f.shape == (3,) and np.all(np.isfinite(f)) and np.all(f > 0), f
    assert np.all(np.diff(f) >= -1e-9 * f[-1]), "frequencies must be ascending"
    assert ds.attrs["model_hash"] == sim.model.hash
    json.loads(ds.attrs["versions"]), json.loads(ds.attrs["settings"]), json.loads(ds.attrs["pose"])


def check_modes_pose_argument(name):
    sim = _sim(name)
    a = sim.modes(None, n=1).frequency_hz.values[0]
    b = sim.modes("test", n=1).frequency_hz.values[0]
    c = sim.modes(list(sim.model.test_pose.pose.theta), n=1).frequency_hz.values[0]
    assert a == b == c


def check_paper_frequency_order(name):
    """f1 at the test pose is within 10 % of the paper's 6.84 Hz for any backend (same sections)."""
    f1 = _sim(name).modes(n=1).frequency_hz.values[0]
    assert abs(f1 / 6.84 - 1) < 0.10, f1


def check_cantilever_first_frequency(name):
    model = load_model("cantilever")
    b = model.members[0]
    eb = 1.875104**2 / (2 * math.pi * b.length**2) * math.sqrt(model.bending_stiffness(b) / model.mass_per_length(b))
    f1 = _sim(name, "cantilever").modes(n=1).frequency_hz.values[0]
    assert abs(f1 / eb - 1) < 0.02, (f1, eb)


def check_response_contract(name):
    ds = _short(name)
    assert ds.attrs["kind"] == "response" and ds.attrs["backend"] == name
    n = int(round(SHORT_RUN["t_end"] / SHORT_RUN["dt"])) + 1
    assert ds.sizes["time"] == n
    assert np.allclose(np.diff(ds.time.values), SHORT_RUN["dt"])
    for v in RESPONSE_VARS:
        assert v in ds, v
        assert ds[v].attrs["units"] == UNITS[v]
        assert np.all(np.isfinite(ds[v].values)), v
    s = json.loads(ds.attrs["settings"])
    for k in ("t_end", "dt", "method"):
        assert k in s, k
    assert ds.attrs["model_hash"] == _sim(name).model.hash


def check_rigid_path_is_the_trajectory(name):
    """The rigid wrist path equals Eq. (24) at every sample (it comes from the shared kinematics)."""
    ds = _short(name)
    m = _sim(name).model
    t = ds.time.values
    x0, _, zb = m.trajectory.start
    R, w = m.trajectory.radius, m.trajectory.omega
    assert np.abs(ds.rigid_x.values - (x0 - R * np.sin(w * t))).max() < 1e-9
    assert np.abs(ds.rigid_y.values - (zb + R - R * np.cos(w * t))).max() < 1e-9


def check_elastic_motion_is_small(name):
    ds = _short(name)
    assert float(np.abs(ds.x).max()) < 0.05 and float(np.abs(ds.y).max()) < 0.05
    assert float(np.abs(ds.y).max()) > 1e-7, "the wrist must respond to gravity and inertia"


def check_bad_settings_rejected(name):
    sim = _sim(name)
    for kw in ({"dt": -0.01}, {"t_end": 0.0}, {"method": "no-such-method"}, {"dt": float("nan")}):
        try:
            sim.simulate(**kw)
        except FlexchaosError:
            continue
        raise AssertionError(f"{kw} was accepted")


def check_netcdf_roundtrip(name, tmp_dir=None):
    import tempfile
    from pathlib import Path
    ds = _short(name)
    with tempfile.TemporaryDirectory(dir=tmp_dir) as d:
        p = save(ds, Path(d) / "run.nc")
        back = load(p)
    for v in RESPONSE_VARS:
        assert np.array_equal(back[v].values, ds[v].values)
    assert back.attrs["model_hash"] == ds.attrs["model_hash"]


CHECKS = [check_modes_contract, check_modes_pose_argument, check_paper_frequency_order,
          check_cantilever_first_frequency, check_response_contract, check_rigid_path_is_the_trajectory,
          check_elastic_motion_is_small, check_bad_settings_rejected, check_netcdf_roundtrip]


def all_checks():
    for name in names():
        for check in CHECKS:
            yield name, check


def check_backend(name):
    why = unavailable_reason(name)
    if why:
        raise FlexchaosError(why)
    for check in CHECKS:
        check(name)
