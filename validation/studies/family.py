"""Conformance on a generated family of mechanisms (issue 11): models nobody tuned a backend for.

``generate(seed, n)`` draws mechanisms in the model format (validated like any model file):

* ``crank_rocker``: a Grashof four-bar whose crank turns at constant speed, minimum transmission
  angle 30-60 deg; ``near_toggle``: the same with 8-15 deg;
* ``double_rocker``: a non-Grashof four-bar (no link turns fully: frozen poses only);
* ``slider_crank``: a flexible crank and rod driving a slider block on the x axis (output: the
  rod's midpoint);
* ``serial_arm``: 1-3 flexible links joined rigidly at fixed angles, turned by one motor.

All links are round steel rods (diameter drawn per mechanism), with 2 % Rayleigh damping at
the first and third frequencies at the test pose. ``check_mechanism`` runs every requested backend
on one mechanism: frozen-pose frequencies at three poses (fe vs exudyn within 0.5 %, mujoco
within 3 %), delivered damping of the first three modes within 10 % of the model's, and the
response RMS of x, y, rz against exudyn (fe 5 %, mujoco 10 %) when the run stays in the linear
regime (peak elastic deflection below 0.5 % of the output link's length; larger runs are
reported with the reason). ``flexchaos study family`` prints the table."""

from __future__ import annotations

import math
import time

import numpy as np

from ...errors import FlexchaosError
from ...models.loader import validate_model
from ..tolerances import TOLERANCES

KINDS = ("crank_rocker", "near_toggle", "double_rocker", "slider_crank", "serial_arm")
STEEL = {"name": "steel", "youngs_modulus": 2.0e11, "density": 7850.0, "poisson": 0.3}
LINEAR_LIMIT = 0.005     # peak elastic deflection / output link length of the linear regime
#: backend label -> (registry name, options)
VARIANTS = {"fe": ("fe", {}), "fe+gs": ("fe", {"geometric_stiffness": True}),
            "exudyn": ("exudyn", {}), "mujoco": ("mujoco", {}), "mujoco-rod": ("mujoco", {"approximation": "rod"}),
            "mujoco+axial": ("mujoco", {"axial": True})}


def _rod(name, length, d, elements, note):
    A, I = math.pi * d * d / 4, math.pi * d**4 / 64
    return {"name": name, "length": round(length, 6), "area": A, "second_moment": I, "elements": elements,
            "source": f"round steel rod d = {d * 1e3:.3g} mm (A = pi d^2/4, I = pi d^4/64); {note}"}


def transmission_range(a, b, c, d):
    """(min, max) transmission angle [deg] of a crank-rocker (crank a, coupler b, rocker c, ground d)."""
    def mu(x):
        return math.degrees(math.acos(max(-1.0, min(1.0, (b * b + c * c - x * x) / (2 * b * c)))))
    return mu(d - a), mu(d + a)


def _four_bar_point(a, b, c, d, theta, branch=1.0):
    """Coupler-rocker pin C at crank angle theta (open branch: above the line B-D), or None."""
    B = np.array([a * math.cos(theta), a * math.sin(theta)])
    D = np.array([d, 0.0])
    e = D - B
    L = float(np.hypot(*e))
    if L > b + c or L < abs(b - c):
        return None
    x = (b * b - c * c + L * L) / (2 * L)
    h = math.sqrt(max(b * b - x * x, 0.0))
    n = np.array([-e[1], e[0]]) / L
    return B, B + x * e / L + branch * h * n


def _damping(f1, f3):
    return {"type": "rayleigh", "ratio": 0.02, "frequencies_hz": [round(f1, 4), round(f3, 4)],
            "reason": "assumed 2 % at the first and third frequencies at the test pose (a typical structural value)"}


