"""The paper's robot with a clearance joint (issue 13, part 4): where the pin can leave its bearing,
and what fe's dynamics say there.

Two parts, cheap first:

* **The load boundary** (:func:`pin_reactions`, :func:`load_boundary`): the ideal pin's reaction
  force along the robot's rigid motion, from the Newton–Euler equations of the rigid linkage (every
  body's mass, centroid and inertia as fe spreads them, the hinge masses where fe puts them,
  gravity, the motors' torques as unknowns: a square system, the mechanism is determinate). On a
  circle traversed at constant ω every acceleration is ω² times the path's, so the reaction is
  exactly affine in ω²: F(φ, ω) = G(φ) + ω² H(φ) over the phase φ = ωt (gravity and statics in
  G, the inertial loads in H). A journal pressed on the bearing wall by F stays there while |F|
  stays away from zero; the load passes through zero first at ω* = sqrt(|G|/|H|) at the phase
  where H points against G (G × H = 0, G·H < 0). Below ω* the load's direction swings by less
  than a half turn (winding number 0 about the origin), above it it turns all the way round
  every revolution (winding number 1): the journal has to cross the clearance.
* **The map** (:func:`map_point`, :func:`clearance_map`): fe with the clearance on that pin,
  Benettin's largest exponent through ``dynamical_system()`` (as the slider-crank case does) and
  the contact statistics of a record (fraction of the time in free flight, impacts per
  revolution, normal force) over a grid of (clearance, ω), with one verdict per point.

Contact parameters (:func:`robot_clearance`): journal radius 10 mm (the bore of the 6204 bearings
the model's hinge masses stand for), stiffness from the Hertz-type estimate for a cylindrical
journal in a bore that the slider-crank case uses (Flores), steel on steel (the model's E and ν),
restitution 0.9 (Flores & Ambrósio's steel pin; Lankarani–Nikravesh is derived for c_r near 1).

``flexchaos study robot-clearance [--joints E C]`` (``benchmarks/write_docs.py robot-clearance``: into the docs) computes the
boundary of both pins and the full map and writes its table into docs/clearance.md ("The robot
with a clearance", between generated markers).
"""

from __future__ import annotations

import json
import math
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ...errors import FlexchaosError
from ...models.schema import parse_point

MODEL = "controllable_robot"
PINS = ("E", "C")                  # the elbow (DH joint 3) and the right crank's pin (loop 2)
JOURNAL_RADIUS = 0.010             # m: the bore of a 6204 bearing (20 mm), the hinge masses' bearings
RESTITUTION = 0.9                  # steel pin on steel (Flores & Ambrósio 2004's value)
PHASES = 2048                      # phase samples of one revolution for the load boundary


# ------------------------------------------------------------------ the model with a clearance
def hertz_stiffness(radial: float, model, journal_radius: float = JOURNAL_RADIUS) -> float:
    """K = 4/(3(σ_i + σ_j)) sqrt(R_i R_j / (R_j − R_i)), σ = (1 − ν²)/E, journal and bore of the
    model's material (the estimate the slider-crank case uses, Flores 2008)."""
    E, nu = model.material.youngs_modulus, model.material.poisson
    sigma = (1.0 - nu * nu) / E
    Ri, Rj = journal_radius, journal_radius + radial
    return 4.0 / (3.0 * 2.0 * sigma) * math.sqrt(Ri * Rj / radial)


def robot_clearance(joint: str, radial: float, model=None, *, stiffness: float | None = None,
                    restitution: float = RESTITUTION):
    """The robot (``controllable_robot`` or ``model``) with a clearance ``radial`` [m] on the pin
    ``joint`` (stiffness from :func:`hertz_stiffness` unless given)."""
    from ...models.loader import load_model, validate_model
    base = load_model(MODEL) if model is None else model
    d = base.model_dump(mode="json")
    names = [j["name"] for j in d["linkage"]["joints"]]
    if joint not in names:
        raise FlexchaosError(f"model {base.name!r} has no joint {joint!r} (joints: {', '.join(names)})")
    j = d["linkage"]["joints"][names.index(joint)]
    if j["type"] != "pin":
        raise FlexchaosError(f"joint {joint!r} of model {base.name!r} is a {j['type']!r}, not a pin")
    K = hertz_stiffness(radial, base) if stiffness is None else float(stiffness)
    j["clearance"] = {"radial": float(radial), "stiffness": K, "restitution": float(restitution),
                      "source": f"robot_clearance: journal radius {JOURNAL_RADIUS * 1e3:g} mm, Hertz-type "
                                "stiffness (Flores), steel c_r 0.9"}
    return validate_model(d)


# ------------------------------------------------------------------ the ideal pin's reaction
def _bodies(model, lk):
    """Mass, centroid (body coordinates) and centroidal inertia of every rigid body of the linkage,
    as fe spreads the members' masses (uniform, or the symmetric 'match_inertia' density: centroid
    at mid-length either way)."""
    nb = lk.n_bodies
    mass, inertia = np.zeros(nb), np.zeros(nb)
    mom = np.zeros((nb, 2))
    parts = []
    for m in model.members:
        b = lk.body_of[m.name]
        mu = model.mass_per_length(m)
        mm = mu * m.length
        Jc = mm * m.length ** 2 / 12.0 * (1 + 4 * m.density_shape() / 15)
        r = lk.layout[m.name].local(0.5)
        parts.append((b, mm, r, Jc))
        mass[b] += mm
        mom[b] += mm * r
    centroid = mom / mass[:, None]
    for b, mm, r, Jc in parts:
        inertia[b] += Jc + mm * float(np.sum((r - centroid[b]) ** 2))
    return mass, centroid, inertia


