"""Translation of the neutral model into an Exudyn system of ``ObjectANCFCable2D`` beams.

Every member is a chain of ANCF cable elements (``NodePoint2DSlope1`` nodes: position r and
slope r′ in the plane) cut at its meshing-hint stations (times ``refine``) and at the stations
where joints attach. The nodes' reference coordinates are the undeformed rigid geometry at the
start of the motion (or at the frozen pose), their initial displacements zero and their initial
velocities the rigid velocities, so the run starts elastically at rest while moving rigidly.

Joints:

* ``pin``: ``RevoluteJoint2D`` on the two node positions (linear in q);
* ``ground_pin``: ``RevoluteJoint2D`` from a ground point to the node position;
* ``rigid``: ``ObjectJointGeneric`` between ``MarkerBodyRigid`` markers on the two members'
  end elements, constraining the two plane translations and the rotation about the plane
  normal, with member b's axis at ``angle_deg`` from member a's (marker 0's frame is rotated
  by that angle);
* ``motor``: a hub (``NodeRigidBody2D``, all three coordinates prescribed by
  ``ObjectConnectorCoordinate``; the angle follows the motor angle through offset user
  functions), to which the member end is clamped by a JointGeneric as above;
* ``slider``: a ``CoordinateConstraint`` fixing the node coordinate normal to the axis (axes
  along x or y; the node's reference position lies on the axis), rotation free; the slider
  block's mass is the joint's hinge mass.

Joints with a ``clearance`` (``docs/clearance.md``): the two sides are not constrained. A pin's
journal (point a) and bearing (point b) keep their own positions; a slider's journal (point a)
is free and its bearing is the slider block, a ``NodePoint2D`` mass point held on the axis by a
``CoordinateConstraint``. Journal and bearing are joined by an
``ObjectConnectorCartesianSpringDamper`` (marker 0 the bearing, marker 1 the journal, so its
displacement is e = r_journal − r_bearing) whose Python ``springForceUserFunction`` returns the
contact force of :mod:`flexchaos.backends.contact` (:class:`Clearance`); the impact's approach
velocity is committed before every step by the pre-step hooks (``System.hooks``).

A ``rigid`` member gets no cable elements. Clamped to a motor it is the motor's hub body, and
joints on its points attach to the hub (``MarkerBodyPosition`` at the point's hub-frame position).
Without a motor (the all-rigid ``clearance_slider_crank``'s rod) it is a rigid body of its own
(``NodeRigidBody2D`` at its centre of mass, angle the member's, + ``ObjectRigidBody2D`` with the
member's mass and centroidal inertia, the hinge masses of ideal joints on its points folded in as
point masses; gravity as a ``LoadForceVector`` at the centre of mass), started on the rigid
motion with its velocity; its pins are ``RevoluteJoint2D`` on ``MarkerBodyPosition`` markers, an
ideal slider on one of its points an ``ObjectJointPrismatic2D`` (the point on the axis, rotation
free), a clearance slider's journal the body point. ``rigid`` joints on it are refused.

Loads and damping: gravity as ``LoadMassProportional`` on every element and ``LoadForceVector``
on the hinge masses (``ObjectMassPoint2D`` on the pin nodes). Rayleigh damping C = αM + βK: the
β part through the element's ``bendingDamping = β·EI`` and ``axialDamping = β·EA`` (strain
rates, hence objective); the α part as one ``ObjectGenericODE2`` with damping matrix αM over all
beam nodes plus the force +αM·v_rigid(t) (a user function), so that — as in the KED model — it
damps the velocities *relative to the rigid motion* and not the rigid motion itself.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import math

import numpy as np
from scipy.sparse import csr_matrix

import exudyn as exu
import exudyn.itemInterface as eii

from ...errors import SimulationError, UnsupportedFeature
from ...models.schema import RobotModel, parse_point
from ..contact import APPROACH_FLOOR, ContactLaw, approach_velocity, normal_law
from ..stations import member_stations


def _rot3(angle: float) -> list:
    c, s = np.cos(angle), np.sin(angle)
    return [[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]]


@dataclass
class System:
    """An assembled Exudyn system and the maps needed to read it."""

    SC: object
    mbs: object
    node_members: list = field(default_factory=list)    # member name per beam node
    node_station: list = field(default_factory=list)    # station s in [0, 1] per beam node
    member_nodes: dict = field(default_factory=dict)    # member -> [(s, node number)]
    member_elements: dict = field(default_factory=dict)  # member -> [(s_a, s_b, element, length)]
    beam_nodes: list = field(default_factory=list)      # beam node numbers (in order)
    hub_nodes: dict = field(default_factory=dict)       # motor name -> hub node number
    blocks: dict = field(default_factory=dict)          # clearance slider -> its block's node number
    rigid_bodies: dict = field(default_factory=dict)    # unclamped rigid member -> (node, body, centroid [m])
    n_elements: int = 0
    damping_object: int | None = None                   # the GenericODE2 of the αM term
    damping_matrix: np.ndarray | None = None           # its matrix αM (dense; Exudyn gets it sparse)
    motor_angle_connectors: dict = field(default_factory=dict)   # motor -> (connector, start angle)
    set_time: object = lambda t: None                   # updates time-dependent loads for a restart at t
    contacts: list = field(default_factory=list)        # Clearance per clearance joint
    hooks: list = field(default_factory=list)           # callables (mbs, t) run before every step
    clock: object = None        # (t) -> (the coming step's end time, go on after it), see simulator.StepClock

    def install_hooks(self) -> None:
        """One pre-step user function running every hook (the αM·v_rigid force, the contacts'
        commit, the progress bar) with the coming step's end time on ``clock`` (Exudyn's time
        without one), and stopping the run after the step when the clock says so."""
        hooks = list(self.hooks)
        if not hooks and self.clock is None:
            return
        clock = self.clock

        def pre_step(mbs, t):
            go = True
            if clock is not None:
                t, go = clock(t)
            for h in hooks:
                h(mbs, t)
            return go
        self.mbs.SetPreStepUserFunction(pre_step)

    def node_of(self, ref: str) -> int:
        member, s = parse_point(ref)
        for st, n in self.member_nodes[member]:
            if abs(st - s) < 1e-12:
                return n
        raise KeyError(ref)

    def body_point(self, ref: str):
        """(element, local x) of a member point, for body markers."""
        member, s = parse_point(ref)
        for sa, sb, e, le in self.member_elements[member]:
            if abs(s - sa) < 1e-12:
                return e, 0.0
            if abs(s - sb) < 1e-12:
                return e, le
        raise KeyError(ref)


class Clearance:
    """One clearance joint: the connector's force user function and the impact's memory.

    The user function (called in every Newton iteration) gives the force of
    :func:`~flexchaos.backends.contact.normal_law` along e/|e| (``ContactLaw.pin`` without
    friction) at the connector's e, ė with the approach velocity
    :func:`approach_velocity` gives for the step from the committed state; :meth:`commit`
    (before every step, from the converged state) moves the committed state on. Frictionless only:
    friction's moments need the journal's and the bearing's rotation, which a position connector
    does not carry (refused when the model is built)."""

    def __init__(self, joint: str, law: ContactLaw):
        self.joint, self.law = joint, law
        self.connector = -1
        self.delta, self.rate, self.approach = -law.radial, 0.0, 0.0     # the committed state
        self.calls = 0
        self.symbolic = None              # (the symbolic function, its named variables) when used
        self._chi = law.hysteresis
        self.h = 0.0                      # the internal step (set by the run), for the impact table
        self.impacts, self._open = [], -1   # rows of results.IMPACT_VARS; the row under way

    def _state(self, e, edot):
        d = math.hypot(e[0], e[1])
        return d - self.law.radial, ((e[0] * edot[0] + e[1] * edot[1]) / d if d > 0 else 0.0)

    def user_function(self, mbs, t, item, u, v, k, d, offset):
        """The force f_SD of the connector: minus the journal's force (Exudyn applies −f_SD to
        marker 1, the journal, and +f_SD to marker 0, the bearing)."""
        self.calls += 1
        delta, rate = self._state(u, v)
        if delta <= 0.0:
            return [0.0, 0.0, 0.0]
        trial = approach_velocity(self.delta, delta, self.rate, rate, self.approach)
        # frictionless: the law's normal force along n = e/|e| (pin_law's force is −F_n n)
        fn = normal_law(delta, rate, trial, self.law.stiffness, self.law.exponent, self._chi)[0]
        d = delta + self.law.radial
        return [fn * u[0] / d, fn * u[1] / d, 0.0]

    def use_symbolic(self, mbs) -> None:
        """Give the connector the same force as :meth:`user_function`, written in Exudyn's symbolic
        expressions (evaluated in C++: no Python in the Newton iterations); the committed state
        (δ, δ̇, v⁻) enters as named variables that :meth:`restore` sets. The expressions are
        :func:`approach_velocity` and :func:`normal_law` term by term (checked against them at
        random states in the tests)."""
        from exudyn.advancedUtilities import CreateSymbolicUserFunction
        es = exu.symbolic
        tag = f"{id(self):x}"
        var = [es.Real(f"{n}_{tag}", 0.0) for n in ("delta", "rate", "approach")]
        K, n, chi, c = self.law.stiffness, self.law.exponent, self._chi, self.law.radial

        def springForceUserFunction(mbs, t, itemNumber, displacement, velocity, stiffness, damping, offset):
            ux, uy = displacement[0], displacement[1]
            d = es.sqrt(ux * ux + uy * uy)
            dd = es.max(d, 1e-300)                     # the centred journal: no force, no division by 0
            delta = d - c
            rate = (ux * velocity[0] + uy * velocity[1]) / dd
            d0, r0, a0 = var
            s = -d0 / es.max(delta - d0, 1e-300)       # approach_velocity: the crossing's fraction of the step
            trial = es.IfThenElse(d0 > 0, a0, es.max(r0 + s * (rate - r0), 0.0))
            fn = K * es.pow(es.max(delta, 0.0), n) * (1.0 + chi * rate / es.max(trial, APPROACH_FLOOR))
            fn = es.IfThenElse(delta > 0, es.max(fn, 0.0), es.Real(0.0))       # normal_law: no adhesion
            return [fn * ux / dd, fn * uy / dd, 0.0]

        fn = CreateSymbolicUserFunction(mbs, springForceUserFunction, "springForceUserFunction",
                                        itemIndex=self.connector)
        mbs.SetObjectParameter(self.connector, "springForceUserFunction", fn)
        self.symbolic = (fn, var)
        self.restore(self.approach, self.delta, self.rate)

    def restore(self, approach, delta, rate) -> None:
        """Set the committed state (and the symbolic function's variables)."""
        self.approach, self.delta, self.rate = float(approach), float(delta), float(rate)
        if self.symbolic is not None:
            for v, x in zip(self.symbolic[1], (self.delta, self.rate, self.approach)):
                v.SetValue(x)

    def commit(self, mbs, t=None):
        """Before a step (Exudyn passes the coming step's end time t): the converged state at its
        start, t − h, becomes the memory; the impact table follows (start and end interpolated
        linearly in δ over the last step, peak force and penetration at the committed states)."""
        e = mbs.GetObjectOutput(self.connector, exu.OutputVariableType.Displacement)
        ed = mbs.GetObjectOutput(self.connector, exu.OutputVariableType.Velocity)
        delta, rate = self._state(e, ed)
        approach = approach_velocity(self.delta, delta, self.rate, rate, self.approach)
        if t is not None and self.h > 0:
            now = float(t) - self.h
            if delta > 0.0 >= self.delta:
                self._open = len(self.impacts)
                self.impacts.append([float(self.index), now - self.h * delta / (delta - self.delta), approach,
                                     0.0, math.nan, 0.0])
            elif delta <= 0.0 < self.delta and self._open >= 0:
                self.impacts[self._open][4] = now - self.h * (-delta) / (self.delta - delta)
                self._open = -1
            if delta > 0.0 and self._open >= 0:
                row = self.impacts[self._open]
                fn = normal_law(delta, rate, approach, self.law.stiffness, self.law.exponent, self._chi)[0]
                row[3], row[5] = max(row[3], fn), max(row[5], delta)
        self.restore(approach, delta, rate)


def friction_refusal(model: RobotModel) -> str | None:
    """Why this backend does not build ``model``'s clearance friction, naming every clearance joint
    with friction > 0 and its coefficient (None if all are frictionless): the law's moments,
    −R_j F_t on the journal and (R_j + c) F_t on the bearing, need the two sides' rotations and
    a torque on them, which the position connector (``ObjectConnectorCartesianSpringDamper``)
    does not carry."""
    rough = [j for j in model.clearance_joints() if j.clearance.friction > 0]
    if not rough:
        return None
    return (", ".join(f"clearance joint {j.name!r} has friction {j.clearance.friction:g}" for j in rough)
            + ": the friction's moments need the journal's and the bearing's rotation, which the position connector "
              "of this backend does not carry; only frictionless clearances are built")


def rigid_node_states(model, linkage, lmotion, stations) -> dict:
    """Rigid nodal coordinates [x, y, x′, y′] (slope = unit tangent), their rates and
    accelerations at every member station on the motion's time grid: member -> 3 arrays
    (N, n_stations, 4)."""
    out = {}
    for m in model.members:
        phi, w, al = (a[:, None] for a in lmotion.member_angle(m.name))
        c, s = np.cos(phi), np.sin(phi)
        b, lay = linkage.body_of[m.name], linkage.layout[m.name]
        pts = [lmotion.point_local(b, lay.local(st)) for st in stations[m.name]]
        p, v, a = (np.stack([x[i] for x in pts], axis=1) for i in range(3))    # (N, n_st, 2)
        ones = np.ones((1, len(pts)))
        q = np.concatenate([p, np.stack([c * ones, s * ones], -1)], -1)
        qd = np.concatenate([v, np.stack([-w * s * ones, w * c * ones], -1)], -1)
        qdd = np.concatenate([a, np.stack([(-al * s - w**2 * c) * ones, (al * c - w**2 * s) * ones], -1)], -1)
        out[m.name] = (q, qd, qdd)
    return out


def build_system(model: RobotModel, linkage, motion, *, refine: int = 2, motor_offsets=None,
                 alpha: float = 0.0, beta: float = 0.0, rigid_velocity=None,
                 hinge_masses: bool = True, contact_function: str = "python") -> System:
    """Build and assemble the system at sample 0 of ``motion`` (a RigidMotion).

    ``motor_offsets``: None (motors locked) or dict motor name -> (angle(t), rate(t)) callables
    giving the absolute motor angle: the hub angle connector then gets them as offset user
    functions (Python called in every Newton iteration); with ``motor_offsets="table"`` its
    ``offset`` parameter is left for the caller to set before each step
    (``System.motor_angle_connectors``), so no Python runs inside the Newton loop. ``rigid_velocity``: callable t -> rigid nodal velocities of
    all beam coordinates (in beam-node order), needed when ``alpha`` > 0 to damp only the
    motion relative to the rigid one; None damps absolute velocities. ``contact_function``: the
    clearance connectors' force as the Python user function (``"python"``) or as the same law in
    Exudyn's symbolic expressions (``"symbolic"``, :meth:`Clearance.use_symbolic`)."""
    why = friction_refusal(model)
    if why:
        raise UnsupportedFeature(f"exudyn: {why}")
    SC = exu.SystemContainer()
    mbs = SC.AddSystem()
    sysm = System(SC, mbs)
    g = model.gravity_plane()
    stations = member_stations(model, refine)
    rigid = rigid_node_states(model, linkage, motion.linkage, stations)

    ground = mbs.AddObject(eii.ObjectGround(referencePosition=[0, 0, 0]))
    ground_node = mbs.AddNode(eii.NodePointGround(referenceCoordinates=[0, 0, 0]))
    ground_coord = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=ground_node, coordinate=0))

    rigid_members = {m.name for m in model.members if m.rigid}
    # a rigid member clamped to a motor is its hub body (below); one without a motor a rigid body
    hub_of = {}      # rigid member -> (hub body, station of the clamp)
    for m in model.members:
        if m.rigid:
            sysm.member_nodes[m.name], sysm.member_elements[m.name] = [], []
            continue
        q0, v0 = rigid[m.name][0][0], rigid[m.name][1][0]
        nodes = []
        for i, st in enumerate(stations[m.name]):
            n = mbs.AddNode(eii.NodePoint2DSlope1(referenceCoordinates=list(q0[i]),
                                                  initialCoordinates=[0.0] * 4,
                                                  initialVelocities=list(v0[i])))
            nodes.append((st, n))
            sysm.node_members.append(m.name)
            sysm.node_station.append(st)
            sysm.beam_nodes.append(n)
        sysm.member_nodes[m.name] = nodes
        rhoA, EA, EI = model.mass_per_length(m), model.axial_stiffness(m), model.bending_stiffness(m)
        els = []
        for (sa, na), (sb, nb) in zip(nodes[:-1], nodes[1:]):
            le = (sb - sa) * m.length
            e = mbs.AddObject(eii.ObjectANCFCable2D(nodeNumbers=[na, nb], length=le, massPerLength=rhoA,
                                                    bendingStiffness=EI, axialStiffness=EA,
                                                    bendingDamping=beta * EI, axialDamping=beta * EA))
            if any(g):
                mk = mbs.AddMarker(eii.MarkerBodyMass(bodyNumber=e))
                mbs.AddLoad(eii.LoadMassProportional(markerNumber=mk, loadVector=[g[0], g[1], 0.0]))
            els.append((sa, sb, e, le))
        sysm.member_elements[m.name] = els
        sysm.n_elements += len(els)

    for m in model.members:
        if m.rigid and m.name not in clamped_members(model):
            sysm.rigid_bodies[m.name] = _add_rigid_body(mbs, model, m, linkage, motion.linkage, g)

    def node_marker(ref):
        member, s = parse_point(ref)
        if member in sysm.rigid_bodies:
            node, body, xc = sysm.rigid_bodies[member]
            x = s * model.member(member).length - xc
            return mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=body, localPosition=[x, 0.0, 0.0]))
        if member in rigid_members:
            body, s0 = hub_of[member]
            x = (s - s0) * model.member(member).length
            return mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=body, localPosition=[x, 0.0, 0.0]))
        return mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=sysm.node_of(ref)))

    def rigid_marker(ref, angle=0.0):
        """Rigid marker at a member point; its frame is rotated by ``angle`` from the tangent."""
        e, x = sysm.body_point(ref)
        HT = np.eye(4)
        HT[:3, :3], HT[0, 3] = _rot3(angle), x
        return mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=e, localHT=HT))

    def ground_marker(point):
        p = model.linkage.ground_points[point]
        return mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=ground, localPosition=[p[0], p[1], 0.0]))

    def add_clearance(j, bearing_marker, journal_marker):
        c = Clearance(j.name, ContactLaw.from_clearance(j.clearance))
        c.index = len(sysm.contacts)
        c.connector = mbs.AddObject(eii.ObjectConnectorCartesianSpringDamper(
            markerNumbers=[bearing_marker, journal_marker], springForceUserFunction=c.user_function))
        sysm.contacts.append(c)

    on_rigid = [j for j in model.linkage.joints if j.type != "motor"
                and any(parse_point(r)[0] in rigid_members for r in (j.a, j.b) if r is not None)]
    for j in [j for j in model.linkage.joints if j not in on_rigid] + on_rigid:   # hubs before joints on rigid members
        if j.type == "pin" and j.clearance is not None:
            add_clearance(j, node_marker(j.b), node_marker(j.a))
        elif j.type == "pin":
            mbs.AddObject(eii.RevoluteJoint2D(markerNumbers=[node_marker(j.a), node_marker(j.b)]))
        elif j.type == "ground_pin":
            mbs.AddObject(eii.RevoluteJoint2D(markerNumbers=[ground_marker(j.ground), node_marker(j.a)]))
        elif j.type == "slider":
            ax = j.axis_deg % 180.0
            if min(ax, abs(ax - 90.0), 180.0 - ax) > 1e-9:
                raise SimulationError(f"exudyn: slider {j.name!r}: only axes along x or y are supported, got {j.axis_deg} deg")
            comp = 1 if abs(ax - 90.0) > 1e-9 else 0
            if j.clearance is None and parse_point(j.a)[0] in sysm.rigid_bodies:
                # the body point on the axis through the ground point, rotation free (the ground
                # marker is marker 1: the constraint's normal is in its frame, fixed)
                normal = [0.0, 1.0, 0.0] if comp == 1 else [1.0, 0.0, 0.0]
                p = model.linkage.ground_points[j.ground]
                mg = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=ground, localPosition=[p[0], p[1], 0.0]))
                member, s_j = parse_point(j.a)
                node, body, xc = sysm.rigid_bodies[member]
                mr = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=body, localPosition=[s_j * model.member(member).length - xc, 0.0, 0.0]))
                mbs.AddObject(eii.ObjectJointPrismatic2D(markerNumbers=[mr, mg], axisMarker0=[1.0, 0.0, 0.0],
                                                         normalMarker1=normal, constrainRotation=False))
                continue
            if j.clearance is None:
                mk = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=sysm.node_of(j.a), coordinate=comp))
                mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[ground_coord, mk]))
                continue
            # the block: a mass point on the axis through the journal's start, moving with its
            # rigid velocity along the axis
            p0, v0 = (x[0] for x in motion.linkage.point(j.a)[:2])
            e_ax = np.zeros(2)
            e_ax[1 - comp] = 1.0
            block = mbs.AddNode(eii.NodePoint2D(referenceCoordinates=list(map(float, p0)),
                                                initialVelocities=list(map(float, (v0 @ e_ax) * e_ax))))
            mass = model.hinge_mass(j)
            mbs.AddObject(eii.ObjectMassPoint2D(nodeNumber=block, mass=mass))
            mb = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=block))
            if any(g):
                mbs.AddLoad(eii.LoadForceVector(markerNumber=mb, loadVector=[mass * g[0], mass * g[1], 0.0]))
            mk = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=block, coordinate=comp))
            mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[ground_coord, mk]))
            sysm.blocks[j.name] = block
            add_clearance(j, mb, node_marker(j.a))
        elif j.type == "rigid":
            if any(parse_point(r)[0] in sysm.rigid_bodies for r in (j.a, j.b)):
                raise UnsupportedFeature(f"exudyn: rigid joint {j.name!r} on an unclamped rigid member: a rigid member "
                                         "without a motor is built as a rigid body with pins and sliders only")
            mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[rigid_marker(j.a, np.radians(j.angle_deg)),
                                                                rigid_marker(j.b)],
                                                 constrainedAxes=[1, 1, 0, 0, 0, 1]))
        elif j.type == "motor":
            k = motion.motor_names.index(j.name)
            th0, w0 = float(motion.motor_angle[0, k]), float(motion.motor_rate[0, k])
            member = parse_point(j.a)[0]
            phi0 = float(motion.linkage.member_angle(member)[0][0])
            p = model.linkage.ground_points[j.ground]
            hub = mbs.AddNode(eii.NodeRigidBody2D(referenceCoordinates=[p[0], p[1], phi0],
                                                  initialVelocities=[0.0, 0.0, w0]))
            body = mbs.AddObject(eii.ObjectRigidBody2D(nodeNumber=hub, mass=1e-3, inertia=1e-6))
            sysm.hub_nodes[j.name] = hub
            for c in range(3):
                mc = mbs.AddMarker(eii.MarkerNodeCoordinate(nodeNumber=hub, coordinate=c))
                kw = {}
                if c == 2 and isinstance(motor_offsets, dict):
                    ang, rate = motor_offsets[j.name]
                    kw = dict(offsetUserFunction=lambda mbs_, t, item, off, ang=ang, th0=th0: float(ang(t)) - th0,
                              offsetUserFunction_t=lambda mbs_, t, item, off, rate=rate: float(rate(t)))
                conn = mbs.AddObject(eii.ObjectConnectorCoordinate(markerNumbers=[ground_coord, mc], **kw))
                if c == 2:
                    sysm.motor_angle_connectors[j.name] = (conn, th0)
            if member in rigid_members:       # the hub body is the rigid member
                hub_of[member] = (body, parse_point(j.a)[1])
                continue
            mhub = mbs.AddMarker(eii.MarkerBodyRigid(bodyNumber=body, localPosition=[0.0, 0.0, 0.0]))
            mbs.AddObject(eii.ObjectJointGeneric(markerNumbers=[mhub, rigid_marker(j.a)],
                                                 constrainedAxes=[1, 1, 0, 0, 0, 1]))

    if hinge_masses:
        for j in model.linkage.joints:
            mass = model.hinge_mass(j)
            if j.type == "slider" and j.clearance is not None:
                continue                      # the block carries it
            member = parse_point(_mass_point(j))[0]
            if member in sysm.rigid_bodies:
                continue                      # folded into the rigid body
            if member in hub_of:
                continue                      # on a motor-clamped rigid member (the hub): it moves on the
                #                               prescribed motion and enters no free coordinate's equation
            if mass > 0:
                # a clearance pin's bearing mass sits on its bearing side (point b), as in fe
                n = sysm.node_of(_mass_point(j))
                mbs.AddObject(eii.ObjectMassPoint2D(nodeNumber=n, mass=mass))
                if any(g):
                    mk = mbs.AddMarker(eii.MarkerNodePosition(nodeNumber=n))
                    mbs.AddLoad(eii.LoadForceVector(markerNumber=mk, loadVector=[mass * g[0], mass * g[1], 0.0]))

    if contact_function == "symbolic":
        for c in sysm.contacts:
            c.use_symbolic(mbs)
    mbs.Assemble()
    sysm.hooks.extend(c.commit for c in sysm.contacts)
    if alpha > 0 and sysm.beam_nodes:          # structural damping of the beams (none: nothing to damp)
        _add_mass_damping(sysm, alpha, rigid_velocity)
    return sysm


