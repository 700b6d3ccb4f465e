"""Top-level (picklable) work items for the report's sweeps, run through analysis.run_sweep.

Each takes ``(params, seed)`` with JSON-serialisable params naming the backend and the model
(a bundled name or a file path, plus its hash, checked on load) and returns a JSON dict."""

from __future__ import annotations

import functools

import numpy as np

from ...errors import FlexchaosError


@functools.lru_cache(maxsize=8)
def simulator(backend: str, model: str, model_hash: str):
    from ...backends import create
    from ...models import load_model
    m = load_model(model)
    if m.hash != model_hash:
        raise FlexchaosError(f"model {model!r} changed during the sweep (hash {m.hash}, expected {model_hash})")
    return create(backend, m)


def period_poses(sim, n_poses: int, radius=None) -> list:
    """``n_poses`` frozen poses spread evenly along one period of the motion (phases 2πk/n from its
    start): DH angles for a serial chain, motor angles [deg] otherwise."""
    from ...models.motion import plan_motion
    n = int(n_poses)
    rm = plan_motion(sim.model, np.linspace(0, 2 * np.pi, n, endpoint=False), radius=radius, omega=1.0, exact=True)
    if sim.model.serial is not None:
        return [list(rm.joints.theta[k, :5]) for k in range(n)]
    return [{m: float(np.degrees(rm.motor_angle[k, i])) for i, m in enumerate(rm.motor_names)} for k in range(n)]


def f1_on_circle(sim, radius, n_poses: int) -> list:
    """f1 of ``sim`` at ``n_poses`` frozen poses spread evenly along one revolution (phases 2πk/n
    from the circle's start; one period of any periodic motion)."""
    return [float(sim.modes(p, n=1).frequency_hz[0]) for p in period_poses(sim, n_poses, radius)]


def f1_along_trajectory(params, seed):
    """Mean (and min, max) first frequency over poses spread evenly along one revolution."""
    sim = simulator(params["backend"], params["model"], params["model_hash"])
    f = f1_on_circle(sim, params["radius"], params["n_poses"])
    return {"f1_mean": float(np.mean(f)), "f1_min": float(np.min(f)), "f1_max": float(np.max(f)), "f1": f}


def chaos_indicators(params, seed):
    """Rosenstein MLE on x, y, rz and combined after the transient (the shared indicator loop), plus RMS."""
    from ...analysis.indicators import brief, rosenstein_sets
    sim = simulator(params["backend"], params["model"], params["model_hash"])
    ds = sim.simulate(radius=params.get("radius"), omega=params.get("omega"), t_end=params["t_end"],
                      dt=params.get("dt"))
    ds = ds.sel(time=slice(params.get("t_transient", 0.0), None))
    if params.get("stride", 1) > 1:          # an oversampled record (see sections.exponents.record_stride)
        ds = ds.isel(time=slice(None, None, int(params["stride"])))
    out = {key: brief(r) for key, r in rosenstein_sets(ds)[0].items()}
    out["rms"] = {v: float(np.sqrt(np.mean(ds[v].values ** 2))) for v in ("x", "y", "rz")}
    return out


def bifurcation_point(params, seed):
    """Stroboscopic (once per trajectory period) samples of x, y, rz at one excitation frequency:
    ``transient_periods`` whole periods (kept in the record, dropped by whoever draws them), then
    ``samples`` periods."""
    from ...analysis import stroboscopic
    sim = simulator(params["backend"], params["model"], params["model_hash"])
    f = float(params["frequency_hz"])
    k0 = int(params["transient_periods"])
    ds = sim.simulate(omega=2 * np.pi * f, t_end=(k0 + int(params["samples"])) / f, dt=params.get("dt"))
    pts = stroboscopic(ds.time.values, np.c_[ds.x.values, ds.y.values, ds.rz.values], period=1.0 / f)
    return {"times": pts.times.tolist(), "x": pts.values[:, 0].tolist(), "y": pts.values[:, 1].tolist(),
            "rz": pts.values[:, 2].tolist(), "transient_periods": k0}


def modal_decay_rate(sim, n_poses: int = 8) -> float:
    """−ζ1·ω1 of the frozen structure, averaged over poses spread evenly along one revolution:
    the rate at which nearby trajectories of a linear model converge (the model-based exponent's
    reference)."""
    rates = []
    for p in period_poses(sim, n_poses):
        md = sim.modes(p, n=1)
        rates.append(-float(md.damping_ratio[0]) * 2 * np.pi * float(md.frequency_hz[0]))
    return float(np.mean(rates))


def floquet_row(params, seed):
    """fe's largest Floquet exponent along one radius for a list of ω (one R per task: the
    rigid-motion phase table is built once per radius and worker)."""
    from ...backends.fe.floquet import largest_exponent
    sim = simulator("fe", params["model"], params["model_hash"])
    out = [largest_exponent(sim, radius=params["radius"], omega=float(w),
                            damping_scale=params.get("damping_scale", 1.0)) for w in params["omegas"]]
    return {"radius": params["radius"], "omegas": [float(w) for w in params["omegas"]],
            "largest_exponent": [r["largest_exponent"] for r in out],
            "second_exponent": [r["exponents"][1] if len(r["exponents"]) > 1 else None for r in out]}
