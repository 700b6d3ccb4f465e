"""Small shared helpers: input coercion (numpy / xarray) and the analysis error type."""

from __future__ import annotations

from typing import Sequence

import numpy as np

from .._json import jsonable  # noqa: F401  (re-exported: the one converter)

from flexchaos.errors import InputError


class AnalysisInputError(InputError, ValueError):
    """Bad data or parameters for an estimator (too short, NaN, wrong channel).

    It is both a :class:`flexchaos.errors.InputError` (so the CLI prints it cleanly and exits
    with status 2) and a :class:`ValueError` (what library users expect)."""


#: the largest magnitude and the smallest nonzero range the estimators take: their sums of squares
#: overflow above, and underflow to a "constant" series below (1e300 squared is inf, 1e-300 is 0)
MAX_MAGNITUDE, MIN_RANGE = 1e150, 1e-150


def real_values(values, what: str = "the series") -> np.ndarray:
    """``values`` as a float array, refusing what is not real numbers (complex, text, dates,
    objects) instead of dropping an imaginary part or raising numpy's own error."""
    arr = np.asarray(values)
    if arr.dtype.kind not in "biuf":
        kind = "complex numbers" if arr.dtype.kind == "c" else f"values of type {arr.dtype}"
        raise AnalysisInputError(f"{what} holds {kind}; a real-valued series is needed")
    return np.asarray(arr, dtype=float)


def as_array(data, channels: str | Sequence[str] | None = None) -> np.ndarray:
    """Return ``data`` as a float array: 1-D (one channel) or 2-D ``(N, channels)``.

    ``data`` may be a numpy array (1-D, or 2-D with time along axis 0), an
    :class:`xarray.DataArray` or an :class:`xarray.Dataset`; for a Dataset, ``channels`` names
    the variable (a string gives 1-D, a list gives 2-D)."""
    if _is_dataset(data):
        if channels is None:
            raise AnalysisInputError("a Dataset needs channels= (e.g. 'x' or ['x', 'y', 'rz'])")
        names = [channels] if isinstance(channels, str) else list(channels)
        missing = [c for c in names if c not in data.variables]
        if missing:
            raise AnalysisInputError(
                f"channel(s) {missing} not in the Dataset; available: {sorted(map(str, data.data_vars))}")
        cols = [real_values(data[c].values, f"channel {c!r}") for c in names]
        arr = cols[0] if isinstance(channels, str) else np.column_stack(cols)
    else:
        arr = real_values(getattr(data, "values", data))
    if arr.ndim not in (1, 2):
        raise AnalysisInputError(f"expected a 1-D series or a 2-D (N, channels) array, got shape {arr.shape}")
    bad = ~np.isfinite(arr)
    if bad.any():
        idx = int(np.argmax(bad.reshape(arr.shape[0], -1).any(axis=1)))
        raise AnalysisInputError(f"series contains {int(bad.sum())} non-finite value(s); the first at index {idx}")
    if arr.size:
        top = float(np.max(np.abs(arr)))
        span = np.ptp(arr.reshape(arr.shape[0], -1), axis=0)
        if top > MAX_MAGNITUDE or np.any((span > 0) & (span < MIN_RANGE)):
            what = f"reach {top:.3g}" if top > MAX_MAGNITUDE else f"span only {span[span > 0].min():.3g}"
            raise AnalysisInputError(
                f"the series' values {what}, outside what the estimators handle (magnitudes up to "
                f"{MAX_MAGNITUDE:g}, ranges from {MIN_RANGE:g}: their squares overflow or underflow); rescale "
                "the series (the exponents and the 0-1 test do not depend on its scale)")
    return arr


def time_step_of(data, dt: float | None) -> float | None:
    """``dt`` if given, else the (uniform) step of a Dataset/DataArray ``time`` coordinate."""
    if dt is not None:
        dt = float(dt)
        if not dt > 0:
            raise AnalysisInputError(f"dt must be positive, got {dt}")
        return dt
    t = getattr(data, "coords", {}).get("time") if hasattr(data, "coords") else None
    if t is None:
        return None
    return uniform_step(t.values, "the time coordinate is")


def uniform_step(t, what: str = "the time values are") -> float | None:
    """The step of uniformly spaced, increasing times (None for fewer than two); an
    :class:`AnalysisInputError` starting with ``what`` otherwise."""
    t = np.asarray(t, dtype=float)
    if t.size < 2:
        return None
    steps = np.diff(t)
    if not steps.mean() > 0 or np.ptp(steps) > 1e-6 * abs(steps.mean()):
        raise AnalysisInputError(f"{what} not uniformly spaced (steps {steps.min():.6g} to {steps.max():.6g}); "
                                 "resample the series or give dt")
    return float(steps.mean())


def _is_dataset(obj) -> bool:
    return type(obj).__name__ == "Dataset" and hasattr(obj, "data_vars")