def clamped_members(model) -> set:
    """The members a motor clamps (a rigid one becomes its hub body)."""
    return {parse_point(j.a)[0] for j in model.linkage.joints if j.type == "motor"}


def _mass_point(j) -> str:
    """Where a joint's hinge mass sits: a clearance pin's on its bearing side (point b), as in fe;
    every other joint's on point a."""
    return j.b if j.type == "pin" and j.clearance is not None else j.a


def rigid_body_inertia(model, m) -> tuple[float, float, float]:
    """(mass, centroid [m from the start], centroidal inertia) of an unclamped rigid member with the
    hinge masses of the joints on its points (a clearance slider's block excepted) as point masses:
    the member's own as fe takes them (mass ρA·L, centroid at mid-length and inertia of the mass
    distribution where the model gives none)."""
    mass = model.mass_per_length(m) * m.length
    xc = m.centroid if m.centroid is not None else 0.5 * m.length
    J = (m.inertia if m.inertia is not None
         else model.mass_per_length(m) * m.length ** 3 / 12.0 * (1 + 4 * m.density_shape() / 15))
    points = [(mass, xc, J)]
    for j in model.linkage.joints:
        if j.type == "slider" and j.clearance is not None:
            continue
        mj = model.hinge_mass(j)
        member, s = parse_point(_mass_point(j)) if j.a is not None else (None, 0.0)
        if mj > 0 and member == m.name:
            points.append((mj, s * m.length, 0.0))
    M = sum(p[0] for p in points)
    x = sum(p[0] * p[1] for p in points) / M
    return M, x, sum(p[2] + p[0] * (p[1] - x) ** 2 for p in points)