def four_bar(name, a, b, c, d, rod_d, omega, *, kind="crank_rocker", theta0=0.0, gravity=True, f13=(1.0, 10.0),
             t_end=None):
    """A four-bar in the model format: crank a (motor at O), coupler b, rocker c (pivot D at (d, 0);
    last member: its end is the output point)."""
    B, C = _four_bar_point(a, b, c, d, theta0)
    ang = {"crank": math.degrees(theta0), "coupler": math.degrees(math.atan2(*(C - B)[::-1])),
           "rocker": math.degrees(math.atan2(C[1], C[0] - d))}
    lo, hi = transmission_range(a, b, c, d)
    n_el = {k: max(2, round(v / 0.1)) for k, v in (("crank", a), ("coupler", b), ("rocker", c))}
    data = {
        "name": name,
        "description": f"generated {kind}: crank {a:.3g} m, coupler {b:.3g} m, rocker {c:.3g} m, ground {d:.3g} m, "
                       f"steel rods of {rod_d * 1e3:.3g} mm; transmission angle {lo:.1f} to {hi:.1f} deg",
        "material": STEEL,
        "members": [_rod("crank", a, rod_d, n_el["crank"], "crank, clamped to the motor"),
                    _rod("coupler", b, rod_d, n_el["coupler"], "coupler"),
                    _rod("rocker", c, rod_d, n_el["rocker"], "rocker (last member: its end is the output point)")],
        "linkage": {"plane": "xy", "ground_points": {"O": [0.0, 0.0], "D": [round(d, 6), 0.0]},
                    "joints": [{"name": "crank_motor", "type": "motor", "ground": "O", "a": "crank.start"},
                               {"name": "crank_pin", "type": "pin", "a": "coupler.start", "b": "crank.end"},
                               {"name": "rocker_pin", "type": "pin", "a": "rocker.end", "b": "coupler.end"},
                               {"name": "rocker_pivot", "type": "ground_pin", "ground": "D", "a": "rocker.start"}],
                    "assembly_deg": {k: round(v, 3) for k, v in ang.items()}},
        "bearings": {"mass_per_hinge": 0.0, "reason": "bare pins: the rods' own mass only"},
        "gravity": [0.0, -9.81 if gravity else 0.0, 0.0],
        "damping": _damping(*f13),
        "test_pose": {"pose": {"motors_deg": {"crank_motor": round(math.degrees(theta0), 6)}}},
        "trajectory": {"type": "motor", "motor": "crank_motor", "kind": "constant_speed", "omega": omega,
                       "t_end": t_end or 2 * math.pi / max(omega, 1e-9)},
        "solver": {"method": "newmark", "dt": 1e-3},
    }
    return data


def slider_crank(name, a, b, rod_d, omega, *, f13=(1.0, 10.0), t_end=None):
    """A flexible crank a and rod b (two halves joined in line: the midpoint is the output point)
    driving a slider block of half the rod's mass on the x axis."""
    rhoA = STEEL["density"] * math.pi * rod_d**2 / 4
    n_el = max(2, round(b / 2 / 0.1))
    return {
        "name": name,
        "description": f"generated slider_crank: crank {a:.3g} m, rod {b:.3g} m, steel rods of {rod_d * 1e3:.3g} mm",
        "material": STEEL,
        "members": [_rod("crank", a, rod_d, max(2, round(a / 0.1)), "crank, clamped to the motor"),
                    _rod("rod_b", b / 2, rod_d, n_el, "rod, midpoint to slider"),
                    _rod("rod_a", b / 2, rod_d, n_el, "rod, crank pin to midpoint (last member: the output point)")],
        "linkage": {"plane": "xy", "ground_points": {"O": [0.0, 0.0]},
                    "joints": [{"name": "crank_motor", "type": "motor", "ground": "O", "a": "crank.start"},
                               {"name": "crank_pin", "type": "pin", "a": "rod_a.start", "b": "crank.end"},
                               {"name": "rod_mid", "type": "rigid", "a": "rod_a.end", "b": "rod_b.start", "angle_deg": 0.0},
                               {"name": "slider", "type": "slider", "ground": "O", "a": "rod_b.end", "axis_deg": 0.0,
                                "bearing_mass": round(rhoA * b / 2, 8)}],
                    "assembly_deg": {"crank": 90.0, "rod_a": -math.degrees(math.asin(a / b))}},
        "bearings": {"mass_per_hinge": 0.0, "reason": "bare pins; the slider block (half the rod's mass, assumed) only"},
        "gravity": [0.0, 0.0, 0.0],
        "damping": _damping(*f13),
        "test_pose": {"pose": {"motors_deg": {"crank_motor": 90.0}}},
        "trajectory": {"type": "motor", "motor": "crank_motor", "kind": "constant_speed", "omega": omega,
                       "t_end": t_end or 2 * math.pi / omega},
        "solver": {"method": "newmark", "dt": 1e-3},
    }


