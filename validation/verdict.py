"""The report's ground truth and verdict: Floquet exponents per backend, the paper-style
Rosenstein (whole record, transient kept) beside the post-transient one, which estimates are
estimable at all, fe's stability map, and one verdict per backend that claims only what is shown.

Used by :mod:`.report` through a few calls (kept apart so that other report sections can grow
independently): :func:`floquet_indicators`, :func:`paper_style_rosenstein`, :func:`stability`,
:func:`verdicts`, and the text/figure helpers at the end."""

from __future__ import annotations

import math

import numpy as np

from ..errors import FlexchaosError, SimulationError
from .tolerances import TOLERANCES, check

CHANNELS = ("x", "y", "rz")
KEYS = ("x", "y", "rz", "combined")

# per preset: the FD Floquet of the nonlinear backends, the stability map grid and the tongue search
SETTINGS = {
    "quick": {"other": {"n_dirs": 4, "n_iter": 4, "t_transient": 20.0},
              "map": {"n_radii": 4, "n_omegas": 8, "w_range": (0.1, 60.0)},
              "closure": {"radius": 0.1, "w_range": (40.0, 46.0)}},
    "paper": {"other": {"n_dirs": 6, "n_iter": 6, "t_transient": 20.0},
              # 20 x 20: a third of the preset's 10 minutes went to 30 x 30 (227 s CPU); "paper-dense" has it
              "map": {"n_radii": 20, "n_omegas": 20, "w_range": (0.1, 60.0)},
              "closure": {"radius": 0.1, "w_range": (20.0, 60.0)}},
    "smoke": {"other": {"n_dirs": 2, "n_iter": 2, "t_transient": 4.0},
              "map": {"n_radii": 2, "n_omegas": 2, "w_range": (30.0, 60.0)},
              "closure": None},
}
SETTINGS["paper-dense"] = {**SETTINGS["paper"], "map": {"n_radii": 30, "n_omegas": 30, "w_range": (0.1, 60.0)}}
# a preset without settings here (e.g. one made up in a test) gets the cheapest FD and no map
DEFAULT = {"other": SETTINGS["smoke"]["other"], "map": None, "closure": None}

# relative size of the nearest-neighbour distance (to the embedded attractor's size) below which
# a series is a repetition, not an orbit with neighbours: see rosenstein_floor in the tolerance table
FLOOR = TOLERANCES["rosenstein_floor"].value


def _f(x):
    return None if x is None or not np.isfinite(x) else float(x)


# ---------------------------------------------------------------------------- Floquet
def floquet_indicators(S, sims, preset: str, timer=None):
    """B["floquet"] per backend (fe: the exact monodromy; others: FD around the orbit), with the
    checks fe Benettin vs fe Floquet (1 %) and other backends vs fe (5 %)."""
    cfg = SETTINGS.get(preset, DEFAULT)
    for name, sim in sims.items():
        B = S["backends"][name]
        ctx = timer(f"{name}: Floquet exponents") if timer else _Null()
        with ctx:
            try:
                if name == "fe":
                    res = sim.floquet()
                else:
                    o = cfg["other"]
                    res = sim.floquet(n_dirs=o["n_dirs"], n_iter=o["n_iter"], t_transient=o["t_transient"])
            except (NotImplementedError, SimulationError, FlexchaosError) as exc:
                B["floquet"] = {"error": str(exc), "largest_exponent": None, "exponents": []}
                continue
        mu = np.sort(np.abs(res.multipliers))[::-1]
        B["floquet"] = {"largest_exponent": res.largest_exponent, "exponents": [float(e) for e in res.exponents[:10]],
                        "multipliers_abs": [float(a) for a in mu[:10]],
                        "frequencies_hz": [float(f) for f in res.frequencies_hz[:10]],
                        "period": res.period, "n_steps": res.n_steps, "method": res.method,
                        "n_resolved": int(res.exponents.size), "notes": list(res.notes),
                        "orbit_residual": res.info.get("orbit_residual"), "periods": res.info.get("periods")}
    fe = S["backends"].get("fe", {}).get("floquet", {}).get("largest_exponent")
    if fe is not None:
        ben = S["backends"]["fe"].get("mle_model")
        if ben is not None:
            S["checks"].append(check("model-based exponent (Benettin) vs the largest Floquet exponent", "fe", ben, fe,
                                     "benettin_vs_floquet.fe"))
        for name in sims:
            other = S["backends"][name].get("floquet", {}).get("largest_exponent")
            if name != "fe" and other is not None:
                S["checks"].append(check("largest Floquet exponent vs fe", name, other, fe, f"floquet_vs_fe.{name}"))


