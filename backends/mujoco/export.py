"""``flexchaos export --backend mujoco``: the MJCF that this backend compiles, for MuJoCo's own tools.

The model is built by the backend's own builder (:meth:`MujocoSimulator.build`) at a frozen pose,
with the model's gravity, and written with ``MjSpec.to_xml``. It loads with
``mujoco.MjModel.from_xml_path`` and opens in MuJoCo's viewer (``python -m mujoco.viewer
--mjcf=robot.xml``). MuJoCo writes numbers with six significant digits, so frequencies of the
loaded file agree with the backend's to about 1e-6 (tests/test_export.py).

What the file adds to the backend's build, so that MuJoCo alone shows and damps the mechanism:

* **Geometry** (chain): every piece a capsule along its member, of the member's section area
  (radius √(A/π)), every motor shaft a short cylinder. Visual only: ``contype = conaffinity =
  0``, ``group`` :data:`VISUAL_GROUP`, density 0; the bodies keep their explicit mass and
  inertia, so the frequencies do not change (test). The rod's flexes are drawn by MuJoCo itself
  (their radius is the section's).
* **Damping** (the backend adds part of it in Python at run time; the file has to carry it
  natively). Rayleigh C = αM + βK:

  - βK: joint ``damping`` on every spring, (β − h)·k: the ``discrete`` integrator at step h damps
    like a stiffness-proportional β_num = h itself (docs/mujoco.md), so the file's step is at most β
    where β > 0 (the backend's explicit anti-damping force for h > β has no MJCF form);
  - αM: a diagonal joint damping cannot carry it (M couples the joints). At the exported pose
    M = LᵀDL (L over each dof's ancestors, the tree's own sparsity), so one fixed tendon per dof
    with the coefficients of a row of L and ``damping`` α·D_k applies exactly −αM q̇ there
    (:func:`_add_mass_tendons`; tendon group :data:`DAMPER_GROUP`). It acts on the absolute
    velocities: at the frozen pose (motors held, rigid velocity 0) that is the backend's
    αM(q̇ − q̇_rigid); away from the pose M changes and the tendons' constant coefficients do
    not, and driving the motors through ``ctrl`` would damp the rigid motion too. (Velocity
    actuators on sites at the bodies' centres of mass would be exact at every pose, but they made
    MuJoCo's ``discrete`` step about 70 times slower, the tendons about 8 times.)

  The step is chosen like a run's (:meth:`MujocoSimulator.run`): from the backend's default
  ``discrete`` step, halved until the file's own delivered damping (its step map's damped
  eigenvalues, no Python force) is within ``DAMPING_TOLERANCE`` of the model's Rayleigh ratios at
  the first ``DAMPING_MODES`` modes and its period error within ``FREQUENCY_TOLERANCE``. The
  header comment states the file's delivered ratios beside the backend's (its ``modal_damping``
  at the same pose) and the model's, measured when exporting."""

from __future__ import annotations

import math

import mujoco
import numpy as np

from ...models.motion import pose_motion
from .simulator import (DAMPING_MODES, DAMPING_TOLERANCE, DEFAULT_STEP, FREQUENCY_TOLERANCE, MIN_STEP,
                        step_map_damping)

#: geom group of the visual capsules (MuJoCo's viewer shows groups 0-2 by default)
VISUAL_GROUP = 1
#: tendon group of the αM tendons (the viewer draws groups 0-2 only)
DAMPER_GROUP = 3
VISUAL_RGBA = (0.45, 0.55, 0.70, 1.0)
SHAFT_RGBA = (0.30, 0.30, 0.30, 1.0)


def export_mjcf(sim, pose=None) -> str:
    """The MJCF text of ``sim`` (a :class:`MujocoSimulator`) assembled at ``pose`` (None = the test pose)."""
    return export_model(sim, pose)[0]


def export_model(sim, pose=None):
    """(MJCF text, record): the record holds the step, the joint damping rule and the damping
    the file delivers beside the backend's and the model's (what the header states)."""
    pm = pose_motion(sim.model, pose, sim.linkage)
    method = "discrete"
    dt = sim.model.solver.dt
    h = sim.timestep or DEFAULT_STEP[sim.approximation][method]
    h = dt / max(1, math.ceil(dt / h - 1e-9))
    tried, made = [], {}

    def measured(h):                      # (spec, model, beta_joint, delivered damping) at step h
        if h not in made:
            spec, m, beta_j = _file_model(sim, pm, h)
            made[h] = (spec, m, beta_j, _delivered(sim, m, h))
        return made[h]

    while True:
        spec, m, beta_j, dd = measured(h)
        f, f2 = np.array(dd["frequency_hz"]), np.array(measured(h / 2)[3]["frequency_hz"])
        ferr = 4 / 3 * (f - f2) / f2 if f.size == f2.size and f.size else np.zeros(f.size)
        tried.append(h)
        ok = dd["within_tolerance"] and bool((np.abs(ferr) <= FREQUENCY_TOLERANCE).all())
        if ok or h / 2 < MIN_STEP or not f.size:
            break
        h /= 2
    omega, zeta_backend = sim.modal_damping(pose, n=DAMPING_MODES)
    rec = {**dd, "step": h, "steps_tried": tried, "beta_joint": beta_j, "within_tolerance": ok,
           "frequency_error": [float(x) for x in ferr], "zeta_backend": [float(z) for z in zeta_backend],
           "frequency_backend_hz": [float(w / (2 * np.pi)) for w in omega], "pose": pm.settings["pose"],
           "n_tendons": int(m.ntendon), "ngeom": int(m.ngeom)}
    return _header(sim, rec) + spec.to_xml(), rec


