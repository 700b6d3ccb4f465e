"""The one result type every backend returns: an :class:`xarray.Dataset`.

Three kinds, told apart by ``attrs["kind"]``:

``response`` (from ``Simulator.simulate``)
    dim ``time`` [s]; wrist-tip elastic motion relative to the rigid motion, in the plane of the
    mechanism: ``x``, ``y`` [m] (plane axes; for the paper's robot x = global X, y = global Z)
    and ``rz`` [rad] (rotation about the plane normal, counter-clockwise from x to y); their
    rates ``vx, vy, vrz`` and accelerations ``ax, ay, arz``; the rigid wrist path ``rigid_x``,
    ``rigid_y`` [m]. Backends may add more variables (e.g. ``q`` with dims ``time, dof``).

``modes`` (from ``Simulator.modes``)
    dim ``mode``; ``frequency_hz`` and, when available, ``damping_ratio``, the backend's own
    eigenvectors ``shape`` (dims ``dof, mode``) and the mode shapes at common stations ``ux``,
    ``uy`` (dims ``station, mode``; coordinates ``station_member``, ``station_s``: the stations
    of :func:`shape_stations`, the same for every backend): the plane displacements of the
    members' material points, scaled so that the largest displacement is 1 and its largest
    component positive. These are what the report's mode-shape figure and MAC values compare.

``frames`` (for animations, :func:`frames_dataset`)
    dims ``frame, station``; ``x``, ``y`` [m]: the plane positions of the members' points at the
    common stations at the frame times (coordinate ``time``), ``rigid_x``, ``rigid_y`` those of
    the rigid motion.

All carry provenance in attrs: ``backend``, ``model_name``, ``model_hash``, ``versions`` and
``settings`` (JSON strings), ``flexchaos_version``; a ``response`` also its run parameters as
attributes of their own (:data:`RUN_ATTRS`: ``radius`` [m], ``omega`` [rad/s], ``dt``, ``t_end``
[s] as numbers, ``method``). Every variable and coordinate has ``units`` (numbers) and
``long_name`` from creation (:func:`set_variable_attrs`), not only once saved. Files are NetCDF (h5netcdf engine) written
atomically (temporary file + rename) so an interrupted write never leaves a file that reads as
data.
"""

from __future__ import annotations

import functools
import json
import os
import tempfile
from importlib import metadata
from pathlib import Path
from typing import Any, Mapping

import numpy as np
import xarray as xr

from ._json import jsonable  # noqa: F401  (re-exported: the one converter)
from .errors import FlexchaosError, SimulationError

RESPONSE_CHANNELS = ("x", "y", "rz")
RESPONSE_VARS = ("x", "y", "rz", "vx", "vy", "vrz", "ax", "ay", "arz", "rigid_x", "rigid_y")
UNITS = {
    "x": "m", "y": "m", "rz": "rad",
    "vx": "m/s", "vy": "m/s", "vrz": "rad/s",
    "ax": "m/s^2", "ay": "m/s^2", "arz": "rad/s^2",
    "rigid_x": "m", "rigid_y": "m",
}
LONG_NAMES = {
    "x": "wrist elastic displacement, plane x", "y": "wrist elastic displacement, plane y",
    "rz": "wrist elastic rotation about the plane normal",
    "vx": "wrist elastic velocity, plane x", "vy": "wrist elastic velocity, plane y",
    "vrz": "wrist elastic angular velocity", "ax": "wrist elastic acceleration, plane x",
    "ay": "wrist elastic acceleration, plane y", "arz": "wrist elastic angular acceleration",
    "rigid_x": "rigid wrist path, plane x", "rigid_y": "rigid wrist path, plane y",
}


#: units and long names of the variables and coordinates of the result kinds that the Dataset
#: builders below do not set themselves (``save`` fills them in; CF basics, see ``cf_basics``)
VARIABLE_ATTRS = {
    "time": ("s", "time"),
    "mode": ("1", "mode number (ascending frequency)"),
    "frequency_hz": ("Hz", "natural frequency at the frozen pose"),
    "damping_ratio": ("1", "modal damping ratio of the Rayleigh damping at the frequency"),
    "shape": ("1", "eigenvector in the backend's own coordinates (arbitrary scale)"),
    "station_s": ("1", "station along the member: fraction of its length from its start"),
    "station_member": (None, "member of the station"),
}
#: CF version whose basics the files follow (global Conventions/title/history, units and
#: long_name on every variable; strings carry long_name only, CF gives labels no units)
CF_CONVENTIONS = "CF-1.10"


