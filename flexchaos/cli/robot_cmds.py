"""Subcommands that show a model: ``draw`` (the linkage as a picture) and ``export`` (the model
as the engines' own files)."""

from __future__ import annotations

import sys

from ..errors import FlexchaosError
from .model_cmds import add_model_arg

FORMATS = ("png", "svg", "pdf")


def cmd_draw(args):
    from pathlib import Path
    from ..validation.drawing import linkage_figure, save_figure
    from . import check_out_file
    fmt = Path(args.out).suffix.lstrip(".").lower()
    if fmt not in FORMATS:
        raise FlexchaosError(f"--out {args.out}: the file name must end in {', '.join('.' + f for f in FORMATS)}")
    check_out_file(args.out)
    model = _at_pose(args.model, args.pose)
    fig = linkage_figure(model)
    path, problems = save_figure(fig, args.out), fig.problems
    at = "" if args.pose in (None, "test") else f" at --pose {args.pose}"
    print(f"{args.model}: linkage drawn{at} to {path}")
    for p in problems:                      # the picture is still written: it helps to find the problem
        print(f"flexchaos: warning: {args.model}: {p}", file=sys.stderr)
    return 0


def _at_pose(name, pose_text):
    """The model ``name`` with its test pose replaced by ``--pose`` (validated like the model's
    poses; the drawing's "test pose" panel then shows it)."""
    from ..models import load_model
    from ..models.loader import validate_model
    from .model_cmds import check_pose, parse_pose
    model = load_model(name)
    pose = check_pose(model, parse_pose(pose_text))
    if pose is None:
        return model
    data = model.model_dump(mode="json", exclude_none=True)
    data.setdefault("test_pose", {})["pose"] = {"theta" if isinstance(pose, list) else "motors_deg": pose}
    return validate_model(data, source=f"{name} at --pose {pose_text}")


def export_backend(args) -> str:
    """The backend of ``flexchaos export``: ``--backend``, or the one whose export the file
    extension names (.xml -> mujoco, .py -> exudyn); an error (exit 2) when neither says."""
    from pathlib import Path
    from ..backends.export import EXPORTERS, suffix
    if args.backend is not None:
        from ..backends import check_names
        check_names([args.backend])
        return args.backend
    ext = Path(args.out).suffix.lower()
    by_suffix = {v[2]: k for k, v in EXPORTERS.items()}
    if ext not in by_suffix:
        raise FlexchaosError(f"--out {args.out}: {f'the extension {ext!r}' if ext else 'a file name without extension'} names no backend and --backend is not "
                             f"given; engine-native exports: {', '.join(f'{v[2]} -> {k}' for k, v in EXPORTERS.items())}")
    suffix(by_suffix[ext])
    return by_suffix[ext]


def cmd_export(args):
    from pathlib import Path
    from ..backends.export import export_text, suffix
    from ..results import write_bytes_atomic
    from . import check_out_file
    from .model_cmds import check_pose, make_simulator, parse_pose
    args.backend = export_backend(args)
    want = suffix(args.backend)
    if Path(args.out).suffix.lower() != want:
        raise FlexchaosError(f"--out {args.out}: an export for {args.backend} is a {want} file")
    check_out_file(args.out)
    sim = make_simulator(args)
    text = export_text(sim, check_pose(sim.model, parse_pose(args.pose)))
    path = write_bytes_atomic(args.out, text.encode("utf-8"))
    print(f"{sim.model.name} on {sim.name}: exported to {path}")
    return 0


def register(sub):
    from .model_cmds import add_backend_arg, add_pose_arg
    p = sub.add_parser("draw", help="draw a model's linkage (test pose, trajectory start, DH frames, tool path)")
    add_model_arg(p)
    add_pose_arg(p)
    p.add_argument("--out", required=True, help="picture file (.png, .svg or .pdf); its folder must exist")
    p.set_defaults(func=cmd_draw)

    p = sub.add_parser("export", help="the model as the engine's own file: MJCF (mujoco) or a Python script (exudyn)")
    add_model_arg(p)
    add_backend_arg(p, default=None, help="mujoco | exudyn (default: the one the --out extension names: "
                                          ".xml -> mujoco, .py -> exudyn)")
    add_pose_arg(p)
    p.add_argument("--out", required=True, help="robot.xml (mujoco) or robot.py (exudyn); its folder must exist")
    p.set_defaults(func=cmd_export)