def serial_arm(name, lengths, angles_deg, rod_d, omega, *, f13=(1.0, 10.0), t_end=None):
    """1-3 flexible links joined rigidly at fixed angles, turned by one motor in a vertical plane."""
    n = len(lengths)
    names = [f"link{i + 1}" for i in range(n)]
    members = [_rod(nm, L, rod_d, max(2, round(L / 0.1)), "serial link" + (" (last: the output point)" if i == n - 1 else ""))
               for i, (nm, L) in enumerate(zip(names, lengths))]
    # the model's last member carries the output point: list the links base first
    joints = [{"name": "base_motor", "type": "motor", "ground": "O", "a": "link1.start"}]
    for i in range(1, n):
        joints.append({"name": f"elbow{i}", "type": "rigid", "a": f"{names[i - 1]}.end", "b": f"{names[i]}.start",
                       "angle_deg": float(angles_deg[i - 1])})
    return {
        "name": name,
        "description": f"generated serial_arm: {n} links {', '.join(f'{L:.3g}' for L in lengths)} m at fixed angles "
                       f"{list(angles_deg[: n - 1])} deg, steel rods of {rod_d * 1e3:.3g} mm",
        "material": STEEL, "members": members,
        "linkage": {"plane": "xy", "ground_points": {"O": [0.0, 0.0]}, "joints": joints},
        "bearings": {"mass_per_hinge": 0.0, "reason": "no hinge masses: the rods' own mass only"},
        "gravity": [0.0, -9.81, 0.0],
        "damping": _damping(*f13),
        "test_pose": {"pose": {"motors_deg": {"base_motor": 0.0}}},
        "trajectory": {"type": "motor", "motor": "base_motor", "kind": "constant_speed", "omega": omega,
                       "t_end": t_end or 2 * math.pi / omega},
        "solver": {"method": "newmark", "dt": 1e-3},
    }


def _draw(kind, rng, i):
    """One mechanism's data (before its damping and step are fitted to its frequencies)."""
    name = f"family_{kind}_{i}"
    rod_d = float(rng.choice([0.004, 0.006, 0.01, 0.016]))
    if kind in ("crank_rocker", "near_toggle", "double_rocker"):
        for _ in range(10_000):
            d = float(rng.uniform(0.3, 0.5))
            a, b, c = (float(x) for x in rng.uniform(0.1, 0.55, 3) * [0.6, 1.2, 1.0])
            s = sorted([a, b, c, d])
            grashof = s[0] + s[3] <= s[1] + s[2]
            if kind == "double_rocker":
                if grashof or _four_bar_point(a, b, c, d, math.pi / 2) is None:
                    continue
                return four_bar(name, a, b, c, d, rod_d, 1.0, kind=kind, theta0=math.pi / 2), [math.pi / 2]
            if not (grashof and a == s[0]):
                continue
            lo, hi = transmission_range(a, b, c, d)
            worst = min(lo, 180 - hi)
            if (kind == "near_toggle" and 8 <= worst <= 15) or (kind == "crank_rocker" and 30 <= worst <= 60):
                omega = float(rng.uniform(0.5, 2.0)) * 2 * math.pi
                return four_bar(name, a, b, c, d, rod_d, omega, kind=kind), None
        raise RuntimeError(f"no {kind} drawn")      # pragma: no cover - the ranges always admit one
    if kind == "slider_crank":
        a = float(rng.uniform(0.05, 0.15))
        b = float(rng.uniform(3, 5)) * a
        return slider_crank(name, a, b, rod_d, float(rng.uniform(1, 4)) * 2 * math.pi), None
    n = int(rng.integers(1, 4))
    lengths = [float(x) for x in rng.uniform(0.15, 0.4, n)]
    angles = [float(x) for x in rng.choice([-60.0, -30.0, 0.0, 30.0, 60.0], max(n - 1, 0))]
    return serial_arm(name, lengths, angles, rod_d, float(rng.uniform(0.2, 1.0)) * 2 * math.pi), None