def pin_reactions(model, motion) -> dict:
    """The ideal joints' reaction forces along a rigid motion (``models.motion.RigidMotion``):
    {joint name: (N, 2) force that side ``a`` (the journal of a clearance pin) exerts on side
    ``b`` (the bearing), or on the ground for ground pins and motors} and ``"torque:<motor>"``
    (N,) the motors' torques.

    Newton–Euler of every rigid body (:func:`_bodies`) with gravity, the hinge masses as point
    masses on the body fe gives them (a clearance pin's on its bearing side b, any other on side
    a), unknowns the pins' forces and the motors' torques; sliders are refused."""
    lk = motion.linkage.linkage
    g = np.asarray(model.gravity_plane(), float)
    mass, centroid, inertia = _bodies(model, lk)
    N = motion.t.size
    nb = lk.n_bodies
    unknowns = []                        # (joint name, kind, body a, r_a, body b or -1, r_b)
    point_masses = []                    # (body, r, m)
    for j in model.linkage.joints:
        if j.type == "slider":
            raise FlexchaosError(f"pin_reactions: joint {j.name!r} is a slider; only pins, ground pins and motors")
        if j.type == "rigid":
            continue
        ba, ra = lk.local_point(j.a)
        bb, rb = lk.local_point(j.b) if j.type == "pin" else (-1, None)
        unknowns.append((j.name, j.type, ba, ra, bb, rb))
        hm = model.hinge_mass(j)
        if hm > 0:
            on_b = j.type == "pin" and j.clearance is not None
            point_masses.append((bb, rb, hm) if on_b else (ba, ra, hm))
    n_unk = sum(3 if u[1] == "motor" else 2 for u in unknowns)
    if n_unk != 3 * nb:
        raise FlexchaosError(f"pin_reactions: {n_unk} unknown joint forces for {3 * nb} body equations: "
                             "the linkage is not statically determinate")
    q, qd, qdd = motion.linkage.q, motion.linkage.qd, motion.linkage.qdd

    def world(b, r):
        """(N, 2) of a body-frame vector r rotated to the world (the lever from the body origin)."""
        phi = q[:, 3 * b + 2]
        c, s = np.cos(phi), np.sin(phi)
        return np.stack([c * r[0] - s * r[1], s * r[0] + c * r[1]], axis=1)

    A = np.zeros((N, 3 * nb, 3 * nb))
    rhs = np.zeros((N, 3 * nb))
    # per body: Σ λ = m (a_c − g) and, about the body's (moving) origin with world levers r,
    # Σ r × λ (+ τ) = J_c φ̈ + r_c × m (a_c − g); the hinge masses add their own terms (J = 0)
    loads = [(b, centroid[b], mass[b], inertia[b]) for b in range(nb)] + [(b, r, m, 0.0) for b, r, m in point_masses]
    for b, r, m, J in loads:
        _, _, acc = motion.linkage.point_local(b, r)
        lever = world(b, r)
        f = m * (acc - g)
        rhs[:, 3 * b:3 * b + 2] += f
        rhs[:, 3 * b + 2] += J * qdd[:, 3 * b + 2] + lever[:, 0] * f[:, 1] - lever[:, 1] * f[:, 0]
    cols = {}
    col = 0
    for name, kind, ba, ra, bb, rb in unknowns:
        cols[name] = col
        for b, r, sign in ((ba, ra, -1.0), (bb, rb, 1.0)):
            if b < 0:
                continue
            lever = world(b, r)
            # force λ exerted by side a on side b: body b gets +λ, body a gets −λ (from b)
            for c in range(2):
                A[:, 3 * b + c, col + c] += sign
            A[:, 3 * b + 2, col] += sign * -lever[:, 1]
            A[:, 3 * b + 2, col + 1] += sign * lever[:, 0]
        if kind == "motor":
            A[:, 3 * ba + 2, col + 2] = 1.0                  # the motor's torque on its crank
            col += 3
        else:
            col += 2
    # ground pins and motors: λ is what the member exerts on the ground (the member gets −λ)
    sol = np.linalg.solve(A, rhs[..., None])[..., 0]
    out = {}
    for name, kind, *_ in unknowns:
        c = cols[name]
        out[name] = sol[:, c:c + 2].copy()
        if kind == "motor":
            out[f"torque:{name}"] = sol[:, c + 2].copy()
    return out


@dataclass
class Boundary:
    """The load boundary of one pin at one radius: F(φ, ω) = G(φ) + ω² H(φ) on ``phase``."""
    joint: str
    radius: float
    phase: np.ndarray
    G: np.ndarray                   # (P, 2) [N]: gravity (the statics at each pose)
    H: np.ndarray                   # (P, 2) [N s²]: the inertial loads per ω²
    omega_star: float               # rad/s: the smallest ω at which the load passes through zero
    phase_star: float               # rad: where (the trajectory's phase ωt)

    def force(self, omega: float) -> np.ndarray:
        return self.G + omega ** 2 * self.H

    def summary(self, omega: float) -> dict:
        """min, max |F| [N], the swing of its direction [deg] and its winding number at ω."""
        F = self.force(omega)
        mag = np.hypot(F[:, 0], F[:, 1])
        a = np.arctan2(F[:, 1], F[:, 0])
        steps = np.angle(np.exp(1j * (np.roll(a, -1) - a)))      # the closed loop's wrapped increments
        ang = a[0] + np.r_[0.0, np.cumsum(steps[:-1])]
        winding = int(np.round(steps.sum() / (2 * np.pi)))
        return {"omega": float(omega), "min_N": float(mag.min()), "max_N": float(mag.max()),
                "mean_N": float(mag.mean()), "swing_deg": float(np.degrees(ang.max() - ang.min())),
                "winding": winding}


