"""A model's references (``references:`` in the model file: a measured or published number with its
source and tolerance) as checks per backend. A model without references gets the cross-backend
checks only, and the page says so."""

from __future__ import annotations

import math

from ..tolerances import Tolerance, check


def quantity_name(ref) -> str:
    """How a check names the reference's quantity (the paper's f1: "f1 at the test pose")."""
    if ref.quantity == "frequency_hz":
        return f"f{ref.mode} at the test pose"
    if ref.quantity == "damping_ratio":
        return f"damping ratio of mode {ref.mode} at the test pose"
    if ref.quantity == "rms":
        return f"RMS of the output point's {ref.channel} after the transient"
    return "largest Lyapunov exponent"


def tolerance_for(ref, backend: str) -> Tolerance:
    t = ref.backends.get(backend, ref.tolerance)
    return Tolerance(rel=t.rel, abs=t.abs, reason=t.reason)


def value_for(ref, *, modes=None, backend_summary=None):
    """The backend's value of the reference's quantity, or None where it was not computed."""
    if ref.quantity in ("frequency_hz", "damping_ratio"):
        if modes is None or modes.sizes.get("mode", 0) < ref.mode:
            return None
        var = "frequency_hz" if ref.quantity == "frequency_hz" else "damping_ratio"
        return float(modes[var].values[ref.mode - 1])
    B = backend_summary or {}
    if ref.quantity == "rms":
        v = (B.get("response") or {}).get("rms_after_transient", {}).get(ref.channel)
        return None if v is None else float(v)
    fl = (B.get("floquet") or {}).get("largest_exponent")
    v = fl if fl is not None else B.get("mle_model")
    return None if v is None or not math.isfinite(v) else float(v)


def reference_checks(model, backend: str, *, modes=None, backend_summary=None, kinds=None) -> list[dict]:
    """One check per reference of the ``kinds`` given (all by default) that the backend has a value
    for; each named "<quantity> vs <label>", with the reference's source in the row."""
    rows = []
    for ref in model.references:
        if kinds is not None and ref.quantity not in kinds:
            continue
        v = value_for(ref, modes=modes, backend_summary=backend_summary)
        if v is None:
            continue
        rows.append(check(f"{quantity_name(ref)} vs {ref.label}", backend, v, ref.value, tolerance_for(ref, backend)))
    return rows
