"""Pictures of the robot: the linkage a model describes, its mode shapes, its motion.

Everything here draws what the lower layers compute: the linkage poses, DH frames and
trajectory from :mod:`flexchaos.models`, and the mode shapes and station displacements that
backends return in their result Datasets (:mod:`flexchaos.results`). It imports no engine, so
``flexchaos draw`` works on any model file before any backend has run; the report uses the same
functions for ``figures/linkage.png``, ``figures/modes.png`` and the animation.

Conventions: plane coordinates (x, y) of the mechanism are drawn to scale (equal axes, metres)
and labelled with the global axes they are (``X``/``Z`` for ``plane: xz``)."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np

from ..models.kinematics import PLANE_AXES, SerialArm, dh_transform
from ..models.linkage import Linkage
from ..models.motion import motion_period, plan_motion, pose_motion
from ..models.schema import CircleTrajectory, RobotModel, parse_point
from ..models.trajectory import circle_path

#: marker style of each joint type (drawn over the members)
JOINT_STYLE = {
    "motor": dict(marker="s", ms=11, mfc="#f2b705", mec="k", mew=1.2, label="motor (member clamped to the shaft)"),
    "ground_pin": dict(marker="o", ms=9, mfc="white", mec="k", mew=1.5, label="ground pin"),
    "pin": dict(marker="o", ms=7, mfc="white", mec="k", mew=1.3, label="pin"),
    "rigid": dict(marker="D", ms=5, mfc="k", mec="k", mew=1.0, label="rigid corner"),
    "slider": dict(marker="s", ms=9, mfc="#9ecae1", mec="#08519c", mew=1.5, label="slider (block on its rail)"),
}
GROUND_STYLE = dict(marker="^", ms=17, mfc="#bdbdbd", mec="#636363", mew=1.0, ls="none")
AXES_NAMES = {"xz": ("X", "Z"), "xy": ("X", "Y")}


# ---------------------------------------------------------------------------- geometry
def _frame_motion(model: RobotModel, which: str, linkage: Linkage):
    """(linkage motion with one sample, DH angles or None, title) of a named configuration."""
    if which == "test":
        pm = pose_motion(model, None, linkage)
        p = model.test_pose.pose
        theta = SerialArm(model).full_theta(p.theta) if (model.serial is not None and p.theta is not None) else None
        return pm.linkage, theta, "test pose"
    m = plan_motion(model, np.zeros(1), linkage=linkage, exact=True)
    theta = m.joints.theta[0] if m.joints is not None else None
    return m.linkage, theta, "start of the trajectory (t = 0)"


def dh_frames(model: RobotModel, theta) -> list[np.ndarray]:
    """World placements (4×4) of the DH frames 0..n of the serial description at ``theta``."""
    T = np.eye(4)
    out = [T.copy()]
    for th, row in zip(theta, model.serial.dh):
        T = T @ dh_transform(th, row.d, row.a, row.alpha)
        out.append(T.copy())
    return out


def tool_path(model: RobotModel, linkage: Linkage, samples: int = 181):
    """The tool point of the solved linkage over one revolution (circle) or the whole motor
    profile, and the Eq. (24) target circle when there is one (plane coordinates, N×2)."""
    traj = model.trajectory
    if traj is None:
        return None, None
    if isinstance(traj, CircleTrajectory):
        t = np.linspace(0.0, 2 * np.pi / traj.omega, samples)
        target = circle_path(traj, t)[0][:, list(PLANE_AXES[model.linkage.plane])]
    else:
        # fine enough that the motor turns by at most 0.05 rad per sample (as validate-model)
        t = np.linspace(0.0, traj.t_end, int(min(20000, max(samples, np.ceil(traj.t_end * abs(traj.omega) / 0.05) + 1))))
        target = None
    m = plan_motion(model, t, linkage=linkage, exact=True)
    return m.tool()[0], target


# ---------------------------------------------------------------------------- drawing
def _upright(deg):
    deg = (deg + 180.0) % 360.0 - 180.0
    return deg - 180.0 if deg > 90.0 else deg + 180.0 if deg <= -90.0 else deg


def _segment_distance(p, a, b):
    d = b - a
    t = np.clip(((p - a) @ d) / max(d @ d, 1e-300), 0.0, 1.0)
    return float(np.linalg.norm(p - a - t * d))


def draw_members(ax, model: RobotModel, lm, k: int = 0, *, labels: bool = True, colors=None, lw: float = 3.0,
                 alpha: float = 1.0, zorder: int = 2, span: float = 1.0):
    """Members as straight lines between their end points, coloured by rigid body, labelled with
    name and length along the member. Each label goes to the station and side of its member
    farthest from the joints, the other members and the labels placed before it."""
    lk = lm.linkage
    ends = {m.name: (lm.point(f"{m.name}.start")[0][k], lm.point(f"{m.name}.end")[0][k]) for m in model.members}
    joints = [lm.point(j.a)[0][k] for j in model.linkage.joints]
    joints += [lm.point(j.a)[0][k] + span * np.array([0.04, 0.012]) for j in model.linkage.joints
               if j.type in ("pin", "slider")]                      # the joint's own name label
    placed = []
    for m in model.members:
        p0, p1 = ends[m.name]
        c = colors or f"C{lk.body_of[m.name] % 10}"
        ax.plot(*np.c_[p0, p1], color=c, lw=lw, alpha=alpha, solid_capstyle="round", zorder=zorder)
        if not labels:
            continue
        d = p1 - p0
        ang = _upright(np.degrees(np.arctan2(d[1], d[0])))
        nrm = np.array([-np.sin(np.radians(ang)), np.cos(np.radians(ang))])
        best = None
        for s in (0.5, 0.38, 0.62, 0.28, 0.72):
            for side in (1.0, -1.0):
                q = p0 + s * d + side * 0.03 * span * nrm
                others = [_segment_distance(q, *e) for n, e in ends.items() if n != m.name]
                score = min([np.linalg.norm(q - j) for j in joints] + others + [np.linalg.norm(q - r) * 0.6 for r in placed]
                            + [np.inf])
                if best is None or score > best[0] + 1e-9:
                    best = (score, q)
        placed.append(best[1])
        ax.text(*best[1], f"{m.name} {m.length:g} m" + (" (rigid)" if m.rigid else ""), rotation=ang,
                rotation_mode="anchor", ha="center", va="center", fontsize=7.5, color=c, zorder=6,
                bbox=dict(boxstyle="round,pad=0.1", fc="white", ec="none", alpha=0.7))


def draw_joints(ax, model: RobotModel, lm, k: int = 0, *, labels: bool = True, span: float = 1.0):
    """Ground points, then every joint by type (legend entries once per type)."""
    seen = set()
    for name, p in model.linkage.ground_points.items():
        ax.plot(*p, **GROUND_STYLE, zorder=3, label=None if "ground" in seen else "ground point")
        seen.add("ground")
        if labels:
            ax.annotate(name, xy=p, xytext=(0, -17), textcoords="offset points", ha="center", va="top",
                        fontsize=7, color="#636363")
    for j in model.linkage.joints:
        p = lm.point(j.a)[0][k]
        if j.type == "slider":
            e = np.array([np.cos(np.radians(j.axis_deg)), np.sin(np.radians(j.axis_deg))])
            g = np.asarray(model.linkage.ground_points[j.ground], float)
            pts = np.array([lm.point(f"{m.name}.{end}")[0][k] for m in model.members for end in ("start", "end")])
            u = (pts - g) @ e
            rail = np.c_[g + (u.min() - 0.1 * span) * e, g + (u.max() + 0.1 * span) * e]
            ax.plot(*rail, color="#08519c", lw=0.8, ls=(0, (6, 3)), zorder=1)
        st = JOINT_STYLE[j.type]
        ax.plot(*p, ls="none", **{k_: v for k_, v in st.items() if k_ != "label"}, zorder=5,
                label=None if j.type in seen else st["label"])
        seen.add(j.type)
        if labels and j.type in ("pin", "slider"):
            ax.annotate(j.name, xy=p, xytext=(6, 4), textcoords="offset points", fontsize=7.5, weight="bold",
                        zorder=7)


def draw_dh_frames(ax, model: RobotModel, theta, length: float):
    """The DH frames 0..n projected on the mechanism plane: x_i red, z_i blue; an axis normal
    to the plane is a dot (toward the reader) or a cross (away); coincident origins share one
    label."""
    i0, i1 = PLANE_AXES[model.linkage.plane]
    normal = np.cross(np.eye(3)[i0], np.eye(3)[i1])
    frames = dh_frames(model, theta)
    groups: list[tuple[np.ndarray, list]] = []
    for i, T in enumerate(frames):
        o = T[:3, 3][[i0, i1]]
        for g in groups:
            if np.linalg.norm(g[0] - o) < 1e-6:
                g[1].append(i)
                break
        else:
            groups.append((o, [i]))
        for col, axis in ((0, "#d62728"), (2, "#1f77b4")):
            v = T[:3, col]
            vp = v[[i0, i1]]
            if np.linalg.norm(vp) > 0.3:
                ax.annotate("", xy=o + length * vp, xytext=o, zorder=8,
                            arrowprops=dict(arrowstyle="-|>", color=axis, lw=1.1, shrinkA=0, shrinkB=0))
            else:
                toward = float(v @ normal) > 0
                ax.plot(*o, marker="o" if toward else "x", ms=7 if toward else 6, mfc="none", mec=axis, mew=1.1,
                        ls="none", zorder=8)
                if toward:
                    ax.plot(*o, marker=".", ms=3, color=axis, zorder=8)
    ends = np.array([g[0] for g in groups])
    ax.plot(*(ends - length).T, ls="none")       # keep the frames inside the axes' limits
    ax.plot(*(ends + length).T, ls="none")
    for o, ids in groups:
        ax.annotate("{" + ",".join(map(str, ids)) + "}", xy=o, xytext=(-6, -6), textcoords="offset points",
                    ha="right", va="top", fontsize=7, color="#7f2704", zorder=8)
    ax.plot([], [], color="#d62728", lw=1.1, label="DH frames {i}: x_i (red), z_i (blue)")


def draw_configuration(ax, model: RobotModel, which: str = "test", linkage: Linkage | None = None, path=None):
    """One panel: the linkage at ``which`` ("test" or "start"), DH frames, tool path."""
    lk = linkage or Linkage(model)
    lm, theta, title = _frame_motion(model, which, lk)
    pts = np.concatenate([np.r_[lm.point(f"{m.name}.start")[0], lm.point(f"{m.name}.end")[0]] for m in model.members]
                         + [np.asarray(list(model.linkage.ground_points.values()), float)])
    span = float(np.ptp(pts, axis=0).max()) or 1.0
    tool, target = path if path is not None else tool_path(model, lk)
    if target is not None:
        ax.plot(*target.T, color="k", lw=3.5, alpha=0.18, label="Eq. (24) target circle", zorder=1)
    if tool is not None:
        ax.plot(*tool.T, color="k", lw=0.9, ls="--",
                label="tool point of the solved linkage over " + ("one revolution" if target is not None else
                                                                    "the motor profile"), zorder=2)
    draw_members(ax, model, lm, span=span)
    draw_joints(ax, model, lm, span=span)
    if theta is not None:
        draw_dh_frames(ax, model, theta, 0.07 * span)
    tref = model.serial.tool if model.serial is not None else f"{model.members[-1].name}.end"
    ax.plot(*lm.point(tref)[0][0], marker="*", ms=13, mfc="#e6550d", mec="k", mew=0.6, ls="none", zorder=9,
            label=f"tool point ({tref})")
    h, v = AXES_NAMES[model.linkage.plane]
    ax.set(xlabel=f"{h} [m]", ylabel=f"{v} [m]", title=title, aspect="equal")
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.margins(0.12)
    return lm


def linkage_figure(model: RobotModel):
    """The linkage at the test pose and at the start of the trajectory (one panel if the model
    has no trajectory): members labelled and to scale, joints by type, ground points, DH frames,
    the tool path. A trajectory that cannot be followed is not drawn and says why on the
    picture (``fig.problems`` lists it), so that a user sees the linkage they are debugging; a
    test pose that cannot be assembled is an error (nothing to draw)."""
    import textwrap

    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    from ..errors import KinematicsError
    lk = Linkage(model)
    try:
        _frame_motion(model, "test", lk)
    except KinematicsError as exc:
        raise KinematicsError(f"test_pose: {exc}") from None
    problems, path, which = [], (None, None), ["test"]
    if model.trajectory is not None:
        try:
            _frame_motion(model, "start", lk)
            which.append("start")
        except KinematicsError as exc:
            problems.append(f"trajectory ({model.trajectory.type}) cannot start: {exc}")
        if not problems:
            try:
                path = tool_path(model, lk)
            except KinematicsError as exc:
                problems.append(f"trajectory ({model.trajectory.type}) cannot be followed: {exc}")
    fig = Figure(layout="constrained")
    axs = np.atleast_1d(fig.subplots(1, len(which), sharex=True, sharey=True))
    for ax, w in zip(axs, which):
        draw_configuration(ax, model, w, lk, path)
    lim = axs[0].dataLim
    aspect = min(max(lim.height / max(lim.width, 1e-9), 0.25), 1.6)    # the panels' height to width, drawn to scale
    fig.set_size_inches(6.5 * len(which) + 0.5, 6.0 * aspect + 2.4 + 0.5 * bool(problems))
    handles, labels = axs[0].get_legend_handles_labels()
    fig.legend(handles, labels, loc="outside lower center", ncol=3, fontsize=8, frameon=False)
    title = f"{model.name}: the linkage as the model describes it\n(to scale; members coloured by rigid body)"
    if problems:
        title += "\n" + "\n".join(textwrap.wrap("Not drawn: the " + problems[0], 80))
    fig.suptitle(title, color="k" if not problems else "#a50f15")
    fig.problems = problems
    return fig


def save_figure(fig, path, dpi: int = 100) -> Path:
    """PNG (or SVG/PDF, by the file's suffix) through the one atomic writer
    (:func:`flexchaos.results.write_bytes_atomic`)."""
    from ..results import write_bytes_atomic
    buf = io.BytesIO()
    fmt = Path(path).suffix.lstrip(".").lower() or "png"
    fig.savefig(buf, dpi=dpi, format=fmt if fmt in ("png", "svg", "pdf") else "png")
    return write_bytes_atomic(path, buf.getvalue())


def draw_model(model, out) -> tuple[Path, list]:
    """``flexchaos draw MODEL --out FILE``: :func:`linkage_figure` of a model file or bundled name;
    (the file written, what could not be drawn and why)."""
    from ..models import load_model
    fig = linkage_figure(load_model(model))
    return save_figure(fig, out), fig.problems


# ---------------------------------------------------------------------------- mode shapes
#: line style per backend, widest first, so that coinciding shapes stay visible
BACKEND_STYLE = {"fe": dict(color="C0", ls="-", lw=3.6, alpha=0.45), "exudyn": dict(color="C3", ls="--", lw=1.7),
                 "mujoco": dict(color="k", ls=":", lw=1.3)}


def _station_vector(ds, k):
    return np.r_[ds.ux.values[:, k], ds.uy.values[:, k]]


def mode_mac(a, b, n: int = 4) -> np.ndarray:
    """Modal assurance criterion MAC_ij = |φ_i·ψ_j|² / (|φ_i|²|ψ_j|²) between the station shapes
    of two ``modes`` Datasets of the same model (n × n; 1 = the same shape)."""
    n = min(n, a.sizes["mode"], b.sizes["mode"])
    out = np.zeros((n, n))
    for i in range(n):
        for j in range(n):
            x, y = _station_vector(a, i), _station_vector(b, j)
            out[i, j] = (x @ y) ** 2 / max((x @ x) * (y @ y), 1e-300)
    return out


def modes_figure(model: RobotModel, modes: dict, n: int = 4, magnify: float = 0.12):
    """The first ``n`` mode shapes of every backend (``{name: modes Dataset}`` with station shapes)
    at the pose they were computed at: one panel per mode, the undeformed linkage in grey, each
    backend's deformed shape over it, its largest displacement drawn as ``magnify`` times the
    robot's size; signs follow the first backend's."""
    import json

    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    modes = {k: v for k, v in modes.items() if "ux" in v}
    first = next(iter(modes.values()))
    lk = Linkage(model)
    lm = pose_motion(model, json.loads(first.attrs["pose"]), lk).linkage
    st = list(zip(first.station_member.values, first.station_s.values))
    base = np.array([lm.point(f"{m}@{s:.12g}")[0][0] for m, s in st])
    span = float(np.ptp(base, axis=0).max()) or 1.0
    n = min(n, *(d.sizes["mode"] for d in modes.values()))
    aspect = min(max(np.ptp(base[:, 1]) / max(np.ptp(base[:, 0]), 1e-9), 0.3), 1.6)
    fig = Figure(figsize=(3.6 * n + 0.4, 3.4 * aspect + 2.0), layout="constrained")
    axs = np.atleast_1d(fig.subplots(1, n, sharex=True, sharey=True))
    members = list(dict.fromkeys(m for m, _ in st))
    for k, ax in enumerate(axs):
        draw_members(ax, model, lm, labels=False, colors="#bdbdbd", lw=2.0, zorder=1)
        ref = _station_vector(first, k)
        lines = []
        for name, ds in modes.items():
            u = np.c_[ds.ux.values[:, k], ds.uy.values[:, k]]
            if _station_vector(ds, k) @ ref < 0:
                u = -u
            p = base + magnify * span * u
            for m in members:
                sel = [i for i, (mm, _) in enumerate(st) if mm == m]
                ax.plot(*p[sel].T, **BACKEND_STYLE.get(name, {"lw": 1.5}), zorder=3,
                        label=name if m == members[0] else None)
            lines.append(f"{name} {float(ds.frequency_hz.values[k]):.2f} Hz")
        ax.set_title(f"mode {k + 1}\n" + "\n".join(lines), fontsize=9)
        ax.set(aspect="equal", xlabel=f"{AXES_NAMES[model.linkage.plane][0]} [m]")
        ax.grid(True, lw=0.4, alpha=0.5)
    axs[0].set_ylabel(f"{AXES_NAMES[model.linkage.plane][1]} [m]")
    axs[0].legend(fontsize=8, loc="lower right")
    fig.suptitle(f"{model.name}: the first {n} mode shapes at the test pose (undeformed in grey; largest "
                 f"displacement drawn as {magnify:.0%} of the robot's size)")
    return fig


# ---------------------------------------------------------------------------- motion
def _nice_factor(x: float) -> float:
    """The largest 1-2-5 number not above x (x > 0)."""
    e = 10.0 ** np.floor(np.log10(x))
    return float(max(f for f in (1, 2, 5, 10) if f * e <= x * (1 + 1e-12)) * e)


def motion_frames(sim, *, periods_before: int = 1, n_frames: int = 40):
    """One period of the motion (a circle's revolution, or a motor's turn at constant speed), after
    ``periods_before`` periods from rest, on any
    backend with ``dynamical_system().station_positions()``: a ``frames`` Dataset with the
    positions of the members' points at the common stations (``x``, ``y``) and those of the
    rigid motion (``rigid_x``, ``rigid_y``) at ``n_frames`` times (dims ``frame, station``).
    None if the backend cannot give the positions."""
    import xarray as xr

    from ..results import frames_dataset
    m = sim.model
    T, dt = motion_period(m), m.solver.dt
    if T is None:
        return None
    step = max(1, round(T / n_frames / dt)) * dt             # frames on the model's time grid
    n = int(round(T / step))
    t0 = round(periods_before * T / dt) * dt
    system = sim.dynamical_system(t_end=t0 + n * step + 1.0)
    if not hasattr(system, "station_positions") or system.station_positions() is None:
        return None
    system.advance(t0)
    pos = []
    for k in range(n):
        pos.append(system.station_positions())
        if k < n - 1:
            system.advance(step)
    times = t0 + step * np.arange(n)
    st = shape_stations_of(m)
    lm = plan_motion(m, times, exact=True).linkage
    rigid = np.stack([lm.point(f"{mm}@{s:.12g}")[0] for mm, s in st], axis=1)     # (frame, station, 2)
    pos = np.array(pos)
    return frames_dataset(times, pos, rigid, backend=sim.name, model=m,
                          settings={"periods_before": periods_before, "frame_step": step, "revolution_period": T,
                                    "run": "Simulator.dynamical_system from rest (the run's integrator and step)"})


def shape_stations_of(model):
    from ..results import shape_stations
    return shape_stations(model)


def animation_gif(model: RobotModel, frames: dict, *, fraction: float = 0.06, dpi: int = 72):
    """An animated GIF (bytes) of ``{backend: frames Dataset}`` side by side: the rigid linkage in
    grey, the deformed one with the elastic displacement magnified (the factor, a 1-2-5 number,
    draws the largest displacement of all frames as about ``fraction`` of the robot's size; it
    is printed on the picture), the tool's target circle and its trail. Returns (bytes, factor)."""
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure
    from PIL import Image
    names = list(frames)
    first = frames[names[0]]
    st = list(zip(first.station_member.values, first.station_s.values))
    members = list(dict.fromkeys(mm for mm, _ in st))
    sel = {mm: [i for i, (x, _) in enumerate(st) if x == mm] for mm in members}
    rig = {n: np.stack([f.rigid_x.values, f.rigid_y.values], -1) for n, f in frames.items()}
    ela = {n: np.stack([f.x.values, f.y.values], -1) - rig[n] for n, f in frames.items()}
    span = float(np.ptp(rig[names[0]].reshape(-1, 2), axis=0).max())
    dmax = max(float(np.linalg.norm(e, axis=-1).max()) for e in ela.values())
    factor = _nice_factor(fraction * span / dmax) if dmax > 0 else 1.0
    tref = model.serial.tool if model.serial is not None else f"{model.members[-1].name}.end"
    tool_member, _ = parse_point(tref)
    tip = sel[tool_member][-1] if tref.endswith(".end") else sel[tool_member][0]
    fig = Figure(figsize=(max(3.3 * len(names), 5.0), 3.9), dpi=dpi, layout="constrained")
    canvas = FigureCanvasAgg(fig)
    axs = np.atleast_1d(fig.subplots(1, len(names), sharex=True, sharey=True))
    allp = np.concatenate([r.reshape(-1, 2) for r in rig.values()])
    lines, trails, clock = {}, {}, []
    for ax, n in zip(axs, names):
        if isinstance(model.trajectory, CircleTrajectory):
            c = circle_path(model.trajectory, np.linspace(0, 2 * np.pi / model.trajectory.omega, 91))[0]
            ax.plot(*c[:, list(PLANE_AXES[model.linkage.plane])].T, color="k", lw=0.7, ls="--", alpha=0.5)
        rl = [ax.plot([], [], color="#c8c8c8", lw=2.2, solid_capstyle="round")[0] for _ in members]
        dl = [ax.plot([], [], color=BACKEND_STYLE.get(n, {}).get("color", "C0"), lw=1.8)[0] for _ in members]
        trails[n] = ax.plot([], [], color="#e6550d", lw=1.0)[0]
        lines[n] = (rl, dl)
        ax.set(aspect="equal", xlim=(allp[:, 0].min() - 0.08 * span, allp[:, 0].max() + 0.08 * span),
               ylim=(allp[:, 1].min() - 0.08 * span, allp[:, 1].max() + 0.08 * span))
        ax.set_title(f"{n}", fontsize=10)
        ax.tick_params(labelsize=7)
        ax.grid(True, lw=0.3, alpha=0.5)
        clock.append(ax.text(0.03, 0.03, "", transform=ax.transAxes, fontsize=8))
    fig.suptitle(f"{model.name}: one revolution\nelastic deformation ×{factor:g} (rigid linkage in grey)", fontsize=9)
    images = []
    nf = first.sizes["frame"]
    dynamic = [a for n in names for group in lines[n] for a in group] + list(trails.values()) + clock
    for a in dynamic:
        a.set_animated(True)                # drawn per frame over a background rendered once (blitting)
    canvas.draw()
    fig.set_layout_engine("none")
    background = canvas.copy_from_bbox(fig.bbox)
    for k in range(nf):
        for n, ax in zip(names, axs):
            rl, dl = lines[n]
            p = rig[n][k] + factor * ela[n][k]
            for mm, a, b in zip(members, rl, dl):
                a.set_data(*rig[n][k, sel[mm]].T)
                b.set_data(*p[sel[mm]].T)
            trail = rig[n][: k + 1, tip] + factor * ela[n][: k + 1, tip]
            trails[n].set_data(*trail.T)
        for c in clock:
            c.set_text(f"t = {float(first.time.values[k]):.2f} s")
        canvas.restore_region(background)
        for a in dynamic:
            a.axes.draw_artist(a)
        img = Image.frombuffer("RGBA", canvas.get_width_height(), canvas.buffer_rgba(), "raw", "RGBA", 0, 1)
        images.append(img.convert("RGB").quantize(colors=32, method=Image.Quantize.FASTOCTREE))
    buf = io.BytesIO()
    step_ms = int(round(1000 * float(first.time.values[1] - first.time.values[0]))) if nf > 1 else 100
    images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=step_ms, loop=0,
                   optimize=True)
    return buf.getvalue(), factor