def load_boundary(model, joint: str, radius: float | None = None, phases: int = PHASES) -> Boundary:
    """The pin ``joint``'s reaction over one revolution at the radius (default the model's): G and
    H from two speeds (the reaction is affine in ω²), ω* and its phase."""
    from ...models.motion import plan_motion
    R = model.trajectory.radius if radius is None else float(radius)
    phase = np.linspace(0.0, 2 * np.pi, phases, endpoint=False)
    F = []
    for w in (1.0, 2.0):
        mo = plan_motion(model, phase / w, radius=R, omega=w, exact=False)
        F.append(pin_reactions(model, mo)[joint])
    H = (F[1] - F[0]) / 3.0
    G = F[0] - H
    cross = G[:, 0] * H[:, 1] - G[:, 1] * H[:, 0]
    best = (math.inf, math.nan)
    for i in range(phases):
        k = (i + 1) % phases
        if cross[i] == 0 or cross[i] * cross[k] < 0:
            f = 0.0 if cross[i] == cross[k] else cross[i] / (cross[i] - cross[k])
            g, h = G[i] + f * (G[k] - G[i]), H[i] + f * (H[k] - H[i])
            if g @ h < 0:
                s = -(g @ h) / (h @ h)
                if s < best[0]:
                    best = (s, phase[i] + f * (2 * np.pi / phases))
    return Boundary(joint, R, phase, G, H, math.sqrt(best[0]) if np.isfinite(best[0]) else math.inf, best[1])


# ------------------------------------------------------------------ the map on fe
@dataclass(frozen=True)
class MapSettings:
    """One map point's run: the step, the transient (elastic coordinates start at rest and decay at
    ζω₁ ≈ 0.9 1/s: 5 s leave e⁻⁴·⁵), Benettin's length (whole renormalisation intervals of T/per_rev,
    at least ``min_intervals``)."""
    dt: float = 5e-4                 # s: from the step check (docs/clearance.md, "The robot with a clearance")
    t_transient: float = 5.0         # s
    t_benettin: float = 6.0          # s of Benettin after the transient (1.5 revolutions at the paper's ω)
    per_rev: int = 8                 # renormalisations per revolution (more where T/per_rev > max_interval)
    max_interval: float = 0.25       # s: the longest renormalisation interval
    min_intervals: int = 20          # after the alignment: the batch-means standard error needs 20
    t_align: float = 1.0             # s: left out of the mean (the random perturbation's alignment;
    #                                  its first interval stretches by e^1.7 at the paper's speed)
    d0: float = 1e-8                 # fe's weighted state norm (m, and rates / ω₁)
    seed: int = 0


#: the cheap version (tests, the quick preset): dt 1e-3 is converged for a loaded pin (the step check)
SHORT = MapSettings(dt=1e-3, t_transient=0.2, t_benettin=4.0, per_rev=20, t_align=0.4)
#: the paper preset's points: a shorter transient and Benettin than the CLI's map
PRESET = MapSettings(t_transient=2.0, t_benettin=3.0)


def verdict(exponent: float, stderr: float, period: float) -> str:
    """'chaotic' (exponent > 3 s.e. and > 0.05 e-folds per revolution, the slider-crank case's
    rule), 'periodic' (exponent < −3 s.e.: trajectories converge onto the forced orbit) or
    'undecided'."""
    if exponent > 3 * stderr and exponent * period > 0.05:
        return "chaotic"
    if exponent < -3 * stderr:
        return "periodic"
    return "undecided"