def package_versions(*names: str) -> dict[str, str]:
    """Installed versions of flexchaos, numpy, scipy, xarray and the given engine packages."""
    return {n: _version(n) for n in ("flexchaos", "numpy", "scipy", "xarray", *names)}


@functools.lru_cache(maxsize=None)
def _version(name: str) -> str:
    """One package's version, read once per process (every result's provenance asks for them:
    reading the installed metadata cost about 8 ms per ``modes()`` call, 1 s per f1 sweep)."""
    try:
        return metadata.version(name)
    except metadata.PackageNotFoundError:
        return "not installed"


def _attrs(kind: str, backend: str, model, settings: Mapping[str, Any], engines=()) -> dict:
    return {
        "kind": kind,
        "backend": backend,
        "model_name": model.name,
        "model_hash": model.hash,
        "versions": json.dumps(package_versions(*engines), sort_keys=True),
        "settings": json.dumps(jsonable(settings), sort_keys=True),
    }


#: run parameters a ``response`` carries as attributes of their own (numbers, and the method's
#: name) besides the ``settings`` JSON string, with their units; one absent from the run's
#: settings (e.g. the radius of a motor trajectory) is not written (attributes have no null)
RUN_ATTRS = {"radius": "m", "omega": "rad/s", "dt": "s", "t_end": "s", "method": None}


def set_variable_attrs(ds: xr.Dataset) -> xr.Dataset:
    """``units`` and ``long_name`` on every variable and coordinate of ``ds`` (in place) where
    not set: from :data:`VARIABLE_ATTRS`, :data:`UNITS` and :data:`LONG_NAMES`; a variable no
    table knows gets its name as long_name and no invented unit; strings get no units. The
    builders below call it, so a Dataset in memory carries what its file will."""
    for name, da in list(ds.data_vars.items()) + list(ds.coords.items()):
        units, long_name = VARIABLE_ATTRS.get(name, (UNITS.get(name), LONG_NAMES.get(name, name)))
        if "units" not in da.attrs and units is not None and da.dtype.kind in "fiu":
            da.attrs["units"] = units
        da.attrs.setdefault("long_name", long_name)
    return ds


def response_dataset(time, data: Mapping[str, np.ndarray], *, backend: str, model,
                     settings: Mapping[str, Any], engines=(), extra: Mapping[str, xr.DataArray] | None = None
                     ) -> xr.Dataset:
    """Build a ``response`` Dataset; refuses non-finite data (no NaN ever reaches a result)."""
    time = np.asarray(time, dtype=float)
    missing = [v for v in RESPONSE_VARS if v not in data]
    if missing:
        raise ValueError(f"response_dataset: missing variables {missing}")
    vars_ = {}
    for name in RESPONSE_VARS:
        arr = np.asarray(data[name], dtype=float)
        if arr.shape != time.shape:
            raise ValueError(f"response_dataset: {name} has shape {arr.shape}, time has {time.shape}")
        bad = ~np.isfinite(arr)
        if bad.any():
            t_bad = float(time[np.argmax(bad)])
            raise SimulationError(f"{backend}: non-finite {name} at t = {t_bad:.6g} s; result not written")
        vars_[name] = xr.DataArray(arr, dims=("time",), attrs={"units": UNITS[name], "long_name": LONG_NAMES[name]})
    ds = xr.Dataset(vars_, coords={"time": ("time", time, {"units": "s"})})
    for k, v in (extra or {}).items():
        ds[k] = v
    ds.attrs.update(_attrs("response", backend, model, settings, engines))
    for key, unit in RUN_ATTRS.items():
        v = settings.get(key)
        if v is not None:
            ds.attrs[key] = str(v) if unit is None else float(v)
    ds.attrs["run_attribute_units"] = ", ".join(f"{k}: {u}" for k, u in RUN_ATTRS.items() if u)
    return set_variable_attrs(ds)