class _Null:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


# ---------------------------------------------------------------------------- Rosenstein, paper style
def estimable(r, series) -> dict:
    """Whether a Rosenstein estimate has neighbours at all: the mean initial log distance y(0)
    against the embedded attractor's size. A periodic response sampled over many periods finds
    its neighbour one period later at the integrator's repetition error: then the curve follows
    what is left of the transient, not a divergence, and the estimate is "not estimable (the
    series repeats to 1e-k)"."""
    x = np.asarray(series, float)
    if x.ndim == 2:                          # the estimator standardises several channels
        size = math.sqrt(r.embedding_dimension * x.shape[1])
    else:
        size = math.sqrt(r.embedding_dimension) * float(np.std(x))
    y0 = float(r.divergence[0]) if len(r.divergence) else float("nan")
    rel = math.exp(y0) / size if np.isfinite(y0) and size > 0 else float("nan")
    ok = bool(np.isfinite(rel) and rel > FLOOR)
    out = {"estimable": ok, "neighbour_distance_rel": _f(rel), "ln_d0": _f(y0)}
    if not ok and np.isfinite(rel):
        out["why"] = f"not estimable (the series repeats to 1e-{int(math.floor(-math.log10(rel)))})"
    return out


def _series(ds, key):
    return np.c_[tuple(ds[c].values for c in CHANNELS)] if key == "combined" else ds[key].values


def paper_style_rosenstein(S, responses, ros_post, t_transient: float, caches: dict | None = None):
    """Per backend: Rosenstein on the whole record, transient kept (the paper's analysis as far as it
    states it), and the ``estimable`` flags of the post-transient estimates. Returns the
    paper-style results for the figure. ``caches``: {backend: ``lyapunov_rosenstein``'s cache}."""
    from ..analysis.indicators import rosenstein_sets
    out = {}
    for name, ds in responses.items():
        B = S["backends"][name]
        ros, errors = rosenstein_sets(ds, keep_errors=True,      # a refused input is reported, not hidden
                                      cache=None if caches is None else caches.get(name))
        if errors:
            B["rosenstein_paper_style_errors"] = errors
        out[name] = ros
        B["mle_rosenstein_paper_style"] = {k: _f(ros[k].mle) if k in ros else None for k in KEYS}
        B["rosenstein_paper_style"] = {k: {"mle": _f(r.mle), "divergence_rise": _f(r.divergence_rise),
                                           "verdict_rise": _f(r.verdict_rise),
                                           "exponential_divergence": bool(r.exponential_divergence), "r2": _f(r.r2),
                                           **estimable(r, _series(ds, k))} for k, r in ros.items()}
        post = ds.sel(time=slice(t_transient, None))
        B["estimable_detail"] = {k: estimable(r, _series(post, k)) for k, r in ros_post.get(name, {}).items()}
        B["estimable"] = {k: v["estimable"] for k, v in B["estimable_detail"].items()}
    return out


# ---------------------------------------------------------------------------- stability map
def stability_spec(preset, out):
    """(radii, omegas, sweep folder) of the preset's stability map, or None without one."""
    from .stability import map_grid
    g = SETTINGS.get(preset, DEFAULT)["map"]
    if g is None:
        return None
    radii, omegas = map_grid(g["n_radii"], g["n_omegas"], w_range=g["w_range"])
    key = f"fe_stability_{g['n_radii']}x{g['n_omegas']}_{g['w_range'][0]:g}-{g['w_range'][1]:g}"
    return radii, omegas, out / "sweeps" / key