def generate(seed: int = 0, n: int = 5, kinds=KINDS) -> list:
    """``n`` mechanisms (cycling through ``kinds``) as ``(RobotModel, double_rocker_angles)``:
    their Rayleigh damping anchored at fe's first and third frequencies at the test pose and their
    step at 40 steps per period of the third."""
    rng = np.random.default_rng(seed)
    out = []
    for i in range(n):
        kind = kinds[i % len(kinds)]
        data, rocking = _draw(kind, rng, i)
        out.append(_fitted(data, f"<family seed {seed} #{i}>"))
    return out


def _fitted(data, source):
    """The model with its damping anchored at fe's f1 and f3 at the test pose and its step at 40
    steps per period of f3."""
    from ...backends import create
    f = create("fe", validate_model(data, source)).modes(n=3).frequency_hz.values
    data["damping"] = _damping(float(f[0]), float(f[2]))
    data["solver"]["dt"] = float(f"{1.0 / (40 * f[2]):.3g}")
    return validate_model(data, source)


#: RMS of a large-deflection run (peak deflection above LINEAR_LIMIT) against exudyn: why fe
#: is not held to a tolerance there (docs/family.md has the numbers)
FE_LARGE_REASON = ("fe's KED model is linear in the elastic deformation about the rigid motion: no shortening of "
                   "the chord of a bent member, no loads on the deformed geometry; fe+gs adds only the geometric "
                   "stiffness of the quasi-static axial loads (centrifugal stiffening, gravity)")


def large_deflection_set() -> list:
    """[(model, t_end)]: thin (3 mm) steel rods driven fast enough that the output link deflects
    by 1-10 % of its length, each run over two or more revolutions: the bundled
    ``crank_rocker`` (1.5 rev/s, three revolutions) and the same at 0.75 rev/s, a slider-crank
    at 6 rev/s and a two-link serial arm turning at 1 rev/s in gravity."""
    from ...models import load_model
    cr = load_model("crank_rocker")
    slow = cr.model_dump(mode="json", exclude_none=True)
    slow["name"] = "crank_rocker_half_speed"
    slow["trajectory"]["omega"] = cr.trajectory.omega / 2
    slow["description"] = cr.description.replace("1.5 rev/s", "0.75 rev/s")
    slider = slider_crank("large_slider_crank", 0.1, 0.4, 0.003, 6 * 2 * math.pi)
    arm = serial_arm("large_serial_arm", [0.3, 0.25], [30.0], 0.003, 2 * math.pi)
    return [(cr, cr.trajectory.t_end), (validate_model(slow, "<crank_rocker at 0.75 rev/s>"), 2 * 2 * math.pi / slow["trajectory"]["omega"]),
            (_fitted(slider, "<large slider-crank>"), 2 / 6.0), (_fitted(arm, "<large serial arm>"), 2.0)]