def map_point(joint: str, radial: float, omega: float, *, radius: float | None = None,
              settings: MapSettings = MapSettings(), model=None) -> dict:
    """fe on the robot with the clearance ``radial`` on ``joint`` at (R, ω): Benettin's largest
    exponent (``dynamical_system``), the contact statistics after the transient and the verdict;
    ``joint=None``: the ideal robot's exponent with the same settings (the baseline)."""
    from ...analysis.benettin import benettin_lle
    from ...backends import create
    from ...models.loader import load_model
    s = settings
    t0 = time.perf_counter()
    m = (load_model(MODEL) if model is None else model) if joint is None else robot_clearance(joint, radial, model)
    R = m.trajectory.radius if radius is None else float(radius)
    T = 2 * math.pi / omega
    interval = T / (s.per_rev * math.ceil(T / (s.per_rev * s.max_interval) - 1e-9))
    sub = max(1, math.ceil(interval / s.dt - 1e-9))                 # whole steps per interval
    dt = interval / sub
    n_align = math.ceil(s.t_align / interval - 1e-9)
    n_int = n_align + max(s.min_intervals, math.ceil(s.t_benettin / interval - 1e-9))
    n_tr = math.ceil(s.t_transient / interval - 1e-9)               # whole intervals of transient
    sim = create("fe", m)
    t_end = (n_tr + n_int) * interval
    system = sim.dynamical_system(radius=R, omega=omega, t_end=t_end + interval, dt=dt)
    b = benettin_lle(system, d0=s.d0, renorm_interval=interval, n_renorm=n_int, t_transient=n_tr * interval,
                     t_align=n_align * interval, seed=s.seed)
    out = {"joint": joint, "radial": float(radial), "omega": float(omega), "radius": R, "period": T, "dt": dt,
           "t_benettin": n_int * interval, "t_transient": n_tr * interval,
           "mle_benettin": float(b.exponent), "mle_stderr": float(b.stderr), "efolds_per_rev": float(b.exponent * T),
           "verdict": verdict(b.exponent, b.stderr, T)}
    if joint is None:                                            # the ideal robot: Benettin only
        return {**out, "wall_s": time.perf_counter() - t0}
    ds = sim.simulate(radius=R, omega=omega, t_end=t_end, dt=dt)
    after = ds.time.values >= n_tr * interval - 1e-12
    delta, fn = ds.contact_delta.values[after, 0], ds.contact_fn.values[after, 0]
    imp_t = ds.impact_time.values if "impact_time" in ds else np.zeros(0)
    n_imp = int(np.sum(imp_t >= n_tr * interval))
    return {**out, "stiffness": m.clearance_joints()[0].clearance.stiffness,
            "free_flight": float(np.mean(delta <= 0)), "impacts_per_rev": n_imp * T / (n_int * interval),
            "fn_min": float(fn.min()), "fn_mean": float(fn.mean()), "fn_max": float(fn.max()),
            "delta_max": float(delta.max()), "wall_s": time.perf_counter() - t0}


def map_task(params: dict, seed: int) -> dict:
    """One map point for :func:`flexchaos.analysis.run_sweep` (picklable)."""
    return map_point(params["joint"], params["radial"], params["omega"], radius=params["radius"],
                     settings=MapSettings(**params["settings"]))


TABLE_OMEGAS = (1.5708, 5.0, 10.0, 15.0, 17.0, 20.0, 25.0)    # the docs' and the report's columns


def reversal_speed(b: Boundary, limit: float = 200.0) -> tuple[float, float]:
    """(ω₉₀, min |F| there): the smallest ω at which the load's direction swings by 90° or more
    over a revolution (its component along the gravity load reverses: the journal has to cross
    to the other half of the bearing), on a fine grid up to ``limit`` rad/s."""
    for w in np.geomspace(0.1, limit, 1500):
        r = b.summary(w)
        if r["swing_deg"] >= 90.0 or r["winding"]:
            return float(w), r["min_N"]
    return math.inf, math.nan


def _points(params, cache: Path, jobs, scheduler, progress, cached_only=False) -> list:
    """The map points of ``params``: each kept in ``cache`` as one JSON file named by its
    parameters (so a grid can grow and keep what it has), the missing ones computed through
    ``run_sweep`` (``--jobs``, resumable in ``cache/runs``)."""
    import hashlib

    from ...analysis import run_sweep
    from ...results import jsonable, write_bytes_atomic

    def path(p):
        key = hashlib.sha256(json.dumps(jsonable(p), sort_keys=True).encode()).hexdigest()[:12]
        return cache / f"{p['joint']}_c{p['radial']:g}_w{p['omega']:.6g}_{key}.json"

    # points finished by an interrupted sweep (run_sweep's own files) join the cache
    for f in sorted(cache.glob("runs/*/point_*.json")):
        try:
            rec = json.loads(f.read_text())
        except (OSError, ValueError):
            continue
        r = rec.get("result")
        if rec.get("status") == "ok" and isinstance(r, dict) and isinstance(rec.get("params"), dict) \
                and not path(rec["params"]).is_file():
            write_bytes_atomic(path(rec["params"]), json.dumps(jsonable({"params": rec["params"], "result": r})).encode())
    out = [None] * len(params)
    for i, p in enumerate(params):
        if path(p).is_file():
            rec = json.loads(path(p).read_text())
            if rec.get("params") == jsonable(p):
                out[i] = rec["result"]
    todo = [i for i, r in enumerate(out) if r is None]
    if todo and cached_only:
        return [r if r is not None else {"status": "failed", "error": "not computed (--cached-only)"} for r in out]
    if todo:
        run = hashlib.sha256(json.dumps(jsonable([params[i] for i in todo]), sort_keys=True).encode()).hexdigest()[:12]
        res = run_sweep(map_task, [params[i] for i in todo], cache / "runs" / run, jobs=jobs, scheduler=scheduler,
                        progress=progress)
        for i, r in zip(todo, res):
            r = r.to_dict() if hasattr(r, "to_dict") else r
            out[i] = r
            if not (isinstance(r, dict) and r.get("status") == "failed"):
                cache.mkdir(parents=True, exist_ok=True)
                write_bytes_atomic(path(params[i]), json.dumps(jsonable({"params": params[i], "result": r})).encode())
    return out


