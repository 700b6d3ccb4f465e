"""Backend registry: names -> lazily imported :class:`~flexchaos.backends.base.Simulator` classes.

Built-in backends are listed in ``_BUILTIN``; third-party packages can add more through the
``flexchaos.backends`` entry-point group (``name = "package.module:Class"``), as xarray does for
its I/O backends. Nothing here imports an engine until a backend is asked for."""

from __future__ import annotations

import importlib
import importlib.util
from importlib import metadata

from ..errors import BackendUnavailable

# name -> (module, class, engine module or None, pip extra or None)
_BUILTIN = {
    "fe": ("flexchaos.backends.fe", "FESimulator", None, None),
    "exudyn": ("flexchaos.backends.exudyn", "ExudynSimulator", "exudyn", "exudyn"),
    "mujoco": ("flexchaos.backends.mujoco", "MujocoSimulator", "mujoco", "mujoco"),
}


def _entry_points() -> dict:
    out = {}
    try:
        for ep in metadata.entry_points(group="flexchaos.backends"):
            mod, _, cls = ep.value.partition(":")
            out.setdefault(ep.name, (mod, cls, None, None))
    except Exception:  # pragma: no cover - broken third-party metadata must not break us
        pass
    return out


def _table() -> dict:
    return {**_entry_points(), **_BUILTIN}


def names() -> list[str]:
    """All registered backend names (installed or not)."""
    return list(_table())


def unavailable_reason(name: str) -> str | None:
    """``None`` if the backend can be used, else why not (and what to install)."""
    table = _table()
    if name not in table:
        return f"unknown backend {name!r}; registered backends: {', '.join(table)}"
    module, _, engine, extra = table[name]
    if engine is not None and importlib.util.find_spec(engine) is None:
        return (f"backend {name!r} needs the {engine} engine, which is not installed: "
                f"pip install 'flexchaos[{extra}]'")
    try:
        if importlib.util.find_spec(module) is None:
            return f"backend {name!r} is not implemented in this version of flexchaos"
    except ModuleNotFoundError:
        return f"backend {name!r} is not implemented in this version of flexchaos"
    return None


def available() -> list[str]:
    return [n for n in names() if unavailable_reason(n) is None]


def get(name: str):
    """The simulator class registered as ``name``; a clear error if unknown or not installed."""
    why = unavailable_reason(name)
    if why is not None:
        raise BackendUnavailable(why)
    module, cls, _, _ = _table()[name]
    return getattr(importlib.import_module(module), cls)


def create(name: str, model, **options):
    """Instantiate backend ``name`` on a model (a :class:`RobotModel`, path or bundled name)."""
    from ..models import load_model
    return get(name)(load_model(model), **options)


__all__ = ["available", "create", "get", "names", "unavailable_reason"]