def _file_model(sim, pm, h):
    """(spec, compiled model, β_joint) of the file at step h: the backend's build with joint
    damping (β − h)·k, the visual geometry and the αM tendons."""
    beta_j = max(sim.beta - h, 0.0)
    b = sim.build(pm, timestep=h, method="discrete", beta=beta_j)
    spec = b.spec
    if sim.approximation == "chain":
        _add_geometry(sim, spec, b)
    if sim.alpha > 0:
        _add_mass_tendons(spec, b.model, sim.alpha)
    return spec, spec.compile(), beta_j


def _add_geometry(sim, spec, b):
    """A visual capsule on every piece (its stretch of the member, radius √(A/π)) and a short
    cylinder on every motor shaft; no collisions, no mass."""
    model = sim.model
    for name, segs in b.segments.items():
        member = model.member(name)
        r = math.sqrt(model.area(member) / math.pi)
        for seg in segs:
            x0, x1 = (seg.s0 - seg.origin) * member.length, (seg.s1 - seg.origin) * member.length
            _visual(spec.body(seg.body), name=f"visual:{seg.body}", type=mujoco.mjtGeom.mjGEOM_CAPSULE,
                    size=[r, 0, 0], fromto=[x0, 0, 0, x1, 0, 0], rgba=VISUAL_RGBA)
    r_max = max(math.sqrt(model.area(x) / math.pi) for x in model.members)
    for motor in b.motor_names:
        _visual(spec.body(f"shaft:{motor}"), name=f"visual:shaft:{motor}", type=mujoco.mjtGeom.mjGEOM_CYLINDER,
                size=[3 * r_max, 2 * r_max, 0], rgba=SHAFT_RGBA)


def _visual(body, *, name, type, size, rgba, fromto=None):
    g = body.add_geom(name=name, type=type, size=size, rgba=list(rgba))
    if fromto is not None:
        g.fromto = fromto
    g.contype, g.conaffinity, g.group, g.density, g.mass = 0, 0, VISUAL_GROUP, 0.0, 0.0
    return g


def _add_mass_tendons(spec, m, alpha):
    """−αM q̇ at the exported pose natively: M = LᵀDL (L unit lower-triangular over each dof's
    ancestors in the tree, MuJoCo's own sparsity), so αM = Σ_k α·D_k·L_kᵀL_k, i.e. one fixed
    tendon per dof k with coefficients L_k (dof k and its ancestors) and damping α·D_k. Exact at
    this pose (the linearisation the header reports); away from it M changes and the constant
    coefficients do not."""
    d = mujoco.MjData(m)
    mujoco.mj_forward(m, d)
    n = m.nv
    M = np.zeros((n, n))
    mujoco.mj_fullM(m, d, M)
    L, D = np.eye(n), np.zeros(n)
    for k in range(n - 1, -1, -1):            # eliminate from the leaves: no fill-in outside the ancestors
        anc = []
        j = int(m.dof_parentid[k])
        while j >= 0:
            anc.append(j)
            j = int(m.dof_parentid[j])
        D[k] = M[k, k]
        anc = np.array(sorted(anc), dtype=int)
        if anc.size:
            L[k, anc] = M[k, anc] / D[k]
            M[np.ix_(anc, anc)] -= D[k] * np.outer(L[k, anc], L[k, anc])
    joint = [mujoco.mj_id2name(m, mujoco.mjtObj.mjOBJ_JOINT, int(m.dof_jntid[i])) for i in range(n)]
    for k in range(n):
        t = spec.add_tendon(name=f"mass_damping:{joint[k]}", damping=alpha * float(D[k]), group=DAMPER_GROUP)
        for i in np.flatnonzero(L[k]):
            t.wrap_joint(joint[i], float(L[k, i]))
    return n