def poses(model, k: int = 3) -> list:
    """``k`` frozen poses: motor angles spread over a revolution (the test pose ± 40 deg for a
    double rocker, whose input link cannot turn fully)."""
    motor = model.linkage.joints[0].name
    base = model.test_pose.pose.motors_deg[motor]
    if model.name.startswith("family_double_rocker"):
        angles = [base - 40.0, base, base + 40.0]
    else:
        angles = [base + 360.0 * j / k for j in range(k)]
    return [{"motors_deg": {motor: a}} for a in angles[:k]]


def _rel(a, b):
    return abs(a / b - 1.0) if b else math.inf


#: axial stiffness factor of :func:`axially_rigid` (E × it, I ÷ it: EI and ρA unchanged)
AXIAL_RIGID_FACTOR = 1e3


def axially_rigid(model, factor: float = AXIAL_RIGID_FACTOR):
    """The mechanism with (practically) axially rigid members, in the model format: Young's
    modulus × ``factor`` and every second moment ÷ ``factor``, so the bending stiffness, the
    masses and the damping stay and only EA grows. Any backend builds it; run by exudyn it shows
    how much of a response the members' axial stretch carries, which mujoco's hinge chains (rigid
    pieces, docs/mujoco.md) do not model."""
    data = model.model_dump(mode="json", exclude_none=True)
    data["name"] = f"{model.name}_axially_rigid"
    data["material"]["youngs_modulus"] = model.material.youngs_modulus * factor
    for d, m in zip(data["members"], model.members):
        d["second_moment"] = model.second_moment(m) / factor
    return validate_model(data, f"<{model.name}, axially rigid>")