def boundary_summary(model, joints, radius: float, omegas=None) -> dict:
    """Per pin: ω*, its phase, ω₉₀ (:func:`reversal_speed`), the load at the paper's ω and min/max
    |F|, swing and winding over ``omegas``, and ω* over the radius (R ω*²/g beside it)."""
    g = float(np.hypot(*model.gravity_plane()))
    if omegas is None:
        omegas = np.unique(np.r_[np.geomspace(0.5, 40.0, 49), TABLE_OMEGAS, model.trajectory.omega])
    omegas = np.asarray(omegas, float)
    out = {}
    for j in joints:
        b = load_boundary(model, j, radius)
        w90, f90 = reversal_speed(b)
        by_r = []
        for R in (0.02, 0.05, 0.08, 0.11):
            w = b.omega_star if R == radius else load_boundary(model, j, R, phases=1024).omega_star
            by_r.append({"radius": R, "omega_star": w, "R_w2_over_g": R * w * w / g})
        out[j] = {"omega_star": b.omega_star, "phase_star": b.phase_star, "R_w2_over_g": radius * b.omega_star ** 2 / g,
                  "omega_90": w90, "min_N_at_omega_90": f90,
                  "paper": b.summary(model.trajectory.omega), "curve": [b.summary(w) for w in omegas],
                  "static_N": float(np.hypot(*b.G.T).mean()), "by_radius": by_r}
    return out


def clearance_map(joints=PINS, radials=(5e-5, 2e-4), omegas=None, out_dir="out/robot_clearance", *,
                  radius: float | None = None, settings: MapSettings = MapSettings(), jobs: int = 1,
                  scheduler=None, progress: bool = True, model=None, points=None, cached_only: bool = False) -> dict:
    """The load boundary of every pin in ``joints`` and fe's map over ``radials`` × ``omegas``, or
    over ``points`` ((joint, radial, ω) triples) if given (a resumable sweep in ``out_dir``):
    JSON-ready, with the conclusion in words."""
    from dataclasses import asdict

    from ...models.loader import load_model
    t0 = time.perf_counter()
    base = load_model(MODEL) if model is None else model
    joints = list(joints)
    missing = [j for j in joints if j not in {x.name for x in base.linkage.joints if x.type == "pin"}]
    if missing:
        raise FlexchaosError(f"model {base.name!r} has no pin {', '.join(map(repr, missing))}")
    R = base.trajectory.radius if radius is None else float(radius)
    w_paper = base.trajectory.omega
    bnd = {}
    for j in joints:
        bnd.update(boundary_summary(robot_clearance(j, 1e-4, base), [j], R))
    if omegas is None:                    # below ω₉₀ nothing changes but the load's size
        omegas = sorted({round(w_paper, 4), 10.0, 17.0, 20.0, 25.0})
    grid = [(j, c, w) for j in joints for c in radials for w in omegas] if points is None else list(points)
    params = [{"joint": j, "radial": float(c), "omega": float(w), "radius": R, "settings": asdict(settings)}
              for j, c, w in grid]
    points, ideal = [], None
    if params:
        # the ideal robot's exponent at the paper's speed with the same settings: the baseline
        base_p = {"joint": None, "radial": 0.0, "omega": round(w_paper, 4), "radius": R, "settings": asdict(settings)}
        params = params + [base_p]
        if base.hash != load_model(MODEL).hash:
            raise FlexchaosError(f"clearance_map: the map's points run the bundled {MODEL!r} only, not {base.name!r}")
        res = _points(params, Path(out_dir) / "points", jobs, scheduler, progress, cached_only)
        ideal, params, res = res[-1], params[:-1], res[:-1]
        for p, r in zip(params, res):
            if isinstance(r, dict) and r.get("status") == "failed":
                points.append({**{k: p[k] for k in ("joint", "radial", "omega", "radius")}, "verdict": "failed",
                               "error": r.get("error")})
            else:
                points.append(r)
    S = {"radius": R, "omega_paper": w_paper, "joints": joints, "ideal": ideal, "settings": asdict(settings), "boundary": bnd, "points": points,
         "wall_s": time.perf_counter() - t0}
    S["conclusion"] = conclusion(S)
    return S