#: The contact quantities of a response with clearance joints, over (time, clearance_joint): the
#: same names, units and meanings on every backend that builds clearance joints.
CONTACT_VARS = {"ex": ("m", "journal centre relative to the bearing centre, x (plane)"),
                "ey": ("m", "journal centre relative to the bearing centre, y (plane)"),
                "delta": ("m", "penetration |e| - radial clearance (negative: free flight)"),
                "fn": ("N", "normal contact force")}


#: The impacts of a response with clearance joints, over (impact): the columns of the impact
#: table every backend records (one row per impact, in this order).
IMPACT_VARS = {"impact_joint": ("1", "index of the clearance joint (along clearance_joint)"),
               "impact_time": ("s", "start of the impact (penetration crossing 0)"),
               "impact_velocity": ("m/s", "approach velocity: penetration rate at the start"),
               "impact_peak_force": ("N", "largest normal force of the impact (over the internal steps)"),
               "impact_end": ("s", "end of the impact (penetration back to 0; the run's end if still on)"),
               "impact_peak_delta": ("m", "largest penetration of the impact")}


def contact_variables(record: Mapping[str, np.ndarray], joints, impacts=None, t_end=None) -> dict:
    """The contact record (``ex``, ``ey``, ``delta``, ``fn``: arrays (time, joint), as a mapping or
    stacked in that order, (4, time, joint)) as response variables ``contact_*`` over (time,
    clearance_joint); ``joints``: the clearance joints' names. With ``impacts`` (rows of the
    :data:`IMPACT_VARS` columns, end NaN for an impact still on) the ``impact_*`` variables over
    (impact): an impact still on at the run's end ``t_end`` ends there, with ``impact_over`` 0
    (no NaN in a result)."""
    names = list(joints)
    if not isinstance(record, Mapping):
        record = dict(zip(CONTACT_VARS, record))
    out = {f"contact_{k}": xr.DataArray(np.asarray(record[k], float), dims=("time", "clearance_joint"),
                                        coords={"clearance_joint": names},
                                        attrs={"units": u, "long_name": ln}) for k, (u, ln) in CONTACT_VARS.items()}
    if impacts is not None:
        impacts = np.array(impacts, float).reshape(-1, len(IMPACT_VARS))
        over = np.isfinite(impacts[:, 4])
        impacts[~over, 4] = t_end
        for i, (k, (u, ln)) in enumerate(IMPACT_VARS.items()):
            col = impacts[:, i].astype(np.int64) if k == "impact_joint" else impacts[:, i]
            out[k] = xr.DataArray(col, dims=("impact",), attrs={"units": u, "long_name": ln})
        out["impact_over"] = xr.DataArray(over.astype(np.int64), dims=("impact",),
                                          attrs={"units": "1", "long_name": "1: the impact ended; 0: still on at the run's end"})
    return out


#: stations per member at which every backend reports its mode shapes (s = 0, 0.1, ..., 1)
SHAPE_STATIONS_PER_MEMBER = 11


def shape_stations(model) -> list[tuple[str, float]]:
    """The common stations (member, s) of the ``ux``/``uy`` mode shapes, member by member."""
    s = np.linspace(0.0, 1.0, SHAPE_STATIONS_PER_MEMBER)
    return [(m.name, float(v)) for m in model.members for v in s]


def _normalised_station_shapes(ux, uy):
    ux, uy = np.array(ux, float), np.array(uy, float)
    for k in range(ux.shape[1]):
        scale = np.sqrt(ux[:, k] ** 2 + uy[:, k] ** 2).max()
        both = np.r_[ux[:, k], uy[:, k]]
        sign = 1.0 if both[np.argmax(np.abs(both))] >= 0 else -1.0
        if scale > 0:
            ux[:, k], uy[:, k] = sign * ux[:, k] / scale, sign * uy[:, k] / scale
    return ux, uy