def stability(S, preset, model, out, jobs=1, scheduler=None, timer=None, sim=None):
    """fe's largest Floquet exponent over (R, ω) on the preset's grid, and (if the preset asks)
    the damping that closes the principal tongue. S["stability"]."""
    from .stability import stability_map, tongue_closure
    cfg = SETTINGS.get(preset, DEFAULT)
    g = cfg["map"]
    if g is None:
        return None
    radii, omegas, folder = stability_spec(preset, out)
    ctx = timer(f"fe: stability map {g['n_radii']} x {g['n_omegas']}") if timer else _Null()
    import time
    t0 = time.perf_counter()
    with ctx as t:
        if hasattr(t, "workers"):      # the report's timer: the points' CPU seconds go into its cost
            t.workers(folder)
        res = stability_map(model, radii, omegas, folder, jobs=jobs, scheduler=scheduler, progress=True)
    res["wall_s"] = time.perf_counter() - t0
    res["jobs"] = jobs
    if cfg["closure"] and sim is not None:
        ctx = timer("fe: damping that closes the principal tongue") if timer else _Null()
        with ctx:
            c = tongue_closure(sim, **cfg["closure"])
        c.pop("scan", None)
        res["closure"] = c
    S["stability"] = res
    return res


# ---------------------------------------------------------------------------- verdicts
def _largest(B):
    fl = B.get("floquet", {}).get("largest_exponent")
    return fl if fl is not None else B.get("mle_model")


def _zero_one_verdicts(B) -> tuple[dict, str]:
    """The 0-1 test's verdict per channel and how the series was sampled: the once-per-period
    run where the report made one, else the main run."""
    z = B.get("zero_one", {})
    src = z.get("once_per_period")
    if not isinstance(src, dict) or "error" in src:
        src = z.get("main_run") or {}
    verdicts = {c: v.get("verdict") for c, v in src.items() if isinstance(v, dict)}
    how = next((v.get("sampling", "") for v in src.values() if isinstance(v, dict)), "")
    return verdicts, how


def backend_verdict(name, B) -> dict:
    """{"class": regular | chaotic | unstable | undecided, "reasons": [...], "sentence"}."""
    fl = B.get("floquet", {}).get("largest_exponent")
    ben = B.get("mle_model")
    K = [v for v in B.get("zero_one_K", {}).values() if v is not None]
    div = [k for k, r in B.get("rosenstein", {}).items() if r.get("exponential_divergence")]
    est = B.get("estimable", {})
    reasons = []
    if fl is not None:
        reasons.append(f"largest Floquet exponent {fl:.4g} 1/s")
    if ben is not None:
        reasons.append(f"Benettin {ben:.4g} 1/s")
    if K:
        reasons.append(f"0-1 K {min(K):.2f}-{max(K):.2f}")
    zv, zhow = _zero_one_verdicts(B)
    if zv:
        groups = {}
        for c, v in zv.items():
            groups.setdefault(v, []).append(c)
        reasons.append(f"0-1 test ({zhow}): " + "; ".join(f"{v} in {', '.join(cs)}" for v, cs in groups.items()))
    zero_one_regular = bool(zv) and all(str(v).startswith("regular") for v in zv.values())
    not_est = [k for k, v in est.items() if not v]
    if not_est:
        reasons.append(f"post-transient Rosenstein not estimable for {', '.join(not_est)}")
    if div:
        reasons.append(f"exponential divergence in {', '.join(div)}")
    lam = fl if fl is not None else ben
    if lam is None:
        return {"class": "undecided", "reasons": reasons + ["no model-based exponent: a gap, not a vote"],
                "sentence": f"`{name}`: undecided — no model-based exponent could be computed, and the series "
                            "indicators alone cannot separate chaos from a slowly decaying transient."}
    if fl is not None and ben is not None and (fl < 0) != (ben < 0):
        return {"class": "undecided", "reasons": reasons + ["Floquet and Benettin disagree in sign"],
                "sentence": f"`{name}`: undecided — the Floquet exponent ({fl:.3g} 1/s) and Benettin's ({ben:.3g} "
                            "1/s) disagree in sign."}
    if name == "fe" and fl is not None:
        cls = "regular" if fl < 0 else "unstable"
        s = (f"`fe`: {cls} — Eq. (23) is linear in U with T-periodic coefficients, so it cannot be chaotic: every "
             f"trajectory's Lyapunov exponents are its Floquet exponents, the largest {fl:.4g} 1/s "
             f"(multipliers of size {math.exp(fl * B['floquet']['period']):.4g} per period)"
             + (", and all trajectories converge to the one periodic response" if fl < 0 else
                ": a parametric instability, the response grows without bound") + ".")
        return {"class": cls, "reasons": reasons, "sentence": s}
    if lam < 0:
        src = "its Floquet exponent around the periodic orbit" if fl is not None else "Benettin's exponent"
        s = (f"`{name}`: regular — nearby trajectories converge at {lam:.4g} 1/s ({src}), so the response settles "
             "on a stable periodic orbit" + (f"; the 0-1 test agrees (K ≤ {max(K):.2f})" if K and max(K) < 0.5 else
                                            "; the 0-1 test agrees (" + ", ".join(sorted(set(zv.values()))) + ")"
                                            if zero_one_regular else "") + ".")
        return {"class": "regular", "reasons": reasons, "sentence": s}
    if K and min(K) > 0.5 and div:
        return {"class": "chaotic", "reasons": reasons,
                "sentence": f"`{name}`: chaotic — the largest exponent is positive ({lam:.4g} 1/s), the 0-1 test "
                            f"gives K ≥ {min(K):.2f} and the divergence curves rise exponentially."}
    return {"class": "undecided", "reasons": reasons + ["positive exponent without the other signs of chaos"],
            "sentence": f"`{name}`: undecided — the largest exponent is positive ({lam:.4g} 1/s): the orbit is "
                        "unstable, but the 0-1 test and the divergence curves do not show chaos."}


