"""Subcommands on models and single backends: modes, simulate, validate-model, calibrate, schema."""

from __future__ import annotations

import json
import sys
import time

from ..errors import FlexchaosError

MODEL_HELP = "model file or bundled name"


def add_model_arg(p):
    p.add_argument("model", nargs="?", default="controllable_robot", metavar="MODEL",
                   help=MODEL_HELP + " (default: controllable_robot)")


def add_backend_arg(p, default="fe", help=None):
    p.add_argument("--backend", default=default, help=help or f"fe | exudyn | mujoco (default: {default})")
    p.add_argument("--option", action="append", default=[], metavar="KEY=VALUE",
                   help="backend option, e.g. refine=2 (repeatable; an unknown option or a value of the wrong "
                        "type lists the backend's options with their types)")


def add_pose_arg(p):
    p.add_argument("--pose", default="test", help="'test' (default), JSON joint angles [rad] or JSON motor angles [deg]")


def parse_options(items) -> dict:
    out = {}
    for item in items:
        key, sep, val = item.partition("=")
        if not sep or not key:
            raise FlexchaosError(f"--option must be KEY=VALUE, got {item!r}")
        try:
            out[key] = json.loads(val)
        except json.JSONDecodeError:
            out[key] = val
    return out


def make_simulator(args):
    from ..backends import check_names, check_options, create
    check_names([args.backend])
    opts = check_options(args.backend, parse_options(args.option))
    return create(args.backend, args.model, **opts)


def parse_pose(text):
    if text in (None, "test"):
        return None
    try:
        val = json.loads(text)
    except json.JSONDecodeError:
        raise FlexchaosError(f"--pose must be 'test', a JSON list of joint angles [rad] or a JSON object "
                             f"of motor angles [deg], got {text!r}") from None
    return val


def check_pose(model, pose):
    """A --pose for ``model`` validated like the model file's poses (``ModelError`` at ``--pose``)."""
    if pose is None:
        return None
    from pydantic import ValidationError
    from ..errors import ModelError
    from ..models.loader import _problems
    from ..models.schema import Pose, _LocatedError
    if not isinstance(pose, (list, dict)):
        raise FlexchaosError(f"--pose must be 'test', a JSON list of joint angles [rad] or a JSON object of motor "
                             f"angles [deg], got {pose!r}")
    key = "theta" if isinstance(pose, list) else "motors_deg"

    def where(path):
        return "--pose" + path[len(key):] if path.startswith(key) else f"--pose {path}".rstrip()
    try:
        p = Pose(**{key: pose})
        model._check_pose(p, [])
    except ValidationError as exc:
        raise ModelError([(where(path), msg) for path, msg in _problems(exc)]) from None
    except _LocatedError as exc:
        raise ModelError([(where(".".join(map(str, exc.loc))), str(exc))]) from None
    return pose


def cmd_modes(args):
    if args.n < 1:
        raise FlexchaosError(f"--n must be at least 1, got {args.n}")
    sim = make_simulator(args)
    ds = sim.modes(check_pose(sim.model, parse_pose(args.pose)), n=args.n)
    f = [float(v) for v in ds.frequency_hz.values]
    if args.json:
        print(json.dumps({"backend": sim.name, "model": sim.model.name, "pose": json.loads(ds.attrs["pose"]),
                          "frequencies_hz": f}))
    else:
        print(f"{sim.model.name} on {sim.name}, pose {args.pose}:")
        for i, v in enumerate(f, 1):
            z = float(ds.damping_ratio.values[i - 1]) if "damping_ratio" in ds else float("nan")
            print(f"  mode {i}: {v:10.4f} Hz   damping ratio {z:.4f}")
    return 0


def cmd_simulate(args):
    from ..results import save
    from . import check_out_file
    check_out_file(args.out)
    sim = make_simulator(args)
    t0 = time.perf_counter()
    ds = sim.simulate(radius=args.radius, omega=args.omega, t_end=args.t_end, dt=args.dt,
                      method=args.method, progress=not args.quiet)
    wall = time.perf_counter() - t0
    ds.attrs["wall_s"] = wall
    save(ds, args.out)
    if not args.quiet:
        rms = {v: float((ds[v] ** 2).mean() ** 0.5) for v in ("x", "y", "rz")}
        print(f"{sim.name}: {ds.sizes['time']} samples, {wall:.2f} s wall; RMS x = {rms['x']:.4g} m, "
              f"y = {rms['y']:.4g} m, rz = {rms['rz']:.4g} rad -> {args.out}")
    return 0