def modes_dataset(frequencies_hz, *, backend: str, model, pose, settings: Mapping[str, Any],
                  engines=(), damping_ratio=None, shapes=None, station_shapes=None) -> xr.Dataset:
    """A ``modes`` Dataset; ``station_shapes`` = (ux, uy), each (n_stations, n_modes) at
    :func:`shape_stations` (normalised here)."""
    f = np.asarray(frequencies_hz, dtype=float)
    ds = xr.Dataset({"frequency_hz": xr.DataArray(f, dims=("mode",), attrs={"units": "Hz"})},
                    coords={"mode": np.arange(1, f.size + 1)})
    if damping_ratio is not None:
        ds["damping_ratio"] = xr.DataArray(np.asarray(damping_ratio, float), dims=("mode",))
    if shapes is not None:
        ds["shape"] = xr.DataArray(np.asarray(shapes, float), dims=("dof", "mode"))
    if station_shapes is not None:
        st = shape_stations(model)
        ux, uy = _normalised_station_shapes(*station_shapes)
        if ux.shape != (len(st), f.size):
            raise ValueError(f"modes_dataset: station shapes have shape {ux.shape}, expected {(len(st), f.size)}")
        for name, u, axis in (("ux", ux, "x"), ("uy", uy, "y")):
            ds[name] = xr.DataArray(u, dims=("station", "mode"), attrs={
                "units": "1", "long_name": f"mode shape: plane {axis} displacement of the member point, "
                                           f"largest displacement of the mode = 1"})
        ds = ds.assign_coords(station_member=("station", np.array([m for m, _ in st], dtype=object)),
                              station_s=("station", np.array([v for _, v in st])))
    ds.attrs.update(_attrs("modes", backend, model, settings, engines))
    ds.attrs["pose"] = json.dumps(jsonable(pose))
    return set_variable_attrs(ds)


def frames_dataset(time, positions, rigid, *, backend: str, model, settings: Mapping[str, Any],
                   engines=()) -> xr.Dataset:
    """A ``frames`` Dataset: positions (frame × station × 2) of the members' points at
    :func:`shape_stations` at the frame ``time``s, and those of the rigid motion."""
    st = shape_stations(model)
    pos, rig = np.asarray(positions, float), np.asarray(rigid, float)
    ds = xr.Dataset(coords={"time": ("frame", np.asarray(time, float), {"units": "s", "long_name": "time of the frame"}),
                            "station_member": ("station", np.array([m for m, _ in st], dtype=object)),
                            "station_s": ("station", np.array([v for _, v in st]))})
    for name, arr, what in (("x", pos[..., 0], "member point, plane x"), ("y", pos[..., 1], "member point, plane y"),
                            ("rigid_x", rig[..., 0], "member point of the rigid motion, plane x"),
                            ("rigid_y", rig[..., 1], "member point of the rigid motion, plane y")):
        ds[name] = xr.DataArray(arr, dims=("frame", "station"), attrs={"units": "m", "long_name": what})
    ds.attrs.update(_attrs("frames", backend, model, settings, engines))
    return set_variable_attrs(ds)


def settings_of(ds: xr.Dataset) -> dict:
    return json.loads(ds.attrs.get("settings", "{}"))


#: attrs that differ between two runs of the same command (wall-clock times). ``save`` leaves
#: them out, so that a result file is byte-identical for identical inputs; wall times live in
#: the report's summary and the command's output instead.
NONDETERMINISTIC_ATTRS = ("wall_s",)


def check_finite(ds: xr.Dataset, what: str = "result"):
    """Refuse a Dataset holding NaN/inf in any floating variable or coordinate (names the first)."""
    for name, da in list(ds.data_vars.items()) + list(ds.coords.items()):
        if da.dtype.kind not in "fc":
            continue
        vals = np.asarray(da.values)
        bad = ~np.isfinite(vals)
        if bad.any():
            idx = np.unravel_index(int(np.argmax(bad)), vals.shape)
            where = ", ".join(f"{d} = {da[d].values[i]!s}" if d in da.coords else f"{d} index {i}"
                              for d, i in zip(da.dims, idx))
            raise SimulationError(f"{what}: non-finite {name} ({vals[idx]}) at {where or 'its only value'}; "
                                  f"not written")