def verdicts(S) -> str:
    """B["verdict"] for every backend and the short overall text (S["verdict"])."""
    names = list(S["backends"])
    for n in names:
        S["backends"][n]["verdict"] = backend_verdict(n, S["backends"][n])
    P = S.get("paper", {}).get("mle_rosenstein", {})
    parts = [f"The paper reports positive Rosenstein exponents (x {P.get('x')}, y {P.get('y')}, rz {P.get('rz')}, "
             f"combined {P.get('combined')} 1/s) and reads them as chaos."]
    parts += [S["backends"][n]["verdict"]["sentence"] for n in names]
    have = [n for n in names if _largest(S["backends"][n]) is not None]
    gaps = [n for n in names if n not in have]
    if have and all(_largest(S["backends"][n]) < 0 for n in have):
        parts.append("Every backend with a model-based exponent (" + ", ".join(have) + ") finds nearby trajectories "
                     "converging" + (f"; {', '.join(gaps)} gave none (a gap)" if gaps else "") + ".")
    elif gaps:
        parts.append(f"{', '.join(gaps)} gave no model-based exponent (a gap, not a vote).")
    ps = {n: [(k, r) for k, r in S["backends"][n].get("rosenstein_paper_style", {}).items()
              if r.get("mle") is not None and r["mle"] > 0] for n in names}
    ps = {n: v for n, v in ps.items() if v}
    if ps:
        rise = max(r["verdict_rise"] for v in ps.values() for _, r in v if r.get("verdict_rise") is not None)
        flagged = [f"{n} {k}" for n, v in ps.items() for k, r in v if r.get("exponential_divergence")]
        parts.append("Positive numbers like the paper's come back from Rosenstein on the whole record with the start "
                     f"transient kept ({', '.join(ps)}); where the divergence test judges them, their curves rise "
                     f"by at most {rise:.2g} e-folds"
                     + (", less than the one e-fold an exponential divergence needs: they follow the decay of the "
                        "transient, not a divergence." if not flagged else
                        f"; {', '.join(flagged)} pass the divergence test and need a closer look."))
    if S.get("clearance_map"):
        parts.append("With a clearance joint (fe, validation/robot_clearance.py): " + S["clearance_map"]["conclusion"])
    return " ".join(parts)


