"""``flexchaos report``: run backends on a model and write data, figures and a summary.

This first version runs the requested backends at the test pose (modes) and along the paper's
trajectory (Newmark at the paper's settings), and writes ``<backend>_response.nc``,
``<backend>_modes.nc``, figures of the wrist's elastic x, y, rz time histories and amplitude
spectra, ``summary.json`` and ``report.md``."""

from __future__ import annotations

import json
import sys
import time
from pathlib import Path

import numpy as np

from ..backends import create, unavailable_reason
from ..errors import FlexchaosError
from ..models import load_model
from ..results import save

PRESETS = {
    "quick": {"t_end": 40.0},
    "paper": {"t_end": 40.0},
}


def _say(msg):
    print(msg, file=sys.stderr, flush=True)


def _figures(ds, out: Path, backend: str):
    import matplotlib
    matplotlib.use("Agg")
    from matplotlib.figure import Figure

    out.mkdir(parents=True, exist_ok=True)
    t = ds.time.values
    paths = []
    units = {"x": "m", "y": "m", "rz": "rad"}
    fig = Figure(figsize=(9, 7), layout="constrained")
    axes = fig.subplots(3, 2)
    for row, v in enumerate(("x", "y", "rz")):
        y = ds[v].values
        axes[row, 0].plot(t, y, lw=0.8)
        axes[row, 0].set_xlabel("t [s]")
        axes[row, 0].set_ylabel(f"{v} [{units[v]}]")
        yy = (y - y.mean()) * np.hanning(y.size)
        amp = 2 * np.abs(np.fft.rfft(yy)) / np.hanning(y.size).sum()
        f = np.fft.rfftfreq(y.size, t[1] - t[0])
        axes[row, 1].semilogy(f[1:], amp[1:], lw=0.8)
        axes[row, 1].set_xlabel("f [Hz]")
        axes[row, 1].set_ylabel(f"|{v}| [{units[v]}]")
    fig.suptitle(f"{backend}: wrist elastic response (R = {json.loads(ds.attrs['settings']).get('radius')} m)")
    p = out / f"{backend}_response.png"
    fig.savefig(p, dpi=110)
    paths.append(p)
    return paths


def run_report(model="controllable_robot", backends=("fe",), preset="quick", out="out/report") -> dict:
    if preset not in PRESETS:
        raise FlexchaosError(f"unknown preset {preset!r} (choose from {', '.join(PRESETS)})")
    out = Path(out)
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FlexchaosError(f"cannot create the output folder {out}: {exc.strerror or exc}") from None
    m = load_model(model)
    t_start = time.perf_counter()
    summary = {"model": m.name, "model_hash": m.hash, "preset": preset, "backends": {}, "skipped": {}, "checks": []}
    for name in backends:
        why = unavailable_reason(name)
        if why:
            _say(f"[report] skipping {name}: {why}")
            summary["skipped"][name] = why
            continue
        t0 = time.perf_counter()
        _say(f"[report] {name}: building")
        sim = create(name, m)
        _say(f"[report] {name}: modes at the test pose")
        md = sim.modes(n=6)
        save(md, out / f"{name}_modes.nc")
        _say(f"[report] {name}: simulating along the trajectory")
        ds = sim.simulate(t_end=PRESETS[preset]["t_end"], progress=True)
        save(ds, out / f"{name}_response.nc")
        figs = _figures(ds, out / "figures", name)
        f = [float(v) for v in md.frequency_hz.values]
        rec = {"f1_test_pose_hz": f[0], "frequencies_hz": f,
               "rms": {v: float(np.sqrt((ds[v] ** 2).mean())) for v in ("x", "y", "rz")},
               "n_dof": json.loads(ds.attrs["settings"]).get("n_dof"),
               "wall_s": time.perf_counter() - t0,
               "figures": [str(p.relative_to(out)) for p in figs]}
        summary["backends"][name] = rec
        ref = m.test_pose.computed_hz
        if ref:
            summary["checks"].append({"name": "f1 at the test pose vs the paper's computed value", "backend": name,
                                      "value": f[0], "reference": ref, "tolerance": 0.005,
                                      "passed": abs(f[0] / ref - 1) <= 0.005})
        _say(f"[report] {name}: f1 = {f[0]:.4f} Hz, done in {rec['wall_s']:.1f} s")
    summary["wall_s"] = time.perf_counter() - t_start
    (out / "summary.json").write_text(json.dumps(summary, indent=2))
    _write_md(summary, out / "report.md")
    _say(f"[report] written to {out} in {summary['wall_s']:.1f} s")
    return summary


def _write_md(s, path):
    lines = [f"# flexchaos report: {s['model']}", "", f"Model hash `{s['model_hash']}`, preset `{s['preset']}`.", ""]
    for name, r in s["backends"].items():
        lines += [f"## {name}", "", f"- f1 at the test pose: {r['f1_test_pose_hz']:.4f} Hz",
                  f"- first modes: {', '.join(f'{v:.3f}' for v in r['frequencies_hz'])} Hz",
                  f"- RMS of the wrist elastic response: x = {r['rms']['x']:.4g} m, y = {r['rms']['y']:.4g} m, "
                  f"rz = {r['rms']['rz']:.4g} rad", f"- generalized coordinates: {r['n_dof']}",
                  f"- wall time: {r['wall_s']:.1f} s", ""]
        lines += [f"![{f}]({f})" for f in r["figures"]] + [""]
    for name, why in s["skipped"].items():
        lines += [f"- skipped {name}: {why}"]
    lines += ["", "| check | backend | value | reference | tolerance | passed |", "|---|---|---|---|---|---|"]
    for c in s["checks"]:
        lines.append(f"| {c['name']} | {c['backend']} | {c['value']:.6g} | {c['reference']} | {c['tolerance']} | {c['passed']} |")
    path.write_text("\n".join(lines) + "\n")