def _add_rigid_body(mbs, model, m, linkage, lmotion, g):
    """An unclamped rigid member as a rigid body at its centre of mass, on the rigid motion at the
    motion's first sample: (node, body, centroid)."""
    mass, xc, J = rigid_body_inertia(model, m)
    b, lay = linkage.body_of[m.name], linkage.layout[m.name]
    p, v, _ = (x[0] for x in lmotion.point_local(b, lay.local(xc / m.length)))
    phi, w, _ = (float(x[0]) for x in lmotion.member_angle(m.name))
    node = mbs.AddNode(eii.NodeRigidBody2D(referenceCoordinates=[float(p[0]), float(p[1]), phi],
                                           initialVelocities=[float(v[0]), float(v[1]), w]))
    body = mbs.AddObject(eii.ObjectRigidBody2D(nodeNumber=node, mass=mass, inertia=J))
    if any(g):
        mk = mbs.AddMarker(eii.MarkerBodyPosition(bodyNumber=body, localPosition=[0.0, 0.0, 0.0]))
        mbs.AddLoad(eii.LoadForceVector(markerNumber=mk, loadVector=[mass * g[0], mass * g[1], 0.0]))
    return node, body, xc


def beam_coordinate_index(sysm: System) -> np.ndarray:
    """Global ODE2 indices of all beam-node coordinates, in beam-node order (n_nodes*4)."""
    return np.concatenate([np.asarray(sysm.mbs.systemData.GetNodeLTGODE2(n)) for n in sysm.beam_nodes])


