"""Reading a SERIES file for the CLI: .csv (header row), .npy (1-D) or .nc (a variable)."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ._util import AnalysisInputError, real_values


def read_series(path, column: str | None = None) -> tuple[np.ndarray, str, np.ndarray | None]:
    """Read one series; returns ``(values, name, time or None)``.

    ``.csv``: header row; the first column, or ``column`` by name. A column named ``time`` or
    ``t`` is returned as time (and is never the default series unless it is the only one).
    ``.npy``: a 1-D array (``column`` not allowed). ``.nc``: variable ``column`` (required
    unless the file has a single data variable). Errors name the file and what is wrong."""
    path = Path(path)
    if not path.is_file():
        raise AnalysisInputError(f"{path}: no such file")
    suffix = path.suffix.lower()
    if suffix == ".csv":
        values, name, time = _read_csv(path, column)
    elif suffix == ".npy":
        if column is not None:
            raise AnalysisInputError(f"{path}: a .npy file holds one series; --column does not apply")
        try:
            arr = np.load(path, allow_pickle=False)
        except Exception as exc:
            raise AnalysisInputError(f"{path}: not a readable .npy file ({exc})") from None
        if arr.ndim != 1:
            raise AnalysisInputError(f"{path}: expected a 1-D array, got shape {arr.shape}")
        values, name, time = real_values(arr, f"{path}"), path.stem, None
    elif suffix in (".nc", ".netcdf", ".h5"):
        values, name, time = _read_nc(path, column)
    else:
        raise AnalysisInputError(f"{path}: unknown file type {suffix!r}; use .csv, .npy or .nc")
    bad = ~np.isfinite(values)
    if bad.any():
        where = np.nonzero(bad)[0]
        row = "" if suffix != ".csv" else f" (data row {where[0] + 1})"
        raise AnalysisInputError(f"{path}: column {name!r} has {where.size} NaN/non-finite value(s), "
                                 f"the first at index {where[0]}{row}")
    return values, name, time


def _read_csv(path: Path, column):
    with open(path, newline="") as fh:
        header = fh.readline()
    names = [h.strip().strip('"') for h in header.strip().split(",")]
    if not names or names == [""]:
        raise AnalysisInputError(f"{path}: empty file (a header row is needed)")
    try:
        float(names[0])
        raise AnalysisInputError(f"{path}: the first row looks like data; a header row with column names is needed")
    except ValueError:
        pass
    time_col = next((n for n in names if n.lower() in ("time", "t")), None)
    if column is None:
        data_cols = [n for n in names if n != time_col]
        column = data_cols[0] if data_cols else names[0]
    if column not in names:
        raise AnalysisInputError(f"{path}: no column {column!r}; available: {', '.join(names)}")
    try:
        data = np.genfromtxt(path, delimiter=",", skip_header=1, dtype=float, ndmin=2)
    except ValueError as exc:
        raise AnalysisInputError(f"{path}: cannot parse as numbers ({exc})") from None
    if data.size == 0:
        raise AnalysisInputError(f"{path}: no data rows")
    if data.shape[1] != len(names):
        raise AnalysisInputError(f"{path}: {data.shape[1]} columns of data but {len(names)} names in the header")
    values = data[:, names.index(column)]
    time = data[:, names.index(time_col)] if time_col and time_col != column else None
    return values, column, time


def _read_nc(path: Path, column):
    import xarray as xr
    try:
        with xr.open_dataset(path, engine="h5netcdf") as ds:
            ds = ds.load()
    except Exception as exc:
        raise AnalysisInputError(f"{path}: not a readable NetCDF file ({type(exc).__name__}: {exc})") from None
    names = [str(v) for v in ds.data_vars]
    if column is None:
        if len(names) != 1:
            raise AnalysisInputError(f"{path}: several variables; choose one with --column: {', '.join(names)}")
        column = names[0]
    if column not in ds.data_vars:
        raise AnalysisInputError(f"{path}: no variable {column!r}; available: {', '.join(names)}")
    da = ds[column]
    if da.ndim != 1:
        raise AnalysisInputError(f"{path}: variable {column!r} has dims {da.dims}; a 1-D series is needed")
    time = _seconds(ds["time"].values) if "time" in ds.coords and da.dims == ("time",) else None
    return real_values(da.values, f"{path}: variable {column!r}"), column, time


def _seconds(t) -> np.ndarray:
    """Time values in seconds. A CF time coordinate ("seconds since ...") is decoded by xarray to
    datetimes (or durations), whose float value is in nanoseconds: it is taken as seconds from the
    first sample instead."""
    t = np.asarray(t)
    if t.dtype.kind in "mM":
        return (t - t[0]) / np.timedelta64(1, "s") if t.size else np.zeros(0)
    return np.asarray(t, float)