# ---------------------------------------------------------------------------- tables and figures
VHEAD = ["backend", "class", "Floquet λ1 [1/s]", "Benettin [1/s]", "Rosenstein after transient (x, y, rz, comb.)",
         "Rosenstein paper style (rise [e-folds])", "0-1 K (x, y, rz)", "surrogates (x)", "reasoning"]


def _ros_cell(B):
    out = []
    for k in KEYS:
        v = B.get("mle_rosenstein", {}).get(k)
        d = B.get("estimable_detail", {}).get(k, {})
        r = B.get("rosenstein", {}).get(k, {})
        if d and not d.get("estimable", True):
            out.append(f"{k}: {d.get('why', 'not estimable')}")
        else:
            out.append(f"{k}: {'—' if v is None else f'{v:.3g}'}"
                       + (" (divergence)" if r.get("exponential_divergence") else " (no divergence)"))
    return "; ".join(out)


def _ps_cell(B):
    R = B.get("rosenstein_paper_style", {})
    return "; ".join(f"{k}: {R[k]['mle']:.3g} ({R[k]['divergence_rise']:.2g})" if R[k]["mle"] is not None else f"{k}: —"
                     for k in KEYS if k in R)


def verdict_rows(S):
    rows = []
    for n, B in S["backends"].items():
        V = B.get("verdict", {})
        fl = B.get("floquet", {}).get("largest_exponent")
        sur = B.get("surrogate_x", {})
        rows.append([n, V.get("class", "—"), "—" if fl is None else f"{fl:.4g}",
                     "—" if B.get("mle_model") is None else f"{B['mle_model']:.4g}", _ros_cell(B), _ps_cell(B),
                     ", ".join("—" if v is None else f"{v:.2f}" for v in B.get("zero_one_K", {}).values()),
                     (f"p = {sur['p_value']:.2f}, {'rejected' if sur['rejected'] else 'not rejected'}" if sur else "—"),
                     V.get("sentence", "")])
    return rows


def sections(S) -> list:
    """The indicators in full, as :mod:`.page` blocks (rendered there as Markdown and HTML): the
    verdict table, the Floquet exponents, fe's stability map, Fig. 5 computed, Rosenstein's
    sensitivity to its settings."""
    from .page import Heading, Para, Table
    return [Heading("Verdict per backend"),
            Para("Floquet: the largest exponent of the period map (fe exact, others by finite differences around the "
                 "orbit). Rosenstein paper style: the whole record, transient kept, with the fitted line's rise."),
            Table(VHEAD, verdict_rows(S))] + _floquet(S) + _stability(S) + fig5_blocks(S) + parts_blocks(S) + sensitivity_blocks(S)


def parts_blocks(S) -> list:
    """Fig. 5 over a fixed window and the assumptions table: the report parts of
    :mod:`.fig5_window` and :mod:`.assumptions` as :mod:`.page` blocks."""
    from . import assumptions, fig5_window
    from .page import Heading, Items, Para, Table
    make = {"heading": Heading, "para": Para, "items": Items, "table": Table}
    from . import robot_clearance
    return [make[p[0]](*p[1:]) for p in fig5_window.parts(S) + assumptions.parts(S) + robot_clearance.parts(S)]


def _floquet(S):
    from .page import Heading, Table
    rows = []
    for n, B in S["backends"].items():
        F = B.get("floquet", {})
        if F.get("largest_exponent") is None:
            rows.append([n, "—", "", "", F.get("error", "not computed"), ""])
            continue
        rows.append([n, F["method"], f"{F['period']:.4g}", str(F["n_steps"]), ", ".join(f"{e:.4g}" for e in F["exponents"]),
                     ", ".join(f"{f:.4g}" for f in F["frequencies_hz"][:6])])
    return [Heading("Floquet exponents"),
            Table(["backend", "method", "period [s]", "steps", "exponents [1/s] (first 10)", "frequencies [Hz]"], rows)]