def _sparse(A) -> "exu.MatrixContainer":
    mc = exu.MatrixContainer()
    mc.SetWithSparseMatrix(A)
    return mc


def _add_mass_damping(sysm: System, alpha: float, rigid_velocity):
    """αM over all beam nodes (M: the assembled beams and hinge masses, constant for ANCF),
    stored sparse (as a dense matrix, Exudyn's Jacobian of this one object cost 2/3 of the solver).
    With ``rigid_velocity``, the force +αM·v_rigid is refreshed before every step (at the end
    time of the step, which is where the implicit solver enforces the equations), so that the
    term damps the velocity relative to the rigid motion; a constant within a step, it costs no
    Jacobian evaluations."""
    mbs = sysm.mbs
    M = mbs.ComputeLinearizedSystem()[0]
    idx = beam_coordinate_index(sysm)
    D = alpha * np.asarray(M)[np.ix_(idx, idx)]
    n = idx.size
    f0 = D @ rigid_velocity(0.0) if rigid_velocity is not None else np.zeros(n)
    obj = mbs.AddObject(eii.ObjectGenericODE2(nodeNumbers=list(sysm.beam_nodes), massMatrix=_sparse(csr_matrix((n, n))),
                                              stiffnessMatrix=_sparse(csr_matrix((n, n))), dampingMatrix=_sparse(csr_matrix(D)),
                                              forceVector=list(f0)))
    sysm.damping_object, sysm.damping_matrix = obj, D
    mbs.Assemble()
