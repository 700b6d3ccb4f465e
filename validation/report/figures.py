"""The report's one writer (figures and texts, atomically) and the figures several sections share
(the linkage, the mode shapes, the animation): each draws from what a section computed, writes
``figures/<stem>.png`` (or ``.gif``) and returns the paths; no verdict here (the animation's
frames come from the backend's dynamical system through :func:`..drawing.motion_frames`). A
section's own figures live in its module; captions and their order: the sections' ``captions``."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np

from ...errors import FlexchaosError, SimulationError
from ...results import save as save_dataset


def say(msg):
    print(f"[report] {msg}", file=sys.stderr, flush=True)


def figure_class():
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure
    return Figure


def save(fig, out, name):
    import io
    p = out / "figures" / f"{name}.png"
    buf = io.BytesIO()
    fig.savefig(buf, dpi=100, format="png")
    write_kept(p, buf.getvalue())
    return p


def write_text(path: Path, text: str):
    """Write a text output atomically (temporary file + rename); a failure names the file."""
    write_kept(path, text.encode("utf-8"))


def write_kept(path: Path, data: bytes):
    """The report's one writer (figures, texts): atomic; a failure names the file and says that
    what was written so far is kept."""
    from ...results import write_bytes_atomic
    try:
        write_bytes_atomic(path, data)
    except FlexchaosError as exc:
        raise FlexchaosError(f"{exc} (results written so far are kept in {path.parent})") from None


def linkage(m, out):
    """figures/linkage.png: the model's linkage at the test pose and the trajectory's start."""
    from ..drawing import linkage_figure
    return [save(linkage_figure(m), out, "linkage")]


def modes(m, modes_all, out, n=4):
    """figures/modes.png (the first n mode shapes, backends overlaid) and the MAC values between
    backends: {"a vs b": {"diagonal": [MAC of mode k with mode k], "matrix": n × n}}."""
    from ..drawing import mode_mac, modes_figure
    have = {k: v for k, v in modes_all.items() if "ux" in v}
    if not have:
        return [], {}
    names = list(have)
    mac = {}
    for i, a in enumerate(names):
        for b in names[i + 1:]:
            M = mode_mac(have[a], have[b], n)
            mac[f"{a} vs {b}"] = {"diagonal": [float(v) for v in np.diag(M)], "matrix": M.tolist()}
    return [save(modes_figure(m, have, n), out, "modes")], mac


def animation(m, sims, out):
    """figures/motion.gif: one revolution after one from rest, every backend side by side, from
    ``{name}_frames.nc`` (station positions along a short run of the backend's dynamical system),
    and what it shows (S["animation"]: magnification factor, frames, start time, frame step)."""
    from ..drawing import animation_gif, motion_frames
    frames = {}
    for name, sim in sims.items():
        try:
            f = motion_frames(sim)
        except (NotImplementedError, SimulationError) as exc:
            say(f"{name}: no animation frames ({exc})")
            continue
        if f is not None:
            save_dataset(f, out / f"{name}_frames.nc")
            frames[name] = f
    if not frames:
        return [], {}
    data, factor = animation_gif(m, frames)
    p = out / "figures" / "motion.gif"
    write_kept(p, data)
    t = next(iter(frames.values())).time.values
    return [p], {"factor": factor, "frames": int(t.size), "t_start": float(t[0]),
                 "frame_step": round(float(t[1] - t[0]), 9) if t.size > 1 else 0.0, "backends": list(frames)}
