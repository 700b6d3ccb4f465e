"""The neutral model format: pydantic v2 models, ``extra="forbid"``, frozen.

A model describes the robot (material, members, planar linkage, serial DH chain, poses, motion,
damping) and not how any backend discretises it; ``Member.elements`` is a meshing hint that a
backend may refine. All quantities are SI. See ``models/controllable_robot.yaml``.

Point references name a point on a member: ``"<member>.start"``, ``"<member>.end"`` or
``"<member>@<s>"`` with ``0 <= s <= 1`` the fraction of the length from the start.
"""

from __future__ import annotations

import hashlib
import json
import math
import re
from typing import Annotated, Literal, Optional, Union

from pydantic import BaseModel, ConfigDict, Field, field_validator, model_serializer, model_validator

PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegFloat = Annotated[float, Field(ge=0, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
Name = Annotated[str, Field(min_length=1, pattern=r"^[A-Za-z_][A-Za-z0-9_]*$")]

_POINT_RE = re.compile(r"^(?P<member>[A-Za-z_][A-Za-z0-9_]*)(?:\.(?P<end>start|end)|@(?P<s>[0-9.eE+-]+))$")


class _Base(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)


def parse_point(ref: str) -> tuple[str, float]:
    """``"rear_arm@0.5"`` -> ``("rear_arm", 0.5)``; ``"x.start"`` -> ``("x", 0.0)``."""
    m = _POINT_RE.match(ref)
    if not m:
        raise ValueError(f"point reference must be '<member>.start', '<member>.end' or '<member>@<s>', got {ref!r}")
    if m["end"]:
        return m["member"], 0.0 if m["end"] == "start" else 1.0
    s = float(m["s"])
    if not (0.0 <= s <= 1.0) or math.isnan(s):
        raise ValueError(f"station s in {ref!r} must be in [0, 1]")
    return m["member"], s


class Material(_Base):
    name: str
    youngs_modulus: PositiveFloat = Field(description="E [Pa]")
    density: PositiveFloat = Field(description="rho [kg/m^3]")
    poisson: Annotated[float, Field(ge=0, lt=0.5)] = 0.3


class Member(_Base):
    """A straight, uniform beam. Its area is ``area`` or, if absent, ``mass / (density*length)``;
    its second moment is ``second_moment`` or, if absent, the model's section rule."""

    name: Name
    length: PositiveFloat
    mass: Optional[PositiveFloat] = None
    centroid: Optional[NonNegFloat] = Field(None, description="distance of the centre of mass from the start [m]")
    inertia: Optional[PositiveFloat] = Field(None, description="moment of inertia about the centroid [kg m^2]")
    elements: Annotated[int, Field(ge=1, le=200)] = Field(1, description="meshing hint (elements along the member)")
    area: Optional[PositiveFloat] = None
    second_moment: Optional[PositiveFloat] = None
    rigid: bool = Field(False, description="a rigid member (no elastic deformation), e.g. a driven crank")
    mass_distribution: Optional[Literal["uniform", "match_inertia"]] = Field(
        None, description="how the mass is spread along the member: 'uniform' (the default) or 'match_inertia': "
                          "the symmetric quadratic line density whose centroidal inertia is 'inertia'")
    source: Optional[str] = Field(None, description="where the numbers come from")

    @model_validator(mode="after")
    def _check(self):
        if self.mass is None and self.area is None:
            raise ValueError("needs 'mass' or 'area'")
        if self.centroid is not None and self.centroid > self.length:
            raise ValueError(f"centroid {self.centroid} lies beyond the length {self.length}")
        if self.mass_distribution == "match_inertia":
            if self.mass is None or self.inertia is None:
                raise _located(["mass_distribution"], "'match_inertia' needs the member's 'mass' and 'inertia'")
            if self.centroid is not None and abs(self.centroid - 0.5 * self.length) > 1e-9 * self.length:
                raise _located(["mass_distribution"], f"'match_inertia' spreads the mass symmetrically: the centroid "
                                                      f"must be at mid-length {0.5 * self.length:g} m, got {self.centroid:g} m")
            r = self.inertia_ratio
            if not INERTIA_RATIO_RANGE[0] <= r <= INERTIA_RATIO_RANGE[1]:
                raise _located(["mass_distribution"], f"'match_inertia': inertia {self.inertia:g} kg m^2 is {r:.3g} x that "
                               f"of a uniform bar (m L^2/12 = {self.mass * self.length**2 / 12:.4g}); a non-negative "
                               f"symmetric quadratic density reaches {INERTIA_RATIO_RANGE[0]:g} to {INERTIA_RATIO_RANGE[1]:g} x")
        return self

    @property
    def inertia_ratio(self) -> float:
        """The printed centroidal inertia against a uniform bar's m L²/12 (needs mass and inertia)."""
        return self.inertia / (self.mass * self.length**2 / 12.0)

    def density_shape(self) -> float:
        """β of the line density ρA(ξ) = ρĀ·[1 + β(ξ² − 1/3)], ξ = 2s − 1 the place along the member
        from −1 (start) to 1 (end): the mean is ρĀ (mass unchanged), the centroid stays at mid-length
        and the centroidal inertia is m L²/12 · (1 + 4β/15). 0 for a uniform member; for
        'match_inertia' the β that gives ``inertia`` (β in [−1.5, 3] keeps the density ≥ 0)."""
        if self.mass_distribution != "match_inertia":
            return 0.0
        return 3.75 * (self.inertia_ratio - 1.0)

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        # a uniform member without the field dumps as before mass distributions existed (same content hash)
        out = handler(self)
        if isinstance(out, dict) and "mass_distribution" in out and out["mass_distribution"] is None:
            del out["mass_distribution"]
        return out


# inertia / (m L²/12) reachable by ρĀ[1 + β(ξ² − 1/3)] ≥ 0: β from −1.5 (zero at the ends) to 3 (zero at the middle)
INERTIA_RATIO_RANGE = (1.0 - 4.0 * 1.5 / 15.0, 1.0 + 4.0 * 3.0 / 15.0)


class SectionRule(_Base):
    """Second moment of members without an explicit one: ``I = stiffness_factor * A**2 / 12``
    (a solid square of the member's area, scaled by one calibrated factor)."""

    rule: Literal["square_scaled"] = "square_scaled"
    stiffness_factor: PositiveFloat = 1.0
    calibration: Optional[dict] = Field(None, description="how stiffness_factor was obtained (written by `flexchaos calibrate`)")


class Clearance(_Base):
    """A radial clearance in a pin (or a slider's pin): the journal centre moves freely inside a
    circle of radius ``radial`` around the bearing centre and is pushed back by a continuous
    contact force when it penetrates the wall by δ = |e| − radial > 0:

    F_n = stiffness · δ^exponent · (1 + χ δ̇/δ̇⁻), with δ̇⁻ the approach velocity at the start of the
    impact and χ = 3(1 − restitution²)/4 (``law: lankarani_nikravesh``, Lankarani & Nikravesh 1990,
    accurate for restitution near 1) or χ = 8(1 − restitution)/(5 restitution) (``law: flores``,
    Flores et al. 2011, for lower restitution); F_n is never negative (no adhesion). Friction:
    Coulomb with coefficient ``friction``, regularised linearly below ``friction_velocity`` of slip
    (Ambrósio 2002 with v0 = 0); the slip includes the journal's rotation in the bearing, so a
    joint with friction needs ``journal_radius``. The law itself: ``flexchaos.backends.contact``."""

    radial: PositiveFloat = Field(description="radial clearance c = R_bearing - R_journal [m]")
    stiffness: PositiveFloat = Field(description="contact stiffness K [N/m^exponent]")
    exponent: Annotated[float, Field(ge=1.0, le=3.0, allow_inf_nan=False)] = Field(
        1.5, description="force exponent n (1.5: Hertz)")
    restitution: Annotated[float, Field(gt=0.0, le=1.0, allow_inf_nan=False)] = Field(
        description="coefficient of restitution c_r, 0 < c_r <= 1")
    friction: Annotated[float, Field(ge=0.0, le=1.0, allow_inf_nan=False)] = Field(
        0.0, description="Coulomb friction coefficient, 0..1")
    law: Literal["lankarani_nikravesh", "flores"] = Field(
        "lankarani_nikravesh", description="hysteresis damping law of the normal force")
    friction_velocity: PositiveFloat = Field(
        1e-4, description="slip velocity below which friction is scaled down linearly [m/s]")
    journal_radius: Optional[PositiveFloat] = Field(
        None, description="journal (pin) radius [m]: the lever of the friction force; needed when friction > 0")
    source: Optional[str] = Field(None, description="where the numbers come from")

    @model_validator(mode="after")
    def _check(self):
        if self.friction > 0 and self.journal_radius is None:
            raise _located(["journal_radius"], f"friction {self.friction:g} > 0 needs 'journal_radius' "
                                               "(the lever of the friction force)")
        return self


class Joint(_Base):
    """``pin``: two member points share position, rotate freely.
    ``rigid``: two member points share position and rotation; member b's axis is at
    ``angle_deg`` (counter-clockwise) from member a's.
    ``ground_pin``: a member point pinned to a ground point.
    ``motor``: a member point clamped to a motor shaft at a ground point; the motor sets the
    member's absolute angle (locked for modes, prescribed along a motion).
    ``slider``: a member point moves along the line through a ground point at ``axis_deg``
    (counter-clockwise from x), rotation free; ``bearing_mass`` is then the slider block's mass.

    ``clearance`` (pin and slider joints only): the joint's pin has a radial clearance
    (:class:`Clearance`); on a slider the journal is the member point and the bearing is the slider
    block (a point mass, ``bearing_mass`` > 0, moving on the axis). Absent: an ideal joint."""

    name: Name
    type: Literal["pin", "rigid", "ground_pin", "motor", "slider"]
    a: str
    b: Optional[str] = None
    ground: Optional[Name] = None
    angle_deg: Optional[Finite] = None
    axis_deg: Optional[Finite] = Field(None, description="slider axis direction [deg]")
    bearing_mass: Optional[NonNegFloat] = Field(None, description="lumped mass at this hinge [kg]; default from model.bearings")
    clearance: Optional[Clearance] = Field(None, description="radial clearance of the pin (pin and slider joints); absent: ideal")
    torsional_stiffness: Optional[PositiveFloat] = Field(
        None, description="motor and rigid joints: a torsional spring [N m/rad] between the member and the motor "
                          "shaft (motor) or between the two members (rigid) instead of a rigid connection of "
                          "their rotations; absent: rigid")

    @field_validator("a", "b")
    @classmethod
    def _point(cls, v):
        if v is not None:
            parse_point(v)
        return v

    @model_validator(mode="after")
    def _fields(self):
        two = self.type in ("pin", "rigid")
        if two and self.b is None:
            raise ValueError(f"a '{self.type}' joint needs 'b'")
        if not two and self.b is not None:
            raise ValueError(f"a '{self.type}' joint takes no 'b'")
        if not two and self.ground is None:
            raise ValueError(f"a '{self.type}' joint needs 'ground'")
        if two and self.ground is not None:
            raise ValueError(f"a '{self.type}' joint takes no 'ground'")
        if self.type == "rigid" and self.angle_deg is None:
            raise ValueError("a 'rigid' joint needs 'angle_deg'")
        if self.type != "rigid" and self.angle_deg is not None:
            raise ValueError(f"'angle_deg' applies only to rigid joints, not '{self.type}'")
        if (self.type == "slider") != (self.axis_deg is not None):
            raise ValueError("a 'slider' joint needs 'axis_deg'" if self.type == "slider"
                             else f"'axis_deg' applies only to slider joints, not '{self.type}'")
        if self.clearance is not None and self.type not in ("pin", "slider"):
            raise _located(["clearance"], f"a clearance applies only to pin and slider joints, not '{self.type}'")
        if self.torsional_stiffness is not None and self.type not in ("motor", "rigid"):
            raise _located(["torsional_stiffness"], f"a torsional stiffness applies only to motor and rigid joints "
                                                    f"(a '{self.type}' joint rotates freely), got {self.torsional_stiffness:g} N m/rad")
        return self

    @model_serializer(mode="wrap")
    def _dump(self, handler):
        # an ideal, rigidly connected joint dumps as before clearances and springs existed (same content hash)
        out = handler(self)
        if isinstance(out, dict):
            for key in ("clearance", "torsional_stiffness"):
                if key in out and out[key] is None:
                    del out[key]
        return out


class Bearings(_Base):
    mass_per_hinge: NonNegFloat = 0.0
    reason: Optional[str] = None


class Linkage(_Base):
    plane: Literal["xz", "xy"] = Field("xz", description="global axes spanned by the mechanism plane (x, y)")
    ground_points: dict[Name, tuple[Finite, Finite]]
    joints: list[Joint]
    assembly_deg: dict[Name, Finite] = Field(
        default_factory=dict,
        description="approximate absolute member angles at the test pose: picks the assembly mode of the closed loops")


class DHRow(_Base):
    d: Finite
    a: Finite
    alpha: Finite
    range_deg: tuple[Finite, Finite]

    @model_validator(mode="after")
    def _rng(self):
        if self.range_deg[0] >= self.range_deg[1]:
            raise ValueError(f"range_deg must be increasing, got {list(self.range_deg)}")
        return self


class SerialLink(_Base):
    """Member whose absolute plane angle is the sum of DH joint angles plus an offset."""

    member: Name
    joints: list[Annotated[int, Field(ge=1)]]
    offset_deg: Finite = 0.0


class SerialChain(_Base):
    """The serial (DH) view of the arm, Eq. (1)-(2): A_i = Rz(θ) Tz(d) Tx(a) Rx(α)."""

    dh: list[DHRow] = Field(min_length=1)
    active: list[Annotated[int, Field(ge=1)]] = Field(description="DH joints solved by the planar IK (1-based)")
    fixed_deg: dict[int, Finite] = Field(default_factory=dict, description="DH joints held at a constant angle")
    links: list[SerialLink] = Field(min_length=1, description="at least one: the links drive the motors")
    tool: str = Field(description="linkage point that is the DH end frame (wrist tip)")

    @field_validator("tool")
    @classmethod
    def _tool(cls, v):
        parse_point(v)
        return v

    @model_validator(mode="after")
    def _consistent(self):
        n = len(self.dh)
        for j in list(self.active) + list(self.fixed_deg):
            if j > n:
                raise ValueError(f"joint {j} does not exist (the DH table has {n} rows)")
        both = set(self.active) & set(self.fixed_deg)
        if both:
            raise ValueError(f"joints {sorted(both)} are both active and fixed")
        for li, link in enumerate(self.links):
            for j in link.joints:
                if j > n:
                    raise ValueError(f"links[{li}].joints: joint {j} does not exist")
        return self


class Pose(_Base):
    """A pose: DH joint angles ``theta`` [rad] (models with a serial chain) or motor angles."""

    theta: Optional[list[Finite]] = None
    motors_deg: Optional[dict[Name, Finite]] = None

    @model_validator(mode="after")
    def _one(self):
        if (self.theta is None) == (self.motors_deg is None):
            raise ValueError("give exactly one of 'theta' or 'motors_deg'")
        return self


class ReferencePose(_Base):
    pose: Pose
    measured_hz: Optional[PositiveFloat] = None
    computed_hz: Optional[PositiveFloat] = None
    note: Optional[str] = None


class ReferenceTolerance(_Base):
    """How close a backend's value must come to a reference: ``rel`` (|value/reference - 1|) or
    ``abs``, with the reason that tolerance is the right one."""

    rel: Optional[PositiveFloat] = None
    abs: Optional[PositiveFloat] = None
    reason: str = Field(min_length=1, description="why this tolerance (shown beside the check)")

    @model_validator(mode="after")
    def _one(self):
        if (self.rel is None) == (self.abs is None):
            raise ValueError("give exactly one of 'rel' or 'abs'")
        return self


class Reference(_Base):
    """A measured or published number the model is compared against; the report turns each into a
    check per backend. ``frequency_hz`` / ``damping_ratio``: mode ``mode`` at the test pose;
    ``rms``: the output point's elastic response in ``channel`` after the report's transient;
    ``largest_exponent``: the largest Lyapunov exponent (Floquet where the motion is periodic,
    else Benettin's)."""

    quantity: Literal["frequency_hz", "damping_ratio", "rms", "largest_exponent"]
    value: Finite
    label: str = Field(min_length=1, description="how the check names the reference, e.g. \"the paper's computed 6.84 Hz\"")
    source: str = Field(min_length=1, description="where the number comes from")
    mode: Annotated[int, Field(ge=1)] = 1
    channel: Optional[Literal["x", "y", "rz"]] = None
    tolerance: ReferenceTolerance
    backends: dict[Name, ReferenceTolerance] = Field(
        default_factory=dict, description="per-backend tolerances (e.g. a backend not calibrated to this number)")

    @model_validator(mode="after")
    def _channel(self):
        if self.quantity == "rms" and self.channel is None:
            raise ValueError("an 'rms' reference needs a 'channel' (x, y or rz)")
        return self


class Publication(_Base):
    """The published study a model reproduces: with it, the report adds the sections that belong to
    that publication (its figure numbers, its exponents beside the computed ones, the paper-style
    Rosenstein, Fig. 5's variants, the assumptions table)."""

    citation: str = Field(min_length=1)
    rosenstein_mle: dict[Literal["x", "y", "rz", "combined"], Finite] = Field(
        default_factory=dict, description="the Rosenstein exponents the publication reports [1/s]")
    note: Optional[str] = None


class CircleTrajectory(_Base):
    """Eq. (24): X = x0 - R sin(ωt), Y = y0, Z = z0 - R cos(ωt) with p0 = start + (0, 0, R)."""

    type: Literal["circle"] = "circle"
    start: tuple[Finite, Finite, Finite] = Field(description="(x0, y0, z0 - R) [m]: p0 without the radius")
    radius: PositiveFloat
    omega: PositiveFloat
    t_end: PositiveFloat = 40.0


class MotorProfile(_Base):
    """Prescribed motor angles (for models without a serial chain). ``kind``:
    ``constant_speed``: angle = omega*t (starting already at speed);
    ``spin_up``: Kane/Simo: (ωs/Ts)[t²/2 + (Ts/2π)²(cos(2πt/Ts) − 1)] for t ≤ Ts, then ωs(t − Ts/2)."""

    type: Literal["motor"] = "motor"
    motor: Name
    kind: Literal["constant_speed", "spin_up"]
    omega: Finite
    ramp_time: Optional[PositiveFloat] = None
    t_end: PositiveFloat = 10.0


Trajectory = Annotated[Union[CircleTrajectory, MotorProfile], Field(discriminator="type")]


class Damping(_Base):
    """Rayleigh damping C = αM + βK: either α, β directly, or the modal ratio at two frequencies."""

    type: Literal["rayleigh"] = "rayleigh"
    alpha: Optional[NonNegFloat] = None
    beta: Optional[NonNegFloat] = None
    ratio: Optional[Annotated[float, Field(ge=0, lt=1)]] = None
    frequencies_hz: Optional[tuple[PositiveFloat, PositiveFloat]] = None
    reason: Optional[str] = None

    @model_validator(mode="after")
    def _spec(self):
        direct = self.alpha is not None or self.beta is not None
        modal = self.ratio is not None or self.frequencies_hz is not None
        if direct and modal:
            raise ValueError("give either alpha/beta or ratio/frequencies_hz, not both")
        if modal and (self.ratio is None or self.frequencies_hz is None):
            raise ValueError("ratio and frequencies_hz go together")
        if modal and self.frequencies_hz[0] == self.frequencies_hz[1]:
            raise ValueError("frequencies_hz must be two different frequencies")
        return self

    def coefficients(self) -> tuple[float, float]:
        """(α [1/s], β [s]) giving ``ratio`` at both frequencies: ζ(ω) = α/(2ω) + βω/2."""
        if self.ratio is None:
            return float(self.alpha or 0.0), float(self.beta or 0.0)
        w1, w2 = (2 * math.pi * f for f in self.frequencies_hz)
        z = self.ratio
        return 2 * z * w1 * w2 / (w1 + w2), 2 * z / (w1 + w2)


class IKSettings(_Base):
    """Closed-loop law of Eq. (6): θ̈ = J⁻¹(p̈ − J̇θ̇ + kv e2 + kp e1), with e = desired − actual."""

    kp: NonNegFloat = 100.0
    kv: NonNegFloat = 20.0
    tolerance: PositiveFloat = 1e-12
    max_iterations: Annotated[int, Field(ge=1)] = 50
    max_condition: PositiveFloat = 1e8
    reason: Optional[str] = None


class SolverDefaults(_Base):
    method: Literal["newmark", "rk4"] = "newmark"
    dt: PositiveFloat = 0.01
    newmark_beta: Annotated[float, Field(gt=0, le=0.5)] = 0.25
    newmark_gamma: Annotated[float, Field(ge=0.5, le=1.0)] = 0.5
    initial_state: Literal["rest", "static"] = "rest"


class RobotModel(_Base):
    name: Name
    description: str = ""
    units: Literal["SI"] = "SI"
    material: Material
    members: list[Member]
    sections: SectionRule = SectionRule()
    linkage: Linkage
    serial: Optional[SerialChain] = None
    bearings: Bearings = Bearings()
    gravity: tuple[Finite, Finite, Finite] = (0.0, 0.0, -9.81)
    damping: Damping = Damping(alpha=0.0, beta=0.0)
    test_pose: ReferencePose
    trajectory: Optional[Trajectory] = None
    ik: IKSettings = IKSettings()
    solver: SolverDefaults = SolverDefaults()
    references: list[Reference] = Field(default_factory=list, description="measured or published numbers to check")
    publication: Optional[Publication] = None

    # ---------------------------------------------------------------- cross-field checks
    @model_validator(mode="after")
    def _topology(self):
        names = [m.name for m in self.members]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise _located(["members"], f"duplicate member names {dup}")
        members = set(names)
        grounds = set(self.linkage.ground_points)
        jnames = [j.name for j in self.linkage.joints]
        dupj = sorted({n for n in jnames if jnames.count(n) > 1})
        if dupj:
            raise _located(["linkage", "joints"], f"duplicate joint names {dupj}")
        for i, j in enumerate(self.linkage.joints):
            for fld in ("a", "b"):
                ref = getattr(j, fld)
                if ref is not None and parse_point(ref)[0] not in members:
                    raise _located(["linkage", "joints", i, fld], f"unknown member {parse_point(ref)[0]!r} (members: {', '.join(names)})")
            if j.ground is not None and j.ground not in grounds:
                raise _located(["linkage", "joints", i, "ground"], f"unknown ground point {j.ground!r} (ground_points: {', '.join(sorted(grounds))})")
        # every member reachable from the ground through joints
        adj = {n: set() for n in members}
        grounded = set()
        for j in self.linkage.joints:
            ma = parse_point(j.a)[0]
            if j.b is not None:
                mb = parse_point(j.b)[0]
                adj[ma].add(mb)
                adj[mb].add(ma)
            else:
                grounded.add(ma)
        seen, stack = set(grounded), list(grounded)
        while stack:
            for nb in adj[stack.pop()]:
                if nb not in seen:
                    seen.add(nb)
                    stack.append(nb)
        loose = [n for n in names if n not in seen]
        if loose:
            raise _located(["linkage", "joints"], f"members {loose} are not connected to the ground (disconnected linkage)")
        for name in self.linkage.assembly_deg:
            if name not in members:
                raise _located(["linkage", "assembly_deg", name], f"unknown member {name!r}")
        for i, j in enumerate(self.linkage.joints):
            if j.type == "slider" and j.clearance is not None and self.hinge_mass(j) <= 0:
                raise _located(["linkage", "joints", i, "bearing_mass"],
                               f"slider {j.name!r} has a clearance: its block (the bearing) needs a mass > 0, got "
                               f"{self.hinge_mass(j):g} kg")
        rigid = {m.name for m in self.members if m.rigid}
        for i, j in enumerate(self.linkage.joints):
            on = [parse_point(r)[0] for r in (j.a, j.b) if r is not None]
            if j.torsional_stiffness is not None and any(n in rigid for n in on):
                raise _located(["linkage", "joints", i, "torsional_stiffness"],
                               f"joint {j.name!r} joins rigid member(s) {[n for n in on if n in rigid]}: a rigid "
                               "member has no elastic rotation for the spring to act on")
        motors = {j.name for j in self.linkage.joints if j.type == "motor"}
        if not motors:
            raise _located(["linkage", "joints"], "the linkage has no motor joint")
        if self.serial is not None:
            for i, link in enumerate(self.serial.links):
                if link.member not in members:
                    raise _located(["serial", "links", i, "member"], f"unknown member {link.member!r}")
            if parse_point(self.serial.tool)[0] not in members:
                raise _located(["serial", "tool"], f"unknown member {parse_point(self.serial.tool)[0]!r}")
        p = self.test_pose.pose
        self._check_pose(p, ["test_pose", "pose"])
        if isinstance(self.trajectory, CircleTrajectory) and self.serial is None:
            raise _located(["trajectory"], "a circle trajectory needs a serial chain ('serial')")
        if isinstance(self.trajectory, MotorProfile) and self.trajectory.motor not in motors:
            raise _located(["trajectory", "motor"], f"unknown motor {self.trajectory.motor!r} (motors: {', '.join(sorted(motors))})")
        return self

    def _check_pose(self, p: Pose, loc):
        motors = {j.name for j in self.linkage.joints if j.type == "motor"}
        if p.theta is not None:
            if self.serial is None:
                raise _located(loc + ["theta"], "theta poses need a serial chain; give motors_deg")
            n = len(self.serial.dh)
            if len(p.theta) not in (n - 1, n):
                raise _located(loc + ["theta"], f"needs {n - 1} or {n} joint angles, got {len(p.theta)}")
        else:
            missing = motors - set(p.motors_deg)
            extra = set(p.motors_deg) - motors
            if missing or extra:
                raise _located(loc + ["motors_deg"], f"must name each motor once: missing {sorted(missing)}, unknown {sorted(extra)}")

    # ---------------------------------------------------------------- derived quantities
    @property
    def hash(self) -> str:
        return model_hash(self)

    def member(self, name: str) -> Member:
        for m in self.members:
            if m.name == name:
                return m
        raise KeyError(name)

    def area(self, m: Member) -> float:
        return m.area if m.area is not None else m.mass / (self.material.density * m.length)

    def mass_per_length(self, m: Member) -> float:
        return self.material.density * self.area(m)

    def second_moment(self, m: Member) -> float:
        if m.second_moment is not None:
            return m.second_moment
        return self.sections.stiffness_factor * self.area(m) ** 2 / 12.0

    def bending_stiffness(self, m: Member) -> float:
        return self.material.youngs_modulus * self.second_moment(m)

    def axial_stiffness(self, m: Member) -> float:
        return self.material.youngs_modulus * self.area(m)

    def hinge_mass(self, j: Joint) -> float:
        if j.type not in ("pin", "ground_pin", "slider"):
            return 0.0
        return j.bearing_mass if j.bearing_mass is not None else self.bearings.mass_per_hinge

    def spring_joints(self) -> list[Joint]:
        """The motor and rigid joints with a torsional spring (empty when every connection is rigid)."""
        return [j for j in self.linkage.joints if j.torsional_stiffness is not None]

    def distributed_members(self) -> list[Member]:
        """The members whose mass is not spread uniformly."""
        return [m for m in self.members if m.density_shape() != 0.0]

    def clearance_joints(self) -> list[Joint]:
        """The joints with a clearance (empty for an ideal mechanism)."""
        return [j for j in self.linkage.joints if j.clearance is not None]

    def gravity_plane(self) -> tuple[float, float]:
        gx, gy, gz = self.gravity
        return (gx, gz) if self.linkage.plane == "xz" else (gx, gy)

    def with_updates(self, **fields) -> "RobotModel":
        """A validated copy with top-level fields replaced (nested dicts merge)."""
        data = self.model_dump()
        for k, v in fields.items():
            if isinstance(v, dict) and isinstance(data.get(k), dict):
                data[k] = {**data[k], **v}
            else:
                data[k] = v
        return RobotModel.model_validate(data)


class _LocatedError(ValueError):
    def __init__(self, loc, msg):
        self.loc = loc
        super().__init__(msg)


def _located(loc, msg):
    """A cross-field error that carries its field path to the loader's message."""
    return _LocatedError(loc, msg)


def model_hash(model: "RobotModel") -> str:
    """A stable content hash (sha256 of the canonical JSON of the validated model, 16 hex). The
    references and the publication are left out: they change no computed number, only what it is
    checked against (a new reference reuses the results kept for the same model)."""
    blob = json.dumps(model.model_dump(mode="json", exclude={"references", "publication"}), sort_keys=True,
                      separators=(",", ":"))
    return hashlib.sha256(blob.encode()).hexdigest()[:16]