def conclusion(S: dict) -> str:
    """What it would take for the robot to become chaotic, from the boundary and the computed map."""
    R, wp = S["radius"], S["omega_paper"]
    parts = []
    for j, b in S["boundary"].items():
        p = b["paper"]
        parts.append(f"At the paper's ω = {wp:.4g} rad/s pin {j} carries {p['min_N']:.0f}–{p['max_N']:.0f} N "
                     f"(direction within {p['swing_deg']:.0f}°); its rigid load's direction reverses (swings by 90° "
                     f"or more) from ω₉₀ = {b['omega_90']:.3g} rad/s, where it falls to {b['min_N_at_omega_90']:.3g} N, "
                     f"and passes through zero at ω* = {b['omega_star']:.3g} rad/s (R = {R:g} m, "
                     f"R ω*²/g = {b['R_w2_over_g']:.2g}).")
    pts = [p for p in S["points"] if p.get("verdict") != "failed"]
    if pts:
        paper = [p for p in pts if abs(p["omega"] - wp) < 1e-3]
        if paper:
            ok = all(p["free_flight"] == 0 and p["verdict"] == "periodic" for p in paper)
            parts.append("fe with the clearance at the paper's speed: "
                         + ("the journal never leaves the bearing wall and nearby trajectories converge: periodic."
                            if ok else "; ".join(f"{p['joint']} {p['radial'] * 1e3:g} mm: {p['verdict']}, free flight "
                                                 f"{p['free_flight']:.1%}" for p in paper) + "."))
        loose = [p for p in pts if p["free_flight"] > 0]
        if loose:
            parts.append("Contact loss (free flight) in the map: " + "; ".join(
                f"{p['joint']} {p['radial'] * 1e3:g} mm at ω = {p['omega']:.3g} ({p['free_flight']:.1%}, "
                f"{p['impacts_per_rev']:.3g} impacts per revolution)" for p in loose) + ".")
        else:
            parts.append("No point of the map loses contact.")
        chaotic = [p for p in pts if p["verdict"] == "chaotic"]
        if chaotic:
            low = min(chaotic, key=lambda p: p["omega"])
            parts.append(f"Chaotic (Benettin > 0): " + "; ".join(
                f"{p['joint']} {p['radial'] * 1e3:g} mm at ω = {p['omega']:.3g} rad/s ({p['mle_benettin']:.3g} ± "
                f"{p['mle_stderr']:.2g} 1/s)" for p in chaotic)
                + f". For this robot to become chaotic it needs a clearance and ω ≥ {low['omega']:.3g} rad/s at "
                  f"R = {R:g} m ({low['omega'] / wp:.2g} × the paper's speed).")
        else:
            w_max = max(p["omega"] for p in pts)
            lam = [p["mle_benettin"] for p in pts]
            ideal = S.get("ideal") or {}
            base = (f"; the ideal robot's at the paper's speed, same settings: {ideal['mle_benettin']:.2g} ± "
                    f"{ideal['mle_stderr']:.2g} 1/s" if ideal.get("mle_benettin") is not None else "")
            text = (f"No point of the map is chaotic (up to ω = {w_max:.3g} rad/s, {w_max / wp:.2g} × the paper's "
                    f"speed): Benettin's exponent lies between {min(lam):.2g} and {max(lam):.2g} 1/s{base}")
            if loose:
                text += (". Where the journal leaves the wall no exponent is positive beyond its error ("
                         + "; ".join(f"{p['joint']} {p['radial'] * 1e3:g} mm, ω = {p['omega']:.3g}: "
                                     f"{p['mle_benettin']:.2g} ± {p['mle_stderr']:.2g} 1/s, {p['verdict']}" for p in loose)
                         + "): a few impacts per revolution between long loaded stretches, periodic where the "
                           "exponent is resolved, undecided where the impacts scatter it. No chaos was found on the "
                           "map; above its speeds the robot's first elastic resonance (2π f1 = 43 rad/s) is near")
            else:
                text += ("; the robot would need contact loss first, which the load allows only once its direction "
                         "reverses (ω₉₀ = " + "/".join(f"{b['omega_90']:.3g}" for b in S["boundary"].values())
                         + " rad/s for pins " + "/".join(S["boundary"]) + ")")
            parts.append(text + ".")
    return " ".join(parts)


# ------------------------------------------------------------------ tables, figure, report, CLI
def _boundary_rows(S):
    rows = []
    for j, b in S["boundary"].items():
        p = b["paper"]
        rows.append([j, f"{b['static_N']:.0f}", f"{p['min_N']:.0f}–{p['max_N']:.0f} ({p['swing_deg']:.0f}°)",
                     f"{b['omega_90']:.3g} ({b['min_N_at_omega_90']:.3g} N)", f"{b['omega_star']:.3g}", f"{b['R_w2_over_g']:.2g}",
                     ", ".join(f"{r['omega_star']:.3g}" for r in b["by_radius"])])
    head = ["pin", "gravity load [N]", f"load at ω = {S['omega_paper']:.4g} [N] (swing)",
            "ω₉₀ [rad/s] (smallest load there)", "ω* [rad/s]", "R ω*²/g",
            "ω* at R = " + "/".join(f"{r['radius']:g}" for r in next(iter(S["boundary"].values()))["by_radius"]) + " m"]
    return head, rows


def _curve_rows(S, omegas=TABLE_OMEGAS):
    head, rows = ["pin"] + [f"ω = {w:g}" for w in omegas], []
    for j, b in S["boundary"].items():
        c = b["curve"]
        pick = [min(c, key=lambda r: abs(r["omega"] - w)) for w in omegas]
        rows.append([j] + [f"{r['min_N']:.3g}–{r['max_N']:.3g} N, {r['swing_deg']:.0f}°" + (f", w {r['winding']:+d}" if r["winding"] else "")
                           for r in pick])
    return head, rows


MAP_HEAD = ["pin", "c [mm]", "ω [rad/s]", "Benettin [1/s]", "e-folds / rev", "free flight", "impacts / rev",
            "F_n min–max [N]", "verdict"]


def _map_rows(S):
    rows = []
    for p in S["points"]:
        if p.get("verdict") == "failed":
            rows.append([p["joint"], f"{p['radial'] * 1e3:g}", f"{p['omega']:.4g}", "—", "—", "—", "—", "—",
                         f"failed: {p.get('error', '')}"])
            continue
        rows.append([p["joint"], f"{p['radial'] * 1e3:g}", f"{p['omega']:.4g}",
                     f"{p['mle_benettin']:.3g} ± {p['mle_stderr']:.2g}", f"{p['efolds_per_rev']:.2g}",
                     f"{p['free_flight']:.1%}", f"{p['impacts_per_rev']:.3g}", f"{p['fn_min']:.3g}–{p['fn_max']:.4g}",
                     p["verdict"]])
    return rows


