"""Backend registry: names -> lazily imported :class:`~flexchaos.backends.base.Simulator` classes.

Built-in backends are listed in ``_BUILTIN``; third-party packages can add more through the
``flexchaos.backends`` entry-point group (``name = "package.module:Class"``), as xarray does for
its I/O backends. Nothing here imports an engine until a backend is asked for."""

from __future__ import annotations

import importlib
import importlib.util
from importlib import metadata

import inspect
import typing

from ..errors import BackendUnavailable, FlexchaosError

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


def check_names(names) -> list[str]:
    """``names`` (an iterable of backend names, or one comma-separated string) as a list, after
    refusing at once any name that is not registered (:class:`BackendUnavailable` listing the
    registered names): a typo is an error, never a skipped backend. A registered backend whose
    engine is missing passes (the caller skips it with :func:`unavailable_reason`)."""
    if isinstance(names, str):
        names = [n.strip() for n in names.split(",") if n.strip()]
    names = list(names)
    table = _table()
    unknown = [n for n in names if n not in table]
    if unknown:
        raise BackendUnavailable(f"unknown backend{'s' if len(unknown) > 1 else ''} "
                                 f"{', '.join(repr(n) for n in unknown)}; registered backends: {', '.join(table)}")
    if not names:
        raise BackendUnavailable(f"no backend named; registered backends: {', '.join(table)}")
    return names


def _type_name(tp) -> str:
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    if args and len(args) < len(typing.get_args(tp)):
        return f"{_type_name(args[0])} or null"
    return getattr(tp, "__name__", str(tp))


def options(name: str) -> dict[str, tuple]:
    """Backend ``name``'s options: option -> (type, default), read from its class's
    ``__init__`` signature (the keyword arguments after the model, with their annotations). A
    backend whose ``__init__`` takes ``**kwargs`` declares no table (empty)."""
    cls = get(name)
    try:
        hints = typing.get_type_hints(cls.__init__)
    except Exception:           # pragma: no cover - unresolvable annotations: no types
        hints = {}
    params = list(inspect.signature(cls.__init__).parameters.values())[2:]     # self, model
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return {}
    return {p.name: (hints.get(p.name, typing.Any), p.default) for p in params
            if p.kind in (p.KEYWORD_ONLY, p.POSITIONAL_OR_KEYWORD)}


def _convert(value, tp):
    """``value`` as type ``tp`` (int, float, bool, str, or one of them or None); ValueError if not."""
    args = typing.get_args(tp)
    if args and type(None) in args:
        if value is None:
            return None
        return _convert(value, next(a for a in args if a is not type(None)))
    if tp is bool:
        if isinstance(value, bool):
            return value
        if isinstance(value, str) and value.lower() in ("true", "false"):
            return value.lower() == "true"
    elif tp is int:
        if isinstance(value, int) and not isinstance(value, bool):
            return value
        if isinstance(value, float) and value.is_integer():
            return int(value)
    elif tp is float:
        if isinstance(value, (int, float)) and not isinstance(value, bool):
            return float(value)
    elif tp is str:
        if isinstance(value, str):
            return value
    else:
        return value
    raise ValueError


def check_options(name: str, opts: dict) -> dict:
    """``opts`` for backend ``name`` checked against :func:`options`: an unknown option or a
    value of the wrong type is a :class:`FlexchaosError` naming the option, the backend and the
    valid options with their types and defaults; returns the options converted to their types
    (e.g. an int given as 2.0)."""
    table = options(name)
    if not table:
        return dict(opts)

    def valid():
        return "; valid options: " + ", ".join(f"{k} ({_type_name(tp)}, default {d!r})" for k, (tp, d) in table.items())
    out = {}
    for key, value in opts.items():
        if key not in table:
            raise FlexchaosError(f"backend {name!r}: unknown option {key!r}{valid()}")
        tp = table[key][0]
        try:
            out[key] = _convert(value, tp)
        except ValueError:
            raise FlexchaosError(f"backend {name!r}: option {key} must be {_type_name(tp)}, got {value!r}"
                                 f"{valid()}") from None
    return out


def create(name: str, model, **options):
    """Instantiate backend ``name`` on a model (a :class:`RobotModel`, path or bundled name)."""
    from ..models import load_model
    return get(name)(load_model(model), **options)


__all__ = ["available", "check_names", "check_options", "create", "get", "names", "options", "unavailable_reason"]