def _stability(S):
    from .page import Heading, Para
    st = S.get("stability")
    if not st:
        return []
    L = [Heading("Stability map (fe)"), Para(
         f"Largest Floquet exponent over R = {st['radii'][0]:g}–{st['radii'][-1]:g} m × ω = {st['omegas'][0]:g}–"
         f"{st['omegas'][-1]:g} rad/s ({len(st['radii'])} × {len(st['omegas'])}, {st['wall_s']:.0f} s on "
         f"{st['jobs']} job(s)): maximum {st['max_exponent']:.4g} 1/s at R = {st['argmax']['radius']:.3g} m, "
         f"ω = {st['argmax']['omega']:.4g} rad/s; {st['n_tongue_cells']} cells with a positive exponent "
         "(parametric-instability tongues).")]
    c = st.get("closure")
    if c:
        if c.get("closing_scale"):
            L.append(Para(
                f"With the damping cut to {c['scale_low']:g}× (ζ1 = {c['zeta1_low']:.3%}) the principal tongue at "
                f"R = {c['radius']:g} m opens near ω = {c['omega_peak']:.3f} rad/s (exponent "
                f"{c['exponent_at_low_damping']:.3g} 1/s); it closes at {c['closing_scale']:.3g}× the model's "
                f"damping, ζ1 = {c['zeta1_closing']:.3%} (the model has {c['zeta1_model']:.2%}; there the exponent "
                f"is {c['exponent_at_model_damping']:.3g} 1/s)."))
        elif c.get("note"):
            L.append(Para(c["note"]))
    return L


def fig_paper_style(ros_paper, out, save, Figure):
    from ..analysis.figures import divergence_plot
    paths = []
    for name, ros in ros_paper.items():
        fig = Figure(figsize=(12, 3.5), layout="constrained")
        ax = fig.subplots(1, 4)
        for k, (key, r) in enumerate(ros.items()):
            divergence_plot(r, ax=ax[k], title=f"{key}: {r.mle:.3g} 1/s, rise {r.divergence_rise:.2g}")
        fig.suptitle(f"{name}: Rosenstein on the whole record, transient kept (the paper's analysis)")
        paths.append(save(fig, out, f"divergence_paper_style_{name}"))
    return paths


def fig_stability(S, out, save, Figure):
    st = S.get("stability")
    if not st:
        return []
    E = np.array(st["largest_exponent"], float)
    fig = Figure(figsize=(7, 4.5), layout="constrained")
    ax = fig.subplots()
    R, W = np.array(st["radii"]), np.array(st["omegas"])
    pc = ax.pcolormesh(W, R, E, shading="nearest", cmap="viridis")
    fig.colorbar(pc, ax=ax, label="largest Floquet exponent [1/s]")
    if (E > 0).any():
        ax.contour(W, R, E, levels=[0.0], colors="r")
        ii, jj = np.nonzero(E > 0)
        ax.plot(W[jj], R[ii], "r+", label="tongue (exponent > 0)")
        ax.legend(loc="upper left")
    ax.set_xscale("log")
    ax.set_xlabel("ω [rad/s]")
    ax.set_ylabel("R [m]")
    ax.set_title("fe: stability map (parametric-instability tongues in red)")
    return [save(fig, out, "stability_map_fe")]


# ---------------------------------------------------------------------------- Rosenstein sensitivity
SENSITIVITY = {
    "embedding dimension": [("dim", d) for d in (2, 3, 5, 8)],
    "delay [samples]": [("delay", d) for d in (1, 5, 20, 50)],
    "fit window [s]": [("fit_range", r) for r in ((0.0, 0.5), (0.2, 1.0), (0.5, 2.0), (1.0, 4.0))],
    "record length [s]": [("length", L) for L in (10.0, 20.0, None)],
    "transient cut [s]": [("cut", c) for c in (0.0, 2.0, 5.0, 10.0, 20.0)],
    "sampling step [s]": [("step", k) for k in (1, 2, 5)],
}


