"""How much the conclusions depend on what the paper leaves out (issue 12, part 5).

The paper prints no damping, no cross-sections and no joint compliance. The model fits one
section stiffness factor to f1 = 6.84 Hz (members 14× softer than solid bars of their area) and
spreads the mass uniformly. :func:`assumptions_table` runs fe on variants of the model, each
changing one of these, and reports per variant the first four frequencies at the test pose, the
RMS of the wrist's elastic response after the transient at the paper's settings, and the largest
Floquet exponent (the exact monodromy, ``FESimulator.floquet``):

* damping ratio ζ = 0.5, 1, 2 (the model), 5 % (the Rayleigh anchors unchanged);
* the compliance in the member sections (the model) or in torsional springs at the motors and
  the motor-held joints (:data:`SPRING_JOINTS`), the sections then solid squares (c = 1) and the
  one spring stiffness fitted to 6.84 Hz as the section factor is (``calibrate``);
* uniform mass (the model) or the quadratic line density that gives each member its Table 2
  inertia (``mass_distribution: match_inertia`` where reachable), the section factor re-fitted to
  6.84 Hz.

Only fe builds the spring and mass variants (exudyn and mujoco refuse them, ``docs/assumptions.md``).
The report shows it through its assumptions section (validation/report/sections/assumptions.py) and :func:`parts`."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ...backends import create
from ...models.schema import INERTIA_RATIO_RANGE
from ..calibration import calibrate, with_parameter

CHANNELS = ("x", "y", "rz")
ZETAS = (0.005, 0.01, 0.02, 0.05)
# where the compliance goes in the spring variant: the drives of DH joints 2 and 3 (the two motors
# at the shoulder) and DH joints 4 and 5, rigid in the plane but held by their motors; the bell
# crank is one part and the pins rotate freely
SPRING_JOINTS = ("left_motor", "right_motor", "forearm_root", "wrist_joint")
SOLID_SECTIONS = 1.0            # c of the spring variant: solid squares of the members' areas
START_SPRING = 1.0e4            # N m/rad: a starting value only; the calibration replaces it


@dataclass
class Variant:
    key: str
    label: str
    change: str                  # what differs from the model, in words
    model: object
    params: dict


def inertia_table(model) -> list[dict]:
    """Per member with a printed inertia: m L²/12, the printed value, their ratio, and the β of
    ``match_inertia`` (None where the ratio is out of reach)."""
    rows = []
    for m in model.members:
        if m.inertia is None or m.mass is None:
            continue
        r = m.inertia_ratio
        ok = INERTIA_RATIO_RANGE[0] <= r <= INERTIA_RATIO_RANGE[1]
        rows.append({"member": m.name, "uniform": m.mass * m.length ** 2 / 12, "table2": m.inertia, "ratio": r,
                     "beta": 3.75 * (r - 1.0) if ok else None})
    return rows


def variants(model, *, target_hz: float | None = None, keys=None) -> list[Variant]:
    """The model and its variants (calibrated where the compliance or the mass moves); only those
    named in ``keys`` if given."""
    want = (lambda k: True) if keys is None else (lambda k: k in keys)
    zeta0 = model.damping.ratio
    c0 = model.sections.stiffness_factor
    out = [Variant("model", "the model", f"ζ = {zeta0:g}, compliance in the sections (c = {c0:.4g}), uniform mass",
                   model, {"zeta": zeta0, "stiffness_factor": c0})]
    for z in ZETAS:
        if (zeta0 is not None and abs(z - zeta0) < 1e-12) or not want(f"zeta_{z:g}"):
            continue
        out.append(Variant(f"zeta_{z:g}", f"ζ = {100 * z:g} %", f"damping ratio {z:g} at the same anchors",
                           model.with_updates(damping={"ratio": z}), {"zeta": z, "stiffness_factor": c0}))
    names = [j.name for j in model.linkage.joints]
    if want("springs") and all(n in names for n in SPRING_JOINTS):
        data = model.model_dump()
        for j in data["linkage"]["joints"]:
            if j["name"] in SPRING_JOINTS:
                j["torsional_stiffness"] = START_SPRING
        data["sections"]["stiffness_factor"] = SOLID_SECTIONS
        springs = type(model).model_validate(data)
        cal = calibrate(springs, target_hz=target_hz, parameter="torsional_stiffness", rtol=1e-8)
        out.append(Variant("springs", "compliance in joint springs",
                           f"sections solid (c = {SOLID_SECTIONS:g}); torsional springs k = {cal.value:.4g} N m/rad "
                           f"at {', '.join(SPRING_JOINTS)} (fitted to f1 = {cal.target_hz:g} Hz)",
                           cal.apply(springs), {"zeta": zeta0, "stiffness_factor": SOLID_SECTIONS,
                                                "torsional_stiffness": cal.value, "calibration_hz": cal.result_hz}))
    data = model.model_dump()
    moved, kept = [], []
    for m in data["members"]:
        mm = model.member(m["name"])
        if mm.inertia is None or mm.mass is None:
            continue
        if INERTIA_RATIO_RANGE[0] <= mm.inertia_ratio <= INERTIA_RATIO_RANGE[1]:
            m["mass_distribution"] = "match_inertia"
            moved.append(mm.name)
        else:
            kept.append(f"{mm.name} ({mm.inertia_ratio:.3g} x uniform, out of reach)")
    if moved and want("mass"):
        massive = type(model).model_validate(data)
        f1_before = float(create("fe", massive).modes(n=1).frequency_hz[0])
        cal = calibrate(massive, target_hz=target_hz, parameter="stiffness_factor", rtol=1e-8)
        out.append(Variant("mass", "Table 2 mass distribution",
                           f"members {', '.join(moved)} with their Table 2 inertias (match_inertia)"
                           + (f"; uniform: {', '.join(kept)}" if kept else "")
                           + f"; f1 {f1_before:.4f} Hz before, c re-fitted to {cal.value:.4g}",
                           cal.apply(massive), {"zeta": zeta0, "stiffness_factor": cal.value,
                                                "f1_before_refit": f1_before, "moved": moved, "kept_uniform": kept,
                                                "calibration_hz": cal.result_hz}))
    return [v for v in out if want(v.key)]


def evaluate(v: Variant, *, t_end: float, t_transient: float, n_modes: int = 4) -> dict:
    """f1..f4 at the test pose, RMS of x, y, rz after ``t_transient`` of a run of ``t_end`` at
    the model's R, ω and dt, and fe's largest Floquet exponent (exact monodromy)."""
    sim = create("fe", v.model)
    f = [float(x) for x in sim.modes(n=n_modes).frequency_hz.values]
    ds = sim.simulate(t_end=t_end)
    d = ds.sel(time=slice(t_transient, None))
    rms = {c: float(np.sqrt(np.mean(d[c].values ** 2))) for c in CHANNELS}
    fl, trail = converged_floquet(sim)
    return {"key": v.key, "label": v.label, "change": v.change, "params": v.params, "frequencies_hz": f,
            "rms": rms, "largest_exponent": float(fl.largest_exponent),
            "exponents": [float(e) for e in fl.exponents[:4]], "floquet_dt": fl.period / fl.n_steps,
            "floquet_trail": trail, "model_hash": v.model.hash}


FLOQUET_DTS = (1e-3, 5e-4, 2.5e-4, 1.25e-4)
FLOQUET_RTOL = 0.01


def converged_floquet(sim, dts=FLOQUET_DTS, rtol=FLOQUET_RTOL):
    """fe's Floquet analysis at halved steps until the largest exponent moves by less than
    ``rtol`` between two steps; (result at the last step, [(dt, largest exponent), ...]).

    Needed because average-acceleration Newmark leaves modes with |hλ| ≫ 1 almost undamped
    (|R| → 1): with stiffer sections (the spring variant's solid members) such modes give
    spurious multipliers at dt = 1e-3 s that the model's own sections do not."""
    trail, prev, res = [], None, None
    for dt in dts:
        res = sim.floquet(dt=dt)
        lam = float(res.largest_exponent)
        trail.append((res.period / res.n_steps, lam))
        if prev is not None and abs(lam - prev) <= rtol * abs(lam):
            break
        prev = lam
    return res, trail


STRUCTURAL = ("model", "springs", "mass")      # the variants whose f1 along the circle can differ


def assumptions_table(model, *, t_end: float, t_transient: float, keys=None, radii=None, n_poses: int = 8,
                      timer=None) -> dict:
    """The variants (all, or those in ``keys``) evaluated (:func:`evaluate`); with ``radii``, also
    the mean f1 over one revolution of the structural variants against R (Fig. 5a's quantity).
    ``{"rows", "settings", "inertia", "f1_vs_R"}``."""
    rows, f1R = [], []
    ctx = timer or (lambda label: _Null())
    for v in variants(model, keys=keys):
        with ctx(f"fe: assumptions table, {v.label}"):
            rows.append(evaluate(v, t_end=t_end, t_transient=t_transient))
            if radii is not None and v.key in STRUCTURAL:
                from ..report.tasks import f1_on_circle
                sim = create("fe", v.model)
                f1R.append({"key": v.key, "label": v.label,
                            "f1_mean": [float(np.mean(f1_on_circle(sim, float(R), n_poses))) for R in radii]})
    traj = model.trajectory
    return {"rows": rows, "inertia": inertia_table(model),
            "f1_vs_R": {"radii": [float(r) for r in radii], "n_poses": int(n_poses), "rows": f1R} if f1R else None,
            "settings": {"backend": "fe", "t_end": t_end, "t_transient": t_transient, "dt": model.solver.dt,
                         "radius": getattr(traj, "radius", None), "omega": getattr(traj, "omega", None),
                         "variants": "all" if keys is None else list(keys)}}


class _Null:
    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return False


VARIANT_HEAD = ["variant", "f1 [Hz]", "f2 [Hz]", "f3 [Hz]", "f4 [Hz]", "RMS x [m]", "RMS y [m]", "RMS rz [rad]",
                "largest Floquet exponent [1/s]", "Floquet dt [s]"]


def parts(S) -> list:
    """The table as report parts (empty without a table): the variants, what each changes,
    the reading, and Table 2's inertias against uniform bars."""
    T = S.get("assumptions") if isinstance(S, dict) and "rows" not in S else S
    if not T:
        return []
    s = T["settings"]
    out = [_H("How much the conclusions depend on what the paper leaves out (fe)"),
           _P(f"First four frequencies at the test pose; RMS of the wrist's elastic response after {s['t_transient']:g} s "
                f"of a {s['t_end']:g} s run at R = {s['radius']:g} m, ω = {s['omega']:.4g} rad/s, dt = {s['dt']:g} s; the "
                "largest Floquet exponent (exact monodromy of the Newmark scheme, the step halved from 1e-3 s until the "
                f"exponent moves by less than {100 * FLOQUET_RTOL:g} %). exudyn and mujoco refuse the spring and mass "
                "variants (docs/assumptions.md).")]
    keys = s.get("variants")
    if keys != "all" and T.get("preset"):
        out.append(_P(f"The {T['preset']} preset computes "
                        + ("the model only" if list(keys) == ["model"] else "the model and the two structural variants"
                           if set(keys) == set(STRUCTURAL) else "the variants " + ", ".join(keys))
                        + "; `--preset paper` computes every variant (the damping ratios 0.5, 1 and 5 % too)."))
    rows = []
    for r in T["rows"]:
        f = list(r["frequencies_hz"]) + [float("nan")] * (4 - len(r["frequencies_hz"]))
        rows.append([r["label"], *(f"{x:.3f}" for x in f[:4]), *(f"{r['rms'][c]:.3e}" for c in CHANNELS),
                     f"{r['largest_exponent']:.4f}", f"{r['floquet_dt']:.3g}"])
    out.append(_T(VARIANT_HEAD, rows))
    out.append(_I([f"{r['label']}: {r['change']}"
                      + ("; Floquet " + ", ".join(f"{lam:.4f} at {dt:.3g} s" for dt, lam in r["floquet_trail"])
                         if len(r["floquet_trail"]) > 1 else "") for r in T["rows"]]))
    text = _reading(T)
    if text:
        out.append(_P(text))
    inertia = T.get("inertia") or []
    if inertia:
        out.append(_P("Table 2's centroidal inertias against uniform bars (m L²/12); `match_inertia` takes "
                        "ρA ∝ 1 + β(ξ² − 1/3), reachable for ratios 0.6 to 1.8:"))
        out.append(_T(["member", "m L²/12 [kg m²]", "Table 2 [kg m²]", "ratio", "β"],
                         [[r["member"], f"{r['uniform']:.4g}", f"{r['table2']:.4g}", f"{r['ratio']:.3f}",
                           "out of reach" if r["beta"] is None else f"{r['beta']:.3f}"] for r in inertia]))
    return out


def _reading(T) -> str:
    """One paragraph from the numbers: how far each assumption moves the answers."""
    import math
    rows = {r["key"]: r for r in T["rows"]}
    base = rows.get("model")
    if base is None:
        return ""
    lam = [r["largest_exponent"] for r in T["rows"]]
    modal = [-r["params"]["zeta"] * 2 * math.pi * r["frequencies_hz"][0] for r in T["rows"]]
    dev = max(abs(a / b - 1) for a, b in zip(lam, modal))
    out = [(f"The largest Floquet exponent is negative in every variant ({max(lam):.3f} 1/s at most) and within "
            f"{100 * dev:.2g} % of −ζ·2π·f1 in each" if max(lam) < 0 else
            "The largest Floquet exponent is positive in " + ", ".join(r["label"] for r in T["rows"]
                                                                       if r["largest_exponent"] >= 0))]
    z = sorted([r for r in T["rows"] if r["key"].startswith("zeta_") or r["key"] == "model"],
               key=lambda r: r["params"]["zeta"])
    if len(z) > 1:
        spread = max(abs(r["rms"][c] / base["rms"][c] - 1) for r in z for c in CHANNELS if base["rms"][c] > 0)
        out.append(f"from ζ = {100 * z[0]['params']['zeta']:g} % to {100 * z[-1]['params']['zeta']:g} % it goes from "
                   f"{z[0]['largest_exponent']:.3f} to {z[-1]['largest_exponent']:.3f} 1/s while the RMS moves by "
                   f"{100 * spread:.2g} % at most (the steady response is forced far below f1)")
    for key in ("springs", "mass"):
        r = rows.get(key)
        if r is None:
            continue
        rel = {c: r["rms"][c] / base["rms"][c] for c in CHANNELS if base["rms"][c] > 0}
        out.append(f"with the {r['label']} f2 is {r['frequencies_hz'][1]:.2f} Hz (model "
                   f"{base['frequencies_hz'][1]:.2f}), f4 {r['frequencies_hz'][3]:.1f} Hz (model "
                   f"{base['frequencies_hz'][3]:.1f}), the RMS {', '.join(f'{rel[c]:.2f}x' for c in rel)} the model's "
                   f"in {', '.join(rel)}")
    tail = (" Where compliance and mass sit changes the higher frequencies and the size of the response, not the "
            "class: with the rigid motion prescribed the equation stays linear and periodic, and the damping sets "
            "the exponent." if max(lam) < 0 else "")
    return "; ".join(out) + "." + tail


# report parts: ("heading", text) / ("para", text) / ("table", head, rows) / ("items", [text]); the
# report renders them (as page blocks)
def _H(text):
    return ("heading", text)


def _P(text):
    return ("para", text)


def _T(head, rows):
    return ("table", list(head), [list(r) for r in rows])


def _I(items):
    return ("items", list(items))