def _delivered(sim, m, h):
    """The file's own delivered damping at step h (its step map, no force added from Python),
    against the model's Rayleigh ratios, by the backend's measurement (:func:`step_map_damping`)."""
    dd = step_map_damping(m, h, 0.0, 0.0, None, DAMPING_MODES)
    w = 2 * np.pi * np.array(dd["frequency_hz"])
    zm = sim.alpha / (2 * w) + sim.beta * w / 2
    z = np.array(dd["zeta_delivered"])
    tol = DAMPING_TOLERANCE["rel"] * zm + DAMPING_TOLERANCE["abs"]
    excess = np.abs(z - zm) / tol
    return {"frequency_hz": dd["frequency_hz"], "zeta_delivered": [float(x) for x in z],
            "zeta_model": [float(x) for x in zm], "spectral_radius": dd["spectral_radius"],
            "within_tolerance": bool(excess.size == DAMPING_MODES and (excess <= 1).all()
                                     and dd["spectral_radius"] <= 1 + 1e-9),
            "source": dd["source"]}


def _header(sim, rec) -> str:
    m = sim.model
    g = m.gravity_plane()
    h = rec["step"]
    rows = "\n".join(
        f"       {f:9.4f} Hz   file {z:.5f}   backend {zb:.5f}   difference {z - zb:+.5f}"
        f"{f' ({(z - zb) / zb:+.1%})' if zb > 0 else ''}   model {zm:.5f}"
        for f, z, zb, zm in zip(rec["frequency_hz"], rec["zeta_delivered"], rec["zeta_backend"], rec["zeta_model"]))
    diffs = [(abs(z - zb), abs(z - zb) / zb if zb > 0 else float("inf"))
             for z, zb in zip(rec["zeta_delivered"], rec["zeta_backend"])]
    worst = (f"{max(a for a, _ in diffs):.5f}" + (f" ({max(r for _, r in diffs):.2%})" if all(
        r < float("inf") for _, r in diffs) else "")) if diffs else "none measured"
    verdict = ("within" if rec["within_tolerance"] else "NOT within")
    tol = DAMPING_TOLERANCE
    stiff = (f"joint damping (beta - h) k = {rec['beta_joint']:.4g} s x k on every spring (the discrete "
             f"integrator adds about h k itself)" if rec["beta_joint"] > 0 or sim.beta == 0 else
             f"joint damping 0: the step h = {h:g} s exceeds beta = {sim.beta:.4g} s, so the integrator's own "
             f"stiffness-proportional damping (about h k) is more than the model's")
    mass = (f"{rec['n_tendons']} fixed tendons (group {DAMPER_GROUP}) with damping alpha D_k and the coefficients "
            f"of M = L^T D L at this pose apply -alpha M qvel exactly at this pose" if sim.alpha > 0 else
            "alpha = 0: no mass-proportional part")
    return (
        f"<!-- flexchaos export: model {m.name!r} (hash {m.hash}), mujoco backend, approximation "
        f"{sim.approximation!r}, refine {sim.refine}, assembled at pose {rec['pose']} with the motors "
        f"locked by their servos (ctrl = 0 holds this pose). The mechanism plane is MuJoCo's x-y plane "
        f"(plane {m.linkage.plane!r}: x = {m.linkage.plane[0].upper()}, y = {m.linkage.plane[1].upper()}); "
        f"gravity ({g[0]:g}, {g[1]:g}, 0). Integrator discrete, step {h:g} s (steps tried: "
        f"{', '.join(f'{x:g}' for x in rec['steps_tried'])}).\n"
        f"     Geometry: {rec['ngeom']} visual geoms (group {VISUAL_GROUP}, no collisions, no mass: the bodies' "
        f"inertias are explicit).\n"
        f"     Damping: Rayleigh alpha = {sim.alpha:.6g} 1/s, beta = {sim.beta:.6g} s. Stiffness part: {stiff}. "
        f"Mass part: {mass}.\n"
        f"     Not represented: the tendons' coefficients are those of the mass matrix at this pose (away from "
        f"it M changes and they do not) and act on absolute velocities, the backend's alpha M on the velocities "
        f"relative to the rigid motion (the same at this frozen pose; driving the motors through ctrl would damp "
        f"the rigid motion too); the backend's explicit anti-damping force (for steps h > beta) has no MJCF form, "
        f"hence the short step; changing the timestep changes the damping (set joint damping to (beta - h) k). "
        f"Gravity is on; the pose is not its static equilibrium.\n"
        f"     Delivered damping ratios, measured when exporting (damped eigenvalues of this file's own step "
        f"map, gravity off; the backend's: its modal_damping at this pose; the model's: alpha/2w + beta w/2):\n"
        f"{rows}\n"
        f"     Largest difference from the backend: {worst}; the file is {verdict} the backend's run "
        f"tolerance ({tol['rel']:.0%} of the model's ratio + {tol['abs']:g}) at these modes; period error "
        f"(h against h/2) {', '.join(f'{x:+.2%}' for x in rec['frequency_error'])}. -->\n")