def rosenstein_sensitivity(ds, *, channel: str = "x", t_transient: float = 10.0, quick: bool = False,
                           cache: dict | None = None) -> list[dict]:
    """Rosenstein's slope on one channel with one setting varied at a time from the automatic
    choice after ``t_transient``: embedding dimension, delay, fit window, record length (after
    the cut), transient cut, sampling step. Each row: the setting, the slope, the fitted rise
    [e-folds], the divergence verdict and whether the estimate is estimable at all. Settings the
    estimator refuses (too short a record for them) are rows with the reason. The rows that
    embed the same series the same way (the fit windows, the automatic choice repeated) share
    one divergence curve (``lyapunov_rosenstein``'s ``cache``; pass one to share it with other
    estimates on the same record)."""
    from ..analysis import lyapunov_rosenstein
    t = ds.time.values
    dt = float(t[1] - t[0])
    cache = {} if cache is None else cache
    rows = []
    for group, items in SENSITIVITY.items():
        for key, val in (items[:2] if quick else items):
            cut, length, step, kw = t_transient, None, 1, {}
            if key == "cut":
                cut = val
            elif key == "length":
                length = val
            elif key == "step":
                step = val
            else:
                kw[key] = val
            x = ds[channel].values[t >= cut - 1e-9]
            if length is not None:
                x = x[: int(round(length / dt)) + 1]
            x = x[::step]
            row = {"parameter": group, "value": list(val) if isinstance(val, tuple) else
                   ("whole" if val is None else (dt * val if key == "step" else val)), "channel": channel}
            try:
                r = lyapunov_rosenstein(x, dt * step, cache=cache, **kw)
            except FlexchaosError as exc:   # the estimator's refusal (e.g. too few points) is a row, not a crash
                row.update(mle=None, rise=None, exponential_divergence=None, estimable=None, error=str(exc))
                rows.append(row)
                continue
            e = estimable(r, x)
            row.update(mle=_f(r.mle), rise=_f(r.verdict_rise), exponential_divergence=bool(r.exponential_divergence),
                       estimable=e["estimable"], why=e.get("why"), dim=r.embedding_dimension, delay=r.delay)
            rows.append(row)
    return rows


def sensitivity_blocks(S) -> list:
    from .page import Heading, Para, Table
    L = []
    for n, B in S["backends"].items():
        rows = B.get("rosenstein_sensitivity")
        if not rows:
            continue
        if not L:
            L = [Heading("Rosenstein's slope: how it moves with the settings"),
                 Para("One setting varied at a time from the automatic choice after the transient (channel x). A slope "
                      "means something only where the fitted line rises by at least one e-fold.")]
        body = []
        for r in rows:
            if r.get("error"):
                body.append([r["parameter"], str(r["value"]), "—", "—", "—", r["error"][:80]])
                continue
            body.append([r["parameter"], str(r["value"]), f"{r['mle']:.3g}", f"{r['rise']:.2g}",
                         "yes" if r["exponential_divergence"] else "no",
                         "yes" if r["estimable"] else r.get("why") or "no"])
        L += [Para(f"`{n}`"), Table(["parameter", "value", "slope [1/s]", "rise [e-folds]", "divergence", "estimable"],
                                    body)]
        mles = [r["mle"] for r in rows if r.get("mle") is not None]
        rises = [r["rise"] for r in rows if r.get("rise") is not None]
        if mles:
            L.append(Para(f"Slopes from {min(mles):.3g} to {max(mles):.3g} 1/s "
                          f"({sum(m > 0 for m in mles)} positive of {len(mles)}); largest rise {max(rises):.2g} e-folds."))
    return L