def check_mechanism(model, variants=("fe", "exudyn", "mujoco"), *, n_poses: int = 3, t_end: float | None = None,
                    response: bool = True) -> list[dict]:
    """Rows ``{mechanism, check, backend, value, reference, tolerance, passed, note}``; a backend
    that refuses records its message (``passed`` None)."""
    from ...backends import create, unavailable_reason
    from ...backends.base import Simulator
    rows, sims = [], {}
    for v in variants:
        name, opts = VARIANTS[v]
        why = unavailable_reason(name)
        if why:
            continue
        try:
            sims[v] = create(name, model, **opts)
        except FlexchaosError as exc:
            rows.append({"mechanism": model.name, "check": "build", "backend": v, "value": None, "reference": None,
                         "tolerance": None, "passed": None, "note": str(exc)})
    ref = "exudyn" if "exudyn" in sims else "fe"

    def row(check, v, value, reference, key, note=""):
        tol = TOLERANCES[key]
        ok = None if value is None or reference is None else bool(_rel(value, reference) <= tol.rel)
        rows.append({"mechanism": model.name, "check": check, "backend": v, "value": value, "reference": reference,
                     "tolerance": tol.rel, "passed": ok, "note": note})

    # frozen-pose frequencies
    freqs = {}
    for v, sim in sims.items():
        try:
            freqs[v] = [sim.modes(p, n=3).frequency_hz.values for p in poses(model, n_poses)]
        except FlexchaosError as exc:
            rows.append({"mechanism": model.name, "check": "modes", "backend": v, "value": None, "reference": None,
                         "tolerance": None, "passed": None, "note": str(exc)})
    if "fe" in freqs:
        for v, f in freqs.items():
            if v == "fe":
                continue
            worst = max(_rel(a, b) for fa, fb in zip(f, freqs["fe"]) for a, b in zip(fa, fb))
            key = "family_frequency_vs_fe." + ("mujoco" if v.startswith("mujoco") else "exudyn" if v == "exudyn" else "fe")
            row(f"f1-f3 at {n_poses} poses vs fe (worst rel. difference)", v, worst, 0.0, key)
    runnable = not model.name.startswith("family_double_rocker")
    if not runnable:
        return _fix_worst(rows)
    # delivered damping
    for v, sim in sims.items():
        try:
            d = sim.delivered_damping(sim.run_settings(t_end=t_end))
        except (FlexchaosError, AttributeError) as exc:
            rows.append({"mechanism": model.name, "check": "delivered damping", "backend": v, "value": None,
                         "reference": None, "tolerance": None, "passed": None, "note": str(exc)})
            continue
        worst = max(range(3), key=lambda i: _rel(d["zeta_delivered"][i], d["zeta_model"][i]))
        if type(sim).modal_damping is Simulator.modal_damping:     # the backend measures nothing
            rows.append({"mechanism": model.name, "check": "delivered damping", "backend": v, "value": None,
                         "reference": d["zeta_model"][worst], "tolerance": TOLERANCES["family_damping"].rel,
                         "passed": None, "note": "not measured: the backend implements no modal_damping / "
                                                 "integrator_damping yet"})
            continue
        row(f"delivered zeta, worst of modes 1-3 (mode {worst + 1})", v, d["zeta_delivered"][worst],
            d["zeta_model"][worst], "family_damping")
    if not response:
        return _fix_worst(rows)
    # response
    runs, walls = {}, {}
    for v, sim in sims.items():
        t0 = time.perf_counter()
        try:
            runs[v] = sim.simulate(t_end=t_end)
        except FlexchaosError as exc:
            rows.append({"mechanism": model.name, "check": "response", "backend": v, "value": None, "reference": None,
                         "tolerance": None, "passed": None, "note": str(exc)})
        walls[v] = time.perf_counter() - t0
    if ref not in runs:
        return _fix_worst(rows)
    L = model.member(model.members[-1].name).length
    peak = float(np.max(np.hypot(runs[ref].x.values, runs[ref].y.values))) / L
    regime = "linear" if peak < LINEAR_LIMIT else "large deflection"
    def rms(ds, var):
        return float(np.sqrt(np.mean(ds[var].values ** 2)))

    rigid_ref = None        # exudyn on the axially rigid twin, run only when a mujoco row needs it
    for v, ds in runs.items():
        if v == ref:
            continue
        for var in ("x", "y", "rz"):
            a, b = rms(ds, var), rms(runs[ref], var)
            key = "family_rms_vs_exudyn." + ("mujoco" if v.startswith("mujoco") else "fe")
            note = f"{regime}: peak deflection {peak:.2%} of the output link"
            if regime != "linear":
                if v.startswith("mujoco") and ref == "exudyn":     # rigid pieces: rotations exact, as ANCF
                    row(f"RMS {var} vs {ref}", v, a, b, "family_large_rms_vs_exudyn.mujoco", note)
                else:
                    rows.append({"mechanism": model.name, "check": f"RMS {var} vs {ref}", "backend": v, "value": a,
                                 "reference": b, "tolerance": None, "passed": None,
                                 "note": note + f" (outside the linear regime: reported, not checked; {FE_LARGE_REASON})"})
                continue
            tol = TOLERANCES[key].rel
            if v.startswith("mujoco") and not VARIANTS[v][1].get("axial") and ref == "exudyn" and _rel(a, b) > tol:
                # mujoco's members are axially rigid: how much of exudyn's response is axial stretch?
                if rigid_ref is None:
                    rigid_ref = create("exudyn", axially_rigid(model)).simulate(t_end=t_end)
                c = rms(rigid_ref, var)
                note += (f"; limit: mujoco's members are axially rigid: with axially rigid members (E ×"
                         f"{AXIAL_RIGID_FACTOR:g}, I ÷{AXIAL_RIGID_FACTOR:g}) exudyn gives {c:.3g} against {b:.3g}, "
                         f"so the axial stretch carries {1 - c / b:.0%} of it, and mujoco is {a / c - 1:+.1%} from that "
                         f"(mujoco --option axial=true models it: variant mujoco+axial)")
                row(f"RMS {var} vs exudyn with axially rigid members", v, a, c, key,
                    "the part of the response mujoco models (docs/family.md)")
            row(f"RMS {var} vs {ref}", v, a, b, key, note)
    return _fix_worst(rows)