def without_wall_times(ds: xr.Dataset) -> xr.Dataset:
    """A copy without :data:`NONDETERMINISTIC_ATTRS`, for comparing two runs bit for bit."""
    out = ds.copy()
    for k in NONDETERMINISTIC_ATTRS:
        out.attrs.pop(k, None)
    return out


def cf_basics(ds: xr.Dataset) -> xr.Dataset:
    """A copy with the CF basics: ``Conventions``, ``title``, ``history`` and ``source`` in the
    global attributes, ``units`` and ``long_name`` on every variable and coordinate (from
    :data:`UNITS`/:data:`LONG_NAMES`/:data:`VARIABLE_ATTRS` where the builder did not set them;
    a variable no table knows gets its name as long_name and no invented unit) and no
    ``_FillValue`` (flexchaos never writes missing values). ``history`` is deterministic (no
    clock time), so identical inputs still give identical bytes."""
    out = set_variable_attrs(ds.copy())
    for name, da in list(out.data_vars.items()) + list(out.coords.items()):
        if da.dtype.kind == "f":
            da.encoding["_FillValue"] = None
    a = out.attrs
    kind, backend, model = a.get("kind", "result"), a.get("backend", "?"), a.get("model_name", "?")
    version = package_versions()["flexchaos"]
    a.setdefault("title", f"flexchaos {kind}: model {model} on backend {backend}")
    a.setdefault("source", f"flexchaos {version}, backend {backend}")
    a.setdefault("history", f"written by flexchaos {version} (flexchaos.results.save; settings and versions in "
                            f"the attributes of the same name)")
    a["Conventions"] = CF_CONVENTIONS
    return out


def save(ds: xr.Dataset, path: str | os.PathLike) -> Path:
    """Write ``ds`` to NetCDF atomically: a temporary file in the same folder, then rename.

    Non-finite data is refused (:class:`SimulationError`): no NaN ever reaches a result file.
    The file is encoded in memory first and written with plain OS calls, so a failed write
    (unwritable folder, full disk) is an ``OSError`` here, never an HDF5 error inside h5py (which
    on a full disk raised RuntimeError and then crashed the interpreter at exit); it removes the
    temporary file, leaves any earlier file at ``path`` untouched and raises a
    :class:`FlexchaosError` naming the file. Wall-clock attrs (:data:`NONDETERMINISTIC_ATTRS`)
    are not written: the same inputs give the same bytes. The file follows the CF basics
    (:func:`cf_basics`)."""
    path = Path(path)
    check_finite(ds, str(path))
    data = bytes(cf_basics(without_wall_times(ds)).to_netcdf(engine="h5netcdf"))
    write_bytes_atomic(path, data)
    return path


def _umask() -> int:
    old = os.umask(0o022)
    os.umask(old)
    return old


_UMASK = _umask()


def write_bytes_atomic(path: str | os.PathLike, data: bytes) -> Path:
    """``data`` to ``path`` through a temporary file in the same folder, fsync and rename; an
    OS failure (no folder, permissions, full disk or quota) is a :class:`FlexchaosError` naming
    the file, and leaves neither a partial file nor a changed ``path`` behind."""
    path = Path(path)
    tmp = None
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".part", dir=path.parent)
        os.fchmod(fd, 0o666 & ~_UMASK)          # mkstemp's 0600 would hide results from co-workers
        with os.fdopen(fd, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise FlexchaosError(f"cannot write {path}: {exc.strerror or exc}") from None
    except BaseException:
        if tmp is not None:
            Path(tmp).unlink(missing_ok=True)
        raise
    return path


def load(path: str | os.PathLike) -> xr.Dataset:
    """Read a result file fully into memory; a missing or unreadable file is a clear error."""
    path = Path(path)
    if not path.is_file():
        raise FlexchaosError(f"{path}: no such file")
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            return ds.load()
    except Exception as exc:  # truncated/corrupt files raise a variety of h5py/OS errors
        raise FlexchaosError(f"{path}: not a readable NetCDF result ({type(exc).__name__}: {exc})") from None