def cmd_validate(args):
    from ..models import load_model
    from ..models.linkage import Linkage
    from ..models.motion import pose_motion
    from ..errors import KinematicsError, ModelError
    m = load_model(args.model)
    try:
        lk = Linkage(m)
        pose_motion(m, None, lk)     # the test pose must assemble
    except ModelError as exc:        # raised without the file: name it
        raise ModelError(exc.problems, source=exc.source or args.model) from None
    except KinematicsError as exc:
        raise KinematicsError(f"{args.model}: test_pose: {exc}") from None
    check_trajectory(m, lk, source=args.model)
    n_el = sum(x.elements for x in m.members)
    print(f"{args.model}: valid model {m.name!r} (hash {m.hash}): {len(m.members)} members, {n_el} elements "
          f"(hint), {len(m.linkage.joints)} joints, {lk.n_bodies} bodies, motors {', '.join(lk.motor_names)}"
          + "".join(f", clearance {j.name} {j.clearance.radial:g} m" for j in m.clearance_joints()))
    return 0


def check_trajectory(model, linkage=None, source=None, samples: int = 64):
    """The model's own trajectory must be followable: plan the rigid motion (IK, joint ranges,
    Jacobian conditioning, linkage assembly) on a coarse grid over one revolution of a circle (or
    the whole profile of a motor, finely enough that no sample jumps by more than 0.05 rad).
    A :class:`KinematicsError` names the trajectory, the time and the joint or limit."""
    import math
    import numpy as np
    from ..errors import KinematicsError
    from ..models.motion import plan_motion
    from ..models.schema import CircleTrajectory
    traj = model.trajectory
    if traj is None:
        return
    if isinstance(traj, CircleTrajectory):
        t = np.linspace(0.0, min(traj.t_end, 2 * math.pi / traj.omega), samples)
    else:
        n = int(min(20000, max(samples, math.ceil(traj.t_end * abs(traj.omega) / 0.05) + 1)))
        t = np.linspace(0.0, traj.t_end, n)
    try:
        plan_motion(model, t, linkage=linkage, exact=True)
    except KinematicsError as exc:
        head = f"{source}: " if source else ""
        raise KinematicsError(f"{head}trajectory ({traj.type}) cannot be followed: {exc}") from None


def cmd_calibrate(args):
    from ..validation.calibration import calibrate, write_calibration
    cal = calibrate(args.model, target_hz=args.target, backend=args.backend, parameter=args.parameter)
    print(f"{cal.parameter} = {cal.value:.10g} gives f1 = {cal.result_hz:.6f} Hz at the test pose "
          f"on {cal.backend} (target {cal.target_hz} Hz, {cal.evaluations} evaluations)")
    if args.write:
        path = write_calibration(args.model, cal)
        print(f"written to {path}")
    return 0


def cmd_schema(args):
    from ..models import json_schema
    text = json.dumps(json_schema(), indent=2)
    if args.out:
        from ..results import write_bytes_atomic
        from . import check_out_file
        write_bytes_atomic(check_out_file(args.out), (text + "\n").encode())
    else:
        sys.stdout.write(text + "\n")
    return 0


def register(sub):
    p = sub.add_parser("modes", help="natural frequencies at a frozen pose (motors locked)")
    add_model_arg(p)
    add_backend_arg(p)
    add_pose_arg(p)
    p.add_argument("--n", type=int, default=6, help="number of modes (default 6)")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.set_defaults(func=cmd_modes)

    p = sub.add_parser("simulate", help="wrist elastic response along the trajectory -> NetCDF")
    add_model_arg(p)
    add_backend_arg(p)
    p.add_argument("--radius", type=float, help="circle radius R [m] (default: the model's)")
    p.add_argument("--omega", type=float, help="trajectory angular velocity [rad/s] (default: the model's)")
    p.add_argument("--t-end", type=float, help="simulated time [s] (default: the model's)")
    p.add_argument("--dt", type=float, help="time step [s] (default: the model's, 0.01 for the paper)")
    p.add_argument("--method", help="integrator (fe: newmark | rk4)")
    p.add_argument("--out", required=True, help="output NetCDF file (its folder must exist)")
    p.add_argument("--quiet", action="store_true", help="no progress or summary output")
    p.set_defaults(func=cmd_simulate)

    p = sub.add_parser("validate-model", help="check a model file (exit 0 with a summary, or 2 with the problem)")
    p.add_argument("model", metavar="MODEL", help=MODEL_HELP + " (required)")
    p.set_defaults(func=cmd_validate)

    p = sub.add_parser("calibrate", help="re-fit the section stiffness factor to the test-pose frequency")
    add_model_arg(p)
    p.add_argument("--backend", default="fe", help="backend whose f1 is fitted: fe | exudyn | mujoco (default: fe)")
    p.add_argument("--target", type=float, help="target f1 [Hz] (default: test_pose.computed_hz)")
    p.add_argument("--parameter", default="stiffness_factor", choices=("stiffness_factor", "torsional_stiffness"),
                   help="what to fit: the section stiffness factor (default) or one torsional stiffness for every "
                        "joint that has a torsional_stiffness")
    p.add_argument("--write", action="store_true", help="write the fitted factor into the model file (stiffness_factor only)")
    p.set_defaults(func=cmd_calibrate)

    p = sub.add_parser("schema", help="print the JSON Schema of the model format (for editors)")
    p.add_argument("--out", help="write to this file instead of stdout (its folder must exist)")
    p.set_defaults(func=cmd_schema)