def _fix_worst(rows):
    """Rows whose value is itself a relative difference (reference 0) pass on the value."""
    for r in rows:
        if r["reference"] == 0.0 and r["value"] is not None:
            r["passed"] = bool(r["value"] <= r["tolerance"])
    return rows


def format_rows(rows) -> str:
    lines = [f"{'mechanism':<26}{'check':<48}{'backend':<11}{'value':>11}{'reference':>11}{'tol':>6}  result"]
    for r in rows:
        v = "-" if r["value"] is None else f"{r['value']:.4g}"
        ref = "-" if r["reference"] is None else f"{r['reference']:.4g}"
        tol = "-" if r["tolerance"] is None else f"{r['tolerance']:.3g}"
        res = {True: "pass", False: "FAIL", None: "n/a"}[r["passed"]]
        lines.append(f"{r['mechanism']:<26}{r['check']:<48}{r['backend']:<11}{v:>11}{ref:>11}{tol:>6}  {res}"
                     + (f"  ({r['note']})" if r["note"] else ""))
    return "\n".join(lines)


def markdown_summary(rows) -> str:
    """One line per mechanism and backend: worst frequency difference vs fe, delivered ζ vs the
    model's (worst of modes 1-3), worst RMS difference vs exudyn, and the regime."""
    out = ["| mechanism | backend | f1-f3 vs fe (worst) | delivered ζ / model ζ (worst mode) | RMS x, y, rz vs exudyn (worst) "
           "| vs exudyn with axially rigid members | regime / note |",
           "|---|---|---|---|---|---|---|"]
    keys = dict.fromkeys((r["mechanism"], r["backend"]) for r in rows)
    for mech, b in keys:
        mine = [r for r in rows if r["mechanism"] == mech and r["backend"] == b]
        f = [r for r in mine if r["check"].startswith("f1-f3")]
        z = [r for r in mine if r["check"].startswith("delivered")]
        rms = [r for r in mine if r["check"].startswith("RMS") and r["value"] is not None
               and "axially rigid" not in r["check"]]
        stiff = [r for r in mine if "axially rigid" in r["check"]]
        other = [r for r in mine if r["check"] in ("build", "modes", "response")]

        def mark(ok):
            return "" if ok is None else (" ✓" if ok else " ✗")
        fs = f"{f[0]['value']:.2%}{mark(f[0]['passed'])}" if f and f[0]["value"] is not None else "-"
        if z and z[0]["value"] is not None:
            zs = f"{z[0]['value']:.4f} / {z[0]['reference']:.4f}{mark(z[0]['passed'])}"
        else:
            zs = "not measured" if z else "-"
        if rms:
            worst = max(rms, key=lambda r: _rel(r["value"], r["reference"]))
            ok = None if any(r["passed"] is None for r in rms) else all(r["passed"] for r in rms)
            rs = f"{_rel(worst['value'], worst['reference']):.1%} ({worst['check'].split()[1]}){mark(ok)}"
            note = worst["note"].split(" (outside")[0]
            if worst["tolerance"] is None and "outside the linear regime" in worst["note"]:
                note += "; reported, not checked: fe's KED is linear in the deformation"
        else:
            rs, note = "-", ""
        if stiff:
            w = max(stiff, key=lambda r: _rel(r["value"], r["reference"]))
            ss = f"{_rel(w['value'], w['reference']):.1%} ({w['check'].split()[1]}){mark(all(r['passed'] for r in stiff))}"
        else:
            ss = "-"
        if other:
            note = "; ".join(f"{r['check']}: {r['note']}" for r in other)
        out.append(f"| {mech} | {b} | {fs} | {zs} | {rs} | {ss} | {note} |")
    return "\n".join(out)