def _markdown(head, rows) -> str:
    return "\n".join(["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
                     + ["| " + " | ".join(str(x) for x in r) + " |" for r in rows])


def parts(S) -> list:
    """The map as report parts ((kind, ...) tuples; the report's section renders them); empty without it."""
    C = S.get("clearance_map")
    if not C:
        return []
    out = [("heading", "The robot with a clearance joint (fe)"),
           ("para", "The ideal pins' reaction along the rigid motion (Newton–Euler of the rigid linkage; affine in ω²: "
                    "F = G + ω² H over the phase): ω* is the smallest speed at which it passes through zero, where a "
                    "journal with a clearance can leave the bearing wall. "
                    f"Contact law: journal radius {JOURNAL_RADIUS * 1e3:g} mm, Hertz-type stiffness, c_r = {RESTITUTION:g}.")]
    out.append(("table", *_boundary_rows(C)))
    out.append(("table", *_curve_rows(C)))
    if C["points"]:
        s = C["settings"]
        out.append(("para", f"fe's map (Benettin through dynamical_system(), d0 = {s['d0']:g}, after a {s['t_transient']:g} s "
                            f"transient over {s['t_benettin']:g} s at least; statistics over the same window; dt ≤ {s['dt']:g} s):"))
        out.append(("table", MAP_HEAD, _map_rows(C)))
    out.append(("para", C["conclusion"]))
    return out


def fig_clearance_map(S, out, save, Figure):
    """Left: the ideal pins' smallest and largest load over a revolution against ω (where the
    smallest reaches zero the journal can leave the wall); right: the map's points, one row per
    (pin, clearance), coloured by Benettin's exponent, marker by verdict, size by free flight."""
    C = S.get("clearance_map")
    if not C:
        return []
    fig = Figure(figsize=(11, 4), layout="constrained")
    ax = fig.subplots(1, 2)
    for j, b in C["boundary"].items():
        w = [r["omega"] for r in b["curve"]]
        line, = ax[0].plot(w, [max(r["min_N"], 0.1) for r in b["curve"]], "-", label=f"pin {j}: min |F|")
        ax[0].plot(w, [r["max_N"] for r in b["curve"]], ":", color=line.get_color(), label=f"pin {j}: max |F|")
        for key, ls in (("omega_star", "--"), ("omega_90", "-.")):
            if np.isfinite(b[key]) and b[key] <= max(w):
                ax[0].axvline(b[key], color=line.get_color(), lw=0.8, ls=ls)
    ax[0].axvline(C["omega_paper"], color="k", lw=0.8, label="the paper's ω")
    ax[0].set_xscale("log")
    ax[0].set_yscale("log")
    ax[0].set_ylim(0.1, None)
    ax[0].set_xlabel("ω [rad/s]")
    ax[0].set_ylabel("ideal pin reaction over a revolution [N]")
    ax[0].set_title(f"Load boundary at R = {C['radius']:g} m (dash-dot: ω₉₀, dashed: ω*)", fontsize=10)
    ax[0].legend(fontsize=7)
    pts = [p for p in C["points"] if p.get("verdict") != "failed"]
    if pts:
        rows = sorted({(p["joint"], p["radial"]) for p in pts}, key=lambda r: (list(C["boundary"]).index(r[0]), r[1]))
        lam = np.array([p["mle_benettin"] for p in pts])
        lim = max(1e-9, float(np.abs(lam).max()))
        sc = None
        for v, mk in {"periodic": "o", "undecided": "s", "chaotic": "*"}.items():
            sel = [i for i, p in enumerate(pts) if p["verdict"] == v]
            if sel:
                sc = ax[1].scatter([pts[i]["omega"] for i in sel], [rows.index((pts[i]["joint"], pts[i]["radial"])) for i in sel],
                                   c=lam[sel], cmap="coolwarm", vmin=-lim, vmax=lim, marker=mk, edgecolors="k",
                                   s=[60 + 2000 * pts[i]["free_flight"] for i in sel], label=v)
        fig.colorbar(sc, ax=ax[1], label="Benettin exponent [1/s]")
        ax[1].set_yticks(range(len(rows)), [f"{j}, {c * 1e3:g} mm" for j, c in rows])
        ax[1].set_ylim(-0.6, len(rows) - 0.4)
        ax[1].set_xscale("log")
        ws = sorted({p["omega"] for p in pts})
        ax[1].set_xticks(ws, [f"{w:.3g}" for w in ws])
        ax[1].minorticks_off()
        ax[1].set_xlabel("ω [rad/s]")
        ax[1].set_title("fe: largest exponent per point (size: time in free flight)", fontsize=10)
        ax[1].legend(fontsize=7)
    else:
        ax[1].axis("off")
        ax[1].text(0.5, 0.5, "no map points in this preset\n(the map: flexchaos study robot-clearance)",
                   ha="center", va="center")
    return [save(fig, out, "clearance_map_fe")]


def for_report(model, points, out, *, jobs: int = 1, scheduler=None) -> dict | None:
    """The report's part: the boundary of the pins E and C that the model has, and fe's map on
    ``points`` ((pin, clearance [m], ω [rad/s]); none: the boundary only); None for a model without
    those pins or a circle trajectory; the bundled robot changed: the boundary only."""
    from ...models.loader import load_model
    from ...models.schema import CircleTrajectory
    pins = {j.name for j in model.linkage.joints if j.type == "pin"}
    joints = [j for j in PINS if j in pins]
    if not joints or not isinstance(model.trajectory, CircleTrajectory):
        return None
    points = [p for p in points if p[0] in joints]
    if points and model.hash != load_model(MODEL).hash:
        points = []                  # the map's points run the bundled robot only: the boundary alone
    return clearance_map(joints, (), (), Path(out) / "sweeps" / "clearance_map", settings=PRESET, jobs=jobs,
                         scheduler=scheduler, progress=True, model=model, points=points)




def docs_text(S: dict, took: float, step: list | None = None, engines: list | None = None) -> str:
    s = S["settings"]
    text = [f"Generated by `python benchmarks/write_docs.py robot-clearance` ({took / 60:.0f} min on the "
            f"shared machine). The ideal pins' loads (R = {S['radius']:g} m):", "", _markdown(*_boundary_rows(S)), "",
            "min–max |F| over a revolution and the swing of its direction (w: winding number about zero):", "",
            _markdown(*_curve_rows(S))]
    if step:
        text += ["", "Step check (fe, " + step[0]["where"] + "; statistics over the second half of a "
                 f"{step[0]['t_end']:g} s run from rest):", "",
                 _markdown(["dt [s]", "free flight", "impacts", "mean F_n [N]", "peak F_n [N]", "wall [s]"],
                           [[f"{r['dt']:g}", f"{r['free_flight']:.3f}", str(r["impacts"]), f"{r['fn_mean']:.1f}",
                             f"{r['fn_max']:.0f}", f"{r['wall_s']:.1f}"] for r in step])]
    if S["points"]:
        text += ["", f"fe's map (Benettin: d0 = {s['d0']:g}, after {s['t_transient']:g} s of transient, over "
                     f"{s['t_benettin']:g} s or {s['min_intervals']} intervals at least, {s['per_rev']} per revolution "
                     f"or more (≤ {s['max_interval']:g} s); dt ≤ {s['dt']:g} s; the statistics over the same window):",
                 "", _markdown(MAP_HEAD, _map_rows(S))]
    text += ["", S["conclusion"], ""]
    if engines:
        text += ["Every backend on the robot with a clearance, from rest at dt = 1e-3 s (the first 0.05 s: the "
                 "journal starts centred and drops onto the wall; peak F_n is that first impact):", "",
                 _engine_table(engines, 0.05), ""]
    return "\n".join(text)


def step_check(joint="C", radial=1e-4, omega=20.0, t_end=3.0, dts=(1e-3, 5e-4, 2.5e-4, 1.25e-4)) -> list:
    """fe's contact statistics against dt at a point that rattles (the second half of a run)."""
    from ...backends import create
    sim = create("fe", robot_clearance(joint, radial))
    rows = []
    for dt in dts:
        t0 = time.perf_counter()
        ds = sim.simulate(t_end=t_end, dt=dt, omega=omega)
        k = ds.time.values > t_end / 2
        d, fn = ds.contact_delta.values[k, 0], ds.contact_fn.values[k, 0]
        imp = ds.impact_time.values if "impact_time" in ds else np.zeros(0)
        rows.append({"where": f"pin {joint}, c = {radial * 1e3:g} mm, ω = {omega:g} rad/s", "t_end": t_end, "dt": dt,
                     "free_flight": float(np.mean(d <= 0)), "impacts": int(np.sum(imp > t_end / 2)),
                     "fn_mean": float(fn.mean()), "fn_max": float(fn.max()), "wall_s": time.perf_counter() - t0})
    return rows


def engine_rows(backends=("fe", "exudyn", "mujoco"), joints=PINS, t_end: float = 0.05, dt: float = 1e-3) -> list:
    """Every installed backend on the robot with a clearance on each pin, from rest over ``t_end``:
    a tight stiff clearance (1 µm, 1e12 N/m^1.5) against the backend's own ideal robot, and the
    0.1 mm clearance's contact statistics; a refusal is a row with its reason."""
    from ...backends import create, unavailable_reason
    from ...errors import UnsupportedFeature
    from ...models.loader import load_model
    robot = load_model(MODEL)
    rows = []
    for name in backends:
        why = unavailable_reason(name)
        if why:
            rows.append({"backend": name, "joint": "–", "error": f"not installed: {why}"})
            continue
        ideal = None
        for j in joints:
            row = {"backend": name, "joint": j}
            t0 = time.perf_counter()
            try:
                if ideal is None:
                    ideal = create(name, robot).simulate(t_end=t_end, dt=dt)
                tight = create(name, robot_clearance(j, 1e-6, robot, stiffness=1e12)).simulate(t_end=t_end, dt=dt)
                ds = create(name, robot_clearance(j, 1e-4, robot)).simulate(t_end=t_end, dt=dt)
            except UnsupportedFeature as exc:
                rows.append({**row, "error": f"refused: {exc}"})
                continue
            fn = ds.contact_fn.values[:, 0]
            rows.append({**row, "tight_diff": float(np.abs(tight.y - ideal.y).max()),
                         "ideal_max": float(np.abs(ideal.y).max()),
                         "free_flight": float(np.mean(ds.contact_delta.values[:, 0] <= 0)),
                         "fn_mean": float(fn.mean()), "fn_max": float(fn.max()), "wall_s": time.perf_counter() - t0})
    return rows


def _engine_table(rows, t_end) -> str:
    out = []
    for r in rows:
        if "error" in r:
            out.append([r["backend"], r["joint"], "—", "—", "—", "—", r["error"]])
        else:
            out.append([r["backend"], r["joint"], f"{r['tight_diff']:.2g} m on {r['ideal_max']:.2g} m",
                        f"{r['free_flight']:.3f}", f"{r['fn_mean']:.1f}", f"{r['fn_max']:.0f}", f"{r['wall_s']:.0f} s"])
    return _markdown(["backend", "pin", f"tight 1 µm vs its ideal robot (wrist y, {t_end:g} s)", "0.1 mm: free flight",
                      "mean F_n [N]", "peak F_n [N]", "wall (3 runs)"], out)