# ---------------------------------------------------------------------------- Fig. 5, computed
def fig5_computed(S, sim, model_ref, model_hash, radii, omegas, n_poses: int, gs_sim=None) -> dict:
    """f1 against R (at the model's ω) and against ω (at the model's R), computed three ways: the
    mean over frozen poses along the circle (motors locked: no ω dependence at all), the Floquet
    frequency of the leading pair (phase tracked through the period: the frequency the moving
    structure actually rings at), and the same with geometric stiffness from gravity and the
    inertial axial loads (which do depend on ω). S["fig5"]."""
    from ..backends.fe.floquet import largest_exponent
    from . import tasks
    traj = sim.model.trajectory

    def floq(s, R, w):
        return largest_exponent(s, radius=R, omega=w, track_frequency=True)["frequency_tracked_hz"]

    def frozen(R):
        return tasks.f1_along_trajectory({"backend": "fe", "model": model_ref, "model_hash": model_hash,
                                          "radius": float(R), "n_poses": int(n_poses)}, 0)["f1_mean"]

    out = {"radius_default": traj.radius, "omega_default": traj.omega, "radii": [float(r) for r in radii],
           "omegas": [float(w) for w in omegas]}
    out["vs_R"] = {"frozen_mean": [frozen(R) for R in radii], "floquet": [floq(sim, float(R), None) for R in radii]}
    f0 = frozen(traj.radius)
    out["vs_omega"] = {"frozen_mean": [f0] * len(omegas), "floquet": [floq(sim, None, float(w)) for w in omegas]}
    if gs_sim is not None:
        out["vs_R"]["floquet_geometric"] = [floq(gs_sim, float(R), None) for R in radii]
        out["vs_omega"]["floquet_geometric"] = [floq(gs_sim, None, float(w)) for w in omegas]
    S["fig5"] = out
    return out


def _trend(v):
    v = [x for x in v if x is not None]
    if len(v) < 2:
        return "—"
    d = v[-1] - v[0]
    if abs(d) < 5e-5:
        return f"stays at {v[0]:.4f} Hz (change {d:+.1e} Hz)"
    return f"{'rises' if d > 0 else 'falls'} by {abs(d):.4f} Hz ({v[0]:.4f} → {v[-1]:.4f} Hz)"


def fig5_blocks(S) -> list:
    from .page import Heading, Para
    F = S.get("fig5")
    if not F:
        return []
    a, b = F["vs_R"], F["vs_omega"]
    up = a["frozen_mean"][-1] > a["frozen_mean"][0]
    return [Heading("Fig. 5, computed (fe)"), Para(
            f"f1 against R (ω = {F['omega_default']:.4g} rad/s): the frozen-pose mean {_trend(a['frozen_mean'])}; "
            f"the Floquet frequency {_trend(a['floquet'])}"
            + (f"; with geometric stiffness {_trend(a['floquet_geometric'])}" if "floquet_geometric" in a else "") + "."),
            Para(f"f1 against ω (R = {F['radius_default']:.4g} m): frozen poses cannot depend on ω "
            f"({b['frozen_mean'][0]:.4f} Hz); the Floquet frequency {_trend(b['floquet'])}"
            + (f"; with geometric stiffness {_trend(b['floquet_geometric'])}" if "floquet_geometric" in b else "") + "."),
            Para("The paper says f1 decreases with R and shows a downward trend with ω. Here f1 "
            + ("rises" if up else "falls") + " with R" + (", the opposite, " if up else " as in the paper, ")
            + "and the motion itself moves it by the amounts above. Whether a fixed averaging window, the compliance "
            "in joints and drives or end-heavy members (none printed in the paper) could give the paper's trend: "
            "the next section and the assumptions table.")]


def fig_fig5(S, out, save, Figure):
    F = S.get("fig5")
    if not F:
        return []
    fig = Figure(figsize=(11, 3.8), layout="constrained")
    ax = fig.subplots(1, 2)
    for a, (key, x, lab) in zip(ax, (("vs_R", F["radii"], "R [m]"), ("vs_omega", F["omegas"], "ω [rad/s]"))):
        d = F[key]
        a.plot(x, d["frozen_mean"], "o-", label="frozen poses, mean over the circle")
        a.plot(x, d["floquet"], "s-", label="Floquet frequency (moving structure)")
        if "floquet_geometric" in d:
            a.plot(x, d["floquet_geometric"], "^-", label="Floquet, with geometric stiffness")
        a.set_xlabel(lab)
        a.set_ylabel("f1 [Hz]")
    ax[0].set_title("Fig. 5a computed")
    ax[1].set_title("Fig. 5b computed")
    ax[1].legend(fontsize=8)
    return [save(fig, out, "fig5_computed_fe")]
