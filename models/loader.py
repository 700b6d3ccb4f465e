"""Loading, validating and hashing model files, with errors that name file, field and value."""

from __future__ import annotations

from pathlib import Path

import yaml
from pydantic import ValidationError

from ..errors import ModelError
from .schema import RobotModel, _LocatedError, model_hash  # noqa: F401  (model_hash: part of the loader's API)

BUNDLED_DIR = Path(__file__).resolve().parent
DEFAULT_MODEL = "controllable_robot"


def bundled_models() -> list[str]:
    return sorted(p.stem for p in BUNDLED_DIR.glob("*.yaml") if not p.stem.startswith("run_"))


def resolve(path_or_name) -> Path:
    """A bundled model name (``controllable_robot``) or a file path -> the file's path."""
    p = Path(path_or_name)
    if p.suffix in (".yaml", ".yml", ".json") or p.exists() or "/" in str(path_or_name):
        return p
    cand = BUNDLED_DIR / f"{path_or_name}.yaml"
    if cand.is_file():
        return cand
    raise ModelError([("", f"no model file or bundled model named {str(path_or_name)!r} "
                           f"(bundled: {', '.join(bundled_models())})")])


def load_model(path_or_name=DEFAULT_MODEL) -> RobotModel:
    """Load and validate a model: a :class:`RobotModel`, a bundled name or a YAML/JSON path."""
    if isinstance(path_or_name, RobotModel):
        return path_or_name
    path = resolve(path_or_name)
    if not path.is_file():
        raise ModelError([("", "no such file")], source=str(path))
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ModelError([("", f"cannot read: {exc}")], source=str(path)) from None
    return parse_model(text, source=str(path))


def parse_model(text: str, source: str = "<string>") -> RobotModel:
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark is not None else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ModelError([("", f"YAML syntax error at {where}{problem}")], source=source) from None
    if not isinstance(data, dict):
        raise ModelError([("", f"the file must hold a mapping of model fields, got {type(data).__name__}")], source=source)
    return validate_model(data, source)


def validate_model(data: dict, source: str = "<data>") -> RobotModel:
    try:
        return RobotModel.model_validate(data)
    except ValidationError as exc:
        raise ModelError(_problems(exc), source=source) from None


def _fmt_loc(loc) -> str:
    out = ""
    for part in loc:
        if isinstance(part, int):
            out += f"[{part}]"
        else:
            out += ("." if out else "") + str(part)
    return out


_TAGS = {"circle", "motor"}


def _num(x):
    return f"{x:g}" if isinstance(x, (int, float)) else str(x)


def _problems(exc: ValidationError) -> list[tuple[str, str]]:
    probs = []
    for err in exc.errors(include_url=False):
        loc = list(err["loc"])
        # drop discriminated-union tags ('trajectory', 'circle', 'radius' -> 'trajectory.radius')
        loc = [p for i, p in enumerate(loc) if not (i > 0 and loc[i - 1] == "trajectory" and p in _TAGS)]
        ctx = err.get("ctx") or {}
        inner = ctx.get("error")
        if isinstance(inner, _LocatedError):
            probs.append((_fmt_loc(loc + list(inner.loc)), str(inner)))
            continue
        typ, inp = err["type"], err.get("input")
        if typ == "extra_forbidden":
            probs.append((_fmt_loc(loc[:-1]), f"unknown key {loc[-1]!r}"))
            continue
        msg = {
            "missing": "required field missing",
            "greater_than": f"must be > {_num(ctx.get('gt'))}, got {inp!r}",
            "greater_than_equal": f"must be >= {_num(ctx.get('ge'))}, got {inp!r}",
            "less_than": f"must be < {_num(ctx.get('lt'))}, got {inp!r}",
            "less_than_equal": f"must be <= {_num(ctx.get('le'))}, got {inp!r}",
            "finite_number": f"must be a finite number, got {inp!r}",
            "float_parsing": f"must be a number, got {inp!r}",
            "float_type": f"must be a number, got {inp!r}",
            "int_parsing": f"must be an integer, got {inp!r}",
            "int_type": f"must be an integer, got {inp!r}",
            "int_from_float": f"must be an integer, got {inp!r}",
            "string_type": f"must be a string, got {inp!r}",
            "bool_type": f"must be true or false, got {inp!r}",
            "list_type": f"must be a list, got {inp!r}",
            "dict_type": f"must be a mapping, got {inp!r}",
            "model_type": f"must be a mapping of fields, got {inp!r}",
            "model_attributes_type": f"must be a mapping of fields, got {inp!r}",
            "tuple_type": f"must be a list, got {inp!r}",
            "too_short": f"must have at least {ctx.get('min_length')} item{'s' if ctx.get('min_length') != 1 else ''}, "
                         f"got {ctx.get('actual_length')}",
            "too_long": f"must have at most {ctx.get('max_length')} items, got {ctx.get('actual_length')}",
            "literal_error": f"must be one of {ctx.get('expected')}, got {inp!r}",
            "string_pattern_mismatch": f"must be a name (letters, digits, _), got {inp!r}",
            "string_too_short": "must not be empty",
            "union_tag_invalid": f"unknown type {ctx.get('tag')!r} (expected {ctx.get('expected_tags')})",
            "union_tag_not_found": "needs a 'type' field",
        }.get(typ)
        if msg is None:
            text = err["msg"]
            if text.startswith("Value error, "):
                text = text[len("Value error, "):]
            msg = text if typ == "value_error" else f"{text}, got {inp!r}"
        probs.append((_fmt_loc(loc), msg))
    return probs


def json_schema() -> dict:
    """JSON Schema of the model format, for editors (``flexchaos schema``)."""
    schema = RobotModel.model_json_schema()
    schema["$schema"] = "https://json-schema.org/draft/2020-12/schema"
    schema["title"] = "flexchaos robot model"
    return schema
