"""The ``rod`` approximation: every flexible member a 1-D MuJoCo flex (discrete elastic rod).

Each member is cut at its stations (``elements × refine`` and its joint stations, as for the
chain). Every station is a flex vertex; neighbouring vertices are joined by flex edges whose
lengths are held by the flex edge equality (``mjEQ_FLEX``, solref time constant ``edge_tc``):
the rod is axially rigid, like the chain. Bending comes from MuJoCo's discrete-elastic-rod
elasticity with a **circle section** of the member's second moment, radius (4I/π)^¼, so that
E·πr⁴/4 = EI. The bending spring at a vertex between edges of lengths l₁, l₂ is 2EI/(l₁+l₂)
(measured; the chain's value). Circle sections need no twist state, so ``nplastic = 0`` and
``mjd_transitionFD`` is valid for the linearisation.

Degrees of freedom are maximal coordinates in the plane, all bodies children of the world:

* a free vertex is a point body with two world slides (x, y) and the lumped mass ρA·(l₁+l₂)/2;
* the member points that a joint ties together share one body (a *cluster*). Pins need nothing
  else: two flexes that share a vertex body transmit no moment, and loops close exactly without
  equality constraints. A ground pin puts the vertex on the world body, a motor on its shaft
  body (a hinge at the ground point, as in the chain);
* members joined by a ``rigid`` joint (or clamped by a motor) are *clamped* to a rigid body:
  a node body (slides x, y and a hinge) or the shaft. Each clamped member gets a pinned "ghost"
  vertex on that body at 0.01·l outside the clamp, so the first bending spring is
  2EI/(l + 0.01 l) ≈ 2EI/l: the clamp spring of the chain, with second-order convergence. A
  member clamped at an interior station is split there into two flexes.

Masses are lumped at the vertices (no rotary inertia of the pieces: this is what makes the
higher modes converge slower than the chain's). Hinge masses go to the cluster body. The
stiffness part of Rayleigh damping is the flex's own ``damping`` = β (stiffness-proportional; for
a circle section the in-plane value is exactly βK, unlike a box section, which gets √(k₁k₂)).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from ...errors import ModelError
from ...models.disjoint import DisjointSets
from ...models.schema import RobotModel, parse_point
from .build import SHAFT_INERTIA, member_stations, new_spec

GHOST = 0.01              # ghost edge length as a fraction of the adjacent edge
POINT_INERTIA = 1e-9      # inertia of point bodies (slides only: never used, must be valid)
#: Rotary inertia of a node body (a rigid joint's or a clamp's hinge) as a fraction of
#: Σ m_half (l/2)² over its half edges: 1/3 is the inertia those half edges would have as rigid
#: bars. It changes f1-f3 of the robot by < 1e-4 relative; much smaller values make M + h²K so
#: ill-conditioned that the discrete integrator's iterative M+K solve stops converging.
NODE_INERTIA_FRACTION = 1.0 / 3.0
#: Constraint/M+K solver settings of the rod (the M+K pre-solve converges on ``tolerance`` within
#: ``iterations``; 50 iterations are not enough at refine 8).
SOLVER_TOLERANCE, SOLVER_ITERATIONS = 1e-10, 200


@dataclass
class RodBuilt:
    """The compiled rod model and its maps to the neutral model (the attributes the run needs)."""

    spec: mujoco.MjSpec
    model: mujoco.MjModel
    motor_names: list[str]
    motor_dof: list[int]
    pos_act: list[int]
    vel_act: list[int]
    member_names: list[str]
    tool_member: str
    tool_ref: str
    dof_kinematics: list[tuple]       # per qvel index: ("x"|"y"|"axis", lk body, local r[, axis]) or ("angle", lk body)
    n_pieces: int
    n_vertices: int
    flexes: list[str] = field(default_factory=list)
    loops: list[str] = field(default_factory=list)
    kind: str = "rod"

    def rigid_qvel(self, lm):
        """Generalised velocities and accelerations (N × nv) of the rigid motion ``lm``."""
        N = lm.t.size
        qd, qdd = np.zeros((N, self.model.nv)), np.zeros((N, self.model.nv))
        for k, desc in enumerate(self.dof_kinematics):
            if desc[0] == "angle":                  # ("angle", body[, body of the parent's angle])
                _, w, al = lm.body(desc[1])
                qd[:, k], qdd[:, k] = w[:, 2], al[:, 2]
                if len(desc) > 2:
                    _, w0, al0 = lm.body(desc[2])
                    qd[:, k] -= w0[:, 2]
                    qdd[:, k] -= al0[:, 2]
            else:
                _, v, a = lm.point_local(desc[1], desc[2])
                if desc[0] == "axis":
                    e = desc[3]
                    qd[:, k], qdd[:, k] = v @ e, a @ e
                else:
                    i = 0 if desc[0] == "x" else 1
                    qd[:, k], qdd[:, k] = v[:, i], a[:, i]
        return qd, qdd


def section_radius(I: float) -> float:
    """Radius of the circle with second moment I: π r⁴/4 = I."""
    return (4.0 * I / math.pi) ** 0.25


def build_rod(model: RobotModel, motion0, *, refine: int = 8, timestep: float = 1e-4,
              integrator: str = "discrete", loop_tc: float = 1e-5, servo_kp: float = 1e8,
              beta: float = 0.0) -> RodBuilt:
    """The rod model assembled at the pose of sample 0 of ``motion0`` (a RigidMotion).
    ``loop_tc`` is the solref time constant of the flex edge-length equality constraints."""
    lm = motion0.linkage
    lk = lm.linkage
    stations = member_stations(model, refine)
    members = {m.name: m for m in model.members}
    EI = {m.name: model.bending_stiffness(m) for m in model.members}
    rhoA = {m.name: model.mass_per_length(m) for m in model.members}
    joints = list(model.linkage.joints)

    def station_index(member, s):
        return int(np.argmin(np.abs(stations[member] - s)))

    def lk_local(member, s):
        lay = lk.layout[member]
        return lay.body, lay.local(float(s))

    def world_point(member, s):
        b, r = lk_local(member, s)
        return lm.point_local(b, r)[0][0]

    angle = {m: float(lm.member_angle(m)[0][0]) for m in members}

    # ------------------------------------------------------------ clusters of member points
    points = DisjointSets()
    find, union = points.find, points.union

    def key(ref):
        member, s = parse_point(ref)
        return (member, station_index(member, s))

    for j in joints:
        if j.type in ("pin", "rigid"):
            union(key(j.a), key(j.b))
        elif j.type in ("ground_pin", "motor"):
            union(key(j.a), ("ground", j.ground))
        elif j.type == "slider":
            union(key(j.a), ("slider", j.name))
        else:
            raise ModelError([("linkage.joints", f"mujoco rod: joint type {j.type!r} of {j.name!r} is not supported")])
    clusters = points.groups()

    # rigid groups inside a cluster: member points clamped together (rigid joints, motor clamps)
    rigid_groups = DisjointSets()
    gfind = rigid_groups.find

    clamped: set = set()        # member points that are clamped to a rigid body
    for j in joints:
        if j.type == "rigid":
            ka, kb = key(j.a), key(j.b)
            rigid_groups.union(ka, kb)
            clamped |= {ka, kb}
        elif j.type == "motor":
            ka = key(j.a)
            rigid_groups.union(("shaft", j.name), ka)
            clamped.add(ka)

    spec = new_spec(model, timestep, integrator, SOLVER_TOLERANCE, SOLVER_ITERATIONS)
    spec.compiler.autolimits = True

    body_pos: dict[str, np.ndarray] = {"world": np.zeros(2)}
    bodies: dict[str, mujoco.MjsBody] = {"world": spec.worldbody}
    body_mass: dict[str, float] = {"world": 0.0}
    body_rot_inertia: dict[str, float] = {}
    dof_desc: dict[str, list] = {}         # body -> descriptors of its joints, in order
    point_body: dict = {}                   # member point key -> body name it sits on
    motor_names: list[str] = []

    def new_body(name, p, parent_name="world"):
        pp = body_pos[parent_name]
        b = bodies[parent_name].add_body(name=name, pos=[p[0] - pp[0], p[1] - pp[1], 0.0])
        bodies[name], body_pos[name], body_mass[name], body_rot_inertia[name] = b, np.asarray(p, float), 0.0, 0.0
        dof_desc[name] = []
        return b

    def add_slides(name, lkb, r, axes=("x", "y")):
        for ax in axes:
            e = {"x": [1, 0, 0], "y": [0, 1, 0]}[ax]
            bodies[name].add_joint(name=f"{ax}:{name}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=e)
            dof_desc[name].append((ax, lkb, r))

    def add_hinge(name, lkb, joint_name, relative_to=None):
        bodies[name].add_joint(name=joint_name, type=mujoco.mjtJoint.mjJNT_HINGE, axis=[0, 0, 1])
        dof_desc[name].append(("angle", lkb) if relative_to is None else ("angle", lkb, relative_to))

    group_body: dict = {}        # rigid-group root -> body name
    for ci, (root, pts) in enumerate(clusters.items()):
        mpts = sorted(p for p in pts if p[0] not in ("ground", "slider"))
        ground = [p[1] for p in pts if p[0] == "ground"]
        slider = [p[1] for p in pts if p[0] == "slider"]
        if len(ground) + len(slider) > 1:
            raise ModelError([("linkage.joints", f"mujoco rod: the point {mpts[0][0]} is held by two grounds")])
        m0, i0 = mpts[0]
        p = world_point(m0, stations[m0][i0])
        lkb, r = lk_local(m0, stations[m0][i0])
        groups = []
        for q in mpts:
            if q in clamped and gfind(q) not in groups:
                groups.append(gfind(q))
        motor_groups = [gr for gr in groups if gr[0] == "shaft"]
        if ground:
            base = "world"
            motors_here = [j for j in joints if j.type == "motor" and j.ground == ground[0]
                           and find(key(j.a)) == root]
            for j in motors_here:
                shaft = f"shaft:{j.name}"
                new_body(shaft, p)
                add_hinge(shaft, lk_local(*parse_point(j.a))[0], f"motor:{j.name}")
                group_body[gfind(("shaft", j.name))] = shaft
                motor_names.append(j.name)
            rest = [gr for gr in groups if gr not in motor_groups]
            if rest:
                # a rigid group pinned to the ground: a body with a hinge at the ground point
                for k, gr in enumerate(rest):
                    name = f"node:{ci}:{k}"
                    new_body(name, p)
                    member_of = next(q for q in mpts if q in clamped and gfind(q) == gr)
                    add_hinge(name, lk_local(member_of[0], 0.0)[0], f"pin:{name}")
                    group_body[gr] = name
        elif slider:
            j = next(j for j in joints if j.name == slider[0])
            base = f"slide:{j.name}"
            new_body(base, p)
            a = math.radians(j.axis_deg)
            e = np.array([math.cos(a), math.sin(a)])
            bodies[base].add_joint(name=f"slider:{j.name}", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[e[0], e[1], 0.0])
            dof_desc[base].append(("axis", lkb, r, e))
        else:
            base = f"point:{ci}" if not groups else f"node:{ci}:0"
            new_body(base, p)
            add_slides(base, lkb, r)
        if not ground:
            base_lkb = None
            for k, gr in enumerate(groups):
                member_of = next(q for q in mpts if q in clamped and gfind(q) == gr)
                glkb = lk_local(member_of[0], 0.0)[0]
                if k == 0 and not slider:
                    add_hinge(base, glkb, f"node:{base}")
                    group_body[gr], base_lkb = base, glkb
                else:                                   # a second rigid group pinned at the same point
                    name = f"node:{ci}:{k}"
                    new_body(name, p, base)
                    add_hinge(name, glkb, f"pin:{name}", relative_to=base_lkb)
                    group_body[gr] = name
        for q in mpts:
            point_body[q] = group_body[gfind(q)] if q in clamped else base
        for j in joints:
            if j.type in ("pin", "ground_pin", "slider") and find(key(j.a)) == root:
                if base != "world":                     # a hinge mass at a fixed point does nothing
                    body_mass[base] += model.hinge_mass(j)

    # ------------------------------------------------------------ members as flexes
    flexes, n_pieces, n_vert = [], 0, 0
    edge_half: dict[str, list] = {}      # body -> [(half mass, half length)] for node inertia
    for mname, mem in members.items():
        st = stations[mname]
        n = st.size - 1
        L = mem.length
        t = np.array([math.cos(angle[mname]), math.sin(angle[mname])])
        vb: dict[int, str] = {}
        for i in range(n + 1):
            q = (mname, i)
            if q in point_body:
                vb[i] = point_body[q]
            else:
                name = f"v:{mname}/{i}"
                p = world_point(mname, st[i])
                new_body(name, p)
                add_slides(name, *lk_local(mname, st[i]))
                vb[i] = name
        for i in range(n):                          # lumped masses
            l = (st[i + 1] - st[i]) * L
            for v in (vb[i], vb[i + 1]):
                body_mass[v] += rhoA[mname] * l / 2
                edge_half.setdefault(v, []).append((rhoA[mname] * l / 2, l / 2))
        cuts = [0] + [i for i in range(1, n) if (mname, i) in clamped] + [n]
        for a, b in zip(cuts[:-1], cuts[1:]):
            verts, vbody = [], []

            def vertex(body, p):
                verts.append(p - body_pos[body])
                vbody.append(body)

            if (mname, a) in clamped:
                l0 = (st[a + 1] - st[a]) * L
                vertex(vb[a], world_point(mname, st[a]) - GHOST * l0 * t)
            for i in range(a, b + 1):
                vertex(vb[i], world_point(mname, st[i]))
            if (mname, b) in clamped:
                l1 = (st[b] - st[b - 1]) * L
                vertex(vb[b], world_point(mname, st[b]) + GHOST * l1 * t)
            fname = f"rod:{mname}:{a}" if len(cuts) > 2 else f"rod:{mname}"
            f = spec.add_flex()
            f.name, f.dim = fname, 1
            f.vertbody = vbody
            f.vert = [c for p in verts for c in (p[0], p[1], 0.0)]
            f.elem = [k for i in range(len(verts) - 1) for k in (i, i + 1)]
            f.young, f.poisson = model.material.youngs_modulus, model.material.poisson
            f.section = mujoco.mjtFlexSection.mjFLEXSECTION_CIRCLE
            f.radius = section_radius(EI[mname] / model.material.youngs_modulus)
            f.damping = beta
            eq = spec.add_equality(name=f"edges:{fname}", type=mujoco.mjtEq.mjEQ_FLEX, name1=fname)
            eq.solref = [loop_tc, 1.0]
            flexes.append(fname)
            n_pieces += b - a
            n_vert += len(verts)

    # ------------------------------------------------------------ inertials
    for name, b in bodies.items():
        if name == "world":
            continue
        if name.startswith("shaft:"):
            b.mass, b.inertia = SHAFT_INERTIA + body_mass[name], [SHAFT_INERTIA] * 3
        else:
            J = NODE_INERTIA_FRACTION * sum(mh * lh * lh for mh, lh in edge_half.get(name, []))
            has_hinge = any(d[0] == "angle" for d in dof_desc[name])
            Jz = max(J, POINT_INERTIA) if has_hinge else POINT_INERTIA
            b.mass, b.inertia = max(body_mass[name], 1e-9), [Jz, Jz, Jz]     # only Izz acts (planar)
        b.ipos, b.iquat = [0.0, 0.0, 0.0], [1.0, 0.0, 0.0, 0.0]   # the default is not the body origin
        b.explicitinertial = True

    for name in motor_names:
        a = spec.add_actuator(name=f"servo:{name}", target=f"motor:{name}", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.set_to_position(kp=servo_kp)
        v = spec.add_actuator(name=f"damper:{name}", target=f"motor:{name}", trntype=mujoco.mjtTrn.mjTRN_JOINT)
        v.set_to_velocity(kv=2 * math.sqrt(servo_kp * SHAFT_INERTIA))

    # tool point and its neighbour on the same member (the tip edge gives the tangent angle)
    tool = model.serial.tool if model.serial is not None else f"{model.members[-1].name}.end"
    tmember, ts = parse_point(tool)
    k = station_index(tmember, ts)
    kp = k - 1 if k > 0 else k + 1
    for site, i in (("tool", k), ("tool_prev", kp)):
        q = (tmember, i)
        body = point_body.get(q, f"v:{tmember}/{i}")
        p = world_point(tmember, stations[tmember][i]) - body_pos[body]
        bodies[body].add_site(name=site, pos=[p[0], p[1], 0.0])

    mjm = spec.compile()
    if mjm.nplastic:
        raise ModelError([("members", f"mujoco rod: nplastic = {mjm.nplastic} (mjd_transitionFD would be wrong)")])
    descs = [None] * mjm.nv
    for jid in range(mjm.njnt):
        bname = mujoco.mj_id2name(mjm, mujoco.mjtObj.mjOBJ_BODY, mjm.jnt_bodyid[jid])
        first = mjm.body_jntadr[mjm.jnt_bodyid[jid]]
        descs[mjm.jnt_dofadr[jid]] = dof_desc[bname][jid - first]
    pos_act = [mujoco.mj_name2id(mjm, mujoco.mjtObj.mjOBJ_ACTUATOR, f"servo:{n}") for n in motor_names]
    vel_act = [mujoco.mj_name2id(mjm, mujoco.mjtObj.mjOBJ_ACTUATOR, f"damper:{n}") for n in motor_names]
    motor_dof = [int(mjm.jnt_dofadr[mujoco.mj_name2id(mjm, mujoco.mjtObj.mjOBJ_JOINT, f"motor:{n}")])
                 for n in motor_names]
    return RodBuilt(spec, mjm, motor_names, motor_dof, pos_act, vel_act, [m.name for m in model.members],
                    tmember, tool, descs, n_pieces, n_vert, flexes)
