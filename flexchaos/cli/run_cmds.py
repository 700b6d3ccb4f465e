"""``flexchaos run CONFIG.yaml``: a task described in a run config; ``--backend`` overrides it.

A config names ``model``, ``backend``, ``task`` (modes | simulate | chaos | report) and the task's
``settings``; see ``models/run_example.yaml``."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Literal, Optional

from functools import lru_cache

from ..errors import FlexchaosError, ModelError


@lru_cache(maxsize=1)
def _run_config_class():
    """The config's pydantic model, built on first use (pydantic is not imported by the other
    subcommands)."""
    from pydantic import BaseModel, ConfigDict

    class RunConfig(BaseModel):
        model_config = ConfigDict(extra="forbid", frozen=True)
        model: str = "controllable_robot"
        backend: str = "fe"
        backends: Optional[list[str]] = None
        task: Literal["modes", "simulate", "chaos", "report"]
        settings: dict = {}
        options: dict = {}
        out: Optional[str] = None
    return RunConfig


def load_run_config(path):
    import yaml
    from pydantic import ValidationError

    from ..models.loader import _problems
    RunConfig = _run_config_class()
    p = Path(path)
    if not p.is_file():
        raise FlexchaosError(f"{p}: no such file")
    try:
        data = yaml.safe_load(p.read_text())
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        raise FlexchaosError(f"{p}: YAML syntax error at {where}{getattr(exc, 'problem', exc)}") from None
    try:
        cfg = RunConfig.model_validate(data or {})
    except ValidationError as exc:
        raise ModelError(_problems(exc), source=str(p)) from None
    # a model path is relative to the config file
    if (p.parent / cfg.model).is_file():
        cfg = cfg.model_copy(update={"model": str(p.parent / cfg.model)})
    return cfg


def cmd_run(args):
    from ..backends import check_names, check_options, create
    from . import check_out_dir, check_out_file
    cfg = load_run_config(args.config)
    backend = args.backend or cfg.backend
    s = dict(cfg.settings)
    if cfg.task == "report":
        from ..validation.report import run_report
        backends = check_names([backend] if args.backend else (cfg.backends or [backend]))
        out = check_out_dir(cfg.out or "out/report", f"{args.config}: out", default="out/report")
        run_report(cfg.model, backends=backends, out=out, **s)
        return 0
    check_names([backend])
    out = None
    if cfg.task == "simulate":
        out = check_out_file(cfg.out or f"{backend}_run.nc", f"{args.config}: out")
    sim = create(backend, cfg.model, **check_options(backend, cfg.options))
    if cfg.task == "modes":
        ds = sim.modes(s.get("pose"), n=int(s.get("n", 6)))
        print(json.dumps({"backend": backend, "pose": json.loads(ds.attrs["pose"]),
                          "frequencies_hz": [float(v) for v in ds.frequency_hz.values]}))
        return 0
    ds = sim.simulate(radius=s.get("radius"), omega=s.get("omega"), t_end=s.get("t_end"), dt=s.get("dt"),
                      method=s.get("method"), progress=True)
    if cfg.task == "simulate":
        from ..results import save
        save(ds, out)
        print(f"{backend}: {ds.sizes['time']} samples -> {out}")
        return 0
    from ..analysis.indicators import brief, rosenstein_sets, zero_one_channels
    d = ds.sel(time=slice(float(s.get("t_transient", 0.0)), None))
    res = {"backend": backend, **{key: brief(r) for key, r in rosenstein_sets(d)[0].items()}}
    z = zero_one_channels(d)
    res["zero_one_K"] = {c: r.K for c, r in z.items()}            # null when there is no verdict
    res["zero_one_verdict"] = {c: r.verdict for c, r in z.items()}
    from ..results import jsonable
    print(json.dumps(jsonable(res)))
    return 0


def register(sub):
    p = sub.add_parser("run", help="run the task described in a run config (YAML)")
    p.add_argument("config", metavar="CONFIG", help="run config file, e.g. models/run_example.yaml")
    p.add_argument("--backend", help="override the config's backend")
    p.set_defaults(func=cmd_run)
