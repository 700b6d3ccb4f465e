# The paper's "controllable flexible robot" (seeds/000: Tables 1-2, Eqs. 1-24) as a neutral model.
# SI units. Values printed in the paper are marked "paper"; every other number carries its reason.
# Source data: the paper's Tables 1-2 (Table 2 read out of the garbled text); docs/linkage.md has the reading.
name: controllable_robot
description: >-
  Planar series-parallel arm with two parallelograms (Liu et al.), moving in the global X-Z plane:
  left crank - pull rod - bell crank - rear arm drives the forearm; right crank - auxiliary rod -
  lower half of the rear arm drives the rear arm.

material:
  name: ordinary carbon steel            # paper, section 4.2
  youngs_modulus: 2.06e11                # assumed: 206 GPa, the handbook value for plain carbon steel (E, rho not printed)
  density: 7850.0                        # assumed: 7850 kg/m^3, handbook value for carbon steel
  poisson: 0.3                           # assumed: handbook value; only used by 3-D rod models

# Table 2 (paper). Straight uniform beams; area A = mass / (density * length).
# "elements" is a meshing hint: 11 elements in all, as in the paper ("the pull rod and rear arm are
# each divided into two units"; the bell crank counts as its two arms).
members:
  - {name: left_crank,    length: 0.2,    mass: 1.677, centroid: 0.1,  inertia: 8.40e-3,  elements: 1, source: paper Table 2}
  - {name: pull_rod,      length: 0.6,    mass: 4.222, centroid: 0.3,  inertia: 1.474e-1, elements: 2, source: paper Table 2}
  # The bell crank at the elbow. Table 2 prints one member, "rotating arm", L31 = 0.2 m, 4.274 kg,
  # 3.026e-2 kg m^2. Read as an L of two arms at 90 deg - L31 = 0.2 (driven by the pull rod) and
  # L32 = DH a3 = 0.1725 (carrying the forearm) - with 4.274 kg split by length, its centroidal
  # inertia is 3.11e-2 kg m^2, 3 % from the printed 3.026e-2: this supports the reading.
  - {name: rotating_arm,  length: 0.2,    mass: 2.2948, centroid: 0.1, elements: 1, source: "paper Table 2 (L31); assumed: 4.274 kg x 0.2/0.3725 (split by length)"}
  - {name: elbow_arm,     length: 0.1725, mass: 1.9792, centroid: 0.08625, elements: 1, source: "DH a3 (L32); assumed: 4.274 kg x 0.1725/0.3725 (split by length)"}
  - {name: rear_arm,      length: 0.6,    mass: 12.68, centroid: 0.3,  inertia: 4.443e-1, elements: 2, source: paper Table 2}
  - {name: auxiliary_rod, length: 0.26,   mass: 1.994, centroid: 0.13, inertia: 1.681e-2, elements: 1, source: paper Table 2}
  - {name: right_crank,   length: 0.3,    mass: 2.440, centroid: 0.15, inertia: 2.314e-2, elements: 1, source: paper Table 2}
  - {name: forearm,       length: 0.366,  mass: 3.699, inertia: 7.633e-3, elements: 1, source: "paper Table 2 (inertia 0.18 of m L^2/12, kept as printed)"}
  - {name: wrist,         length: 0.257,  mass: 3.145, inertia: 2.816e-2, elements: 1, source: paper Table 2}

# Cross-sections are not printed. I = stiffness_factor * A^2 / 12 (a solid square of the member's
# area, scaled). One factor for all members, fitted so that the fe backend's first frequency at the
# test pose is the paper's computed 6.84 Hz (`flexchaos calibrate` re-runs the fit and --write
# updates the two lines below).
sections:
  rule: square_scaled
  stiffness_factor: 0.06990184867  # calibrated
  calibration: {"target_hz": 6.84, "backend": "fe", "pose": "test_pose", "method": "brentq on log(stiffness_factor)", "result_hz": 6.84, "evaluations": 18}  # calibrated

# Planar linkage in the mechanism plane (x, y) = global (X, Z). Angles counter-clockwise from x.
linkage:
  plane: xz                              # theta1 = theta4 = theta6 = 0: the arm moves in the X-Z plane
  ground_points:
    shoulder: [-0.15, 0.1]               # DH row 1: a1 = -0.15, d1 = 0.1 (joint 2 axis); left motor is coaxial
    right_motor: [-0.41, 0.1]            # assumed: 0.26 m (= auxiliary rod, parallelogram) behind the shoulder, level with it; keeps the parallelogram far from its flat (singular) poses over joint 2's range 20-120 deg
  joints:
    - {name: left_motor,  type: motor,      ground: shoulder,    a: left_crank.start}
    - {name: right_motor, type: motor,      ground: right_motor, a: right_crank.start}
    - {name: shoulder,    type: ground_pin, ground: shoulder,    a: rear_arm.start}
    - {name: A, type: pin,   a: left_crank.end,  b: pull_rod.start}        # parallelogram 1: crank || rotating arm
    - {name: B, type: pin,   a: pull_rod.end,    b: rotating_arm.end}
    - {name: E, type: pin,   a: rear_arm.end,    b: rotating_arm.start}    # the elbow (DH joint 3)
    - {name: bell_crank, type: rigid, a: rotating_arm.start, b: elbow_arm.start, angle_deg: -90.0}  # L31 points back along the forearm axis, L32 = a3 at 90 deg (DH alpha3)
    - {name: forearm_root, type: rigid, a: elbow_arm.end, b: forearm.start, angle_deg: -90.0}       # forearm along z3, perpendicular to x3 (DH)
    - {name: wrist_joint,  type: rigid, a: forearm.end,   b: wrist.start,   angle_deg: 0.0}         # theta5 = 0: wrist in line with the forearm (motors at the wrist hold it)
    - {name: D, type: pin,   a: rear_arm@0.5,    b: auxiliary_rod.end}     # parallelogram 2: right crank || lower rear arm
    - {name: C, type: pin,   a: right_crank.end, b: auxiliary_rod.start}
  assembly_deg:                          # member angles at the test pose: both loops assembled as parallelograms (not crossed)
    {left_crank: 180.0, pull_rod: 90.0, rotating_arm: 180.0, rear_arm: 90.0, right_crank: 90.0, auxiliary_rod: 0.0}

bearings:
  mass_per_hinge: 0.2                    # assumed: two 6204-size deep-groove ball bearings (about 0.1 kg each) per hinge; paper gives none

# Table 1 (paper): A_i = Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i).
serial:
  dh:
    - {d: 0.1,   a: -0.15,  alpha: 1.5707963267948966,  range_deg: [-160, 160]}
    - {d: 0.0,   a: 0.6,    alpha: 0.0,                 range_deg: [20, 120]}
    - {d: 0.0,   a: 0.1725, alpha: 1.5707963267948966,  range_deg: [-70, 70]}
    - {d: 0.366, a: 0.0,    alpha: -1.5707963267948966, range_deg: [-170, 170]}
    - {d: 0.0,   a: 0.0,    alpha: 1.5707963267948966,  range_deg: [-90, 90]}
    - {d: 0.257, a: 0.0,    alpha: 0.0,                 range_deg: [-180, 180]}
  active: [2, 3]                         # the planar position task: a square 2x2 Jacobian, as Eq. (6) needs J^-1
  fixed_deg: {1: 0.0, 4: 0.0, 5: 0.0, 6: 0.0}
  links:                                 # DH angles -> absolute member angles in the plane
    - {member: rear_arm,  joints: [2]}       # x2 is along the rear arm
    - {member: elbow_arm, joints: [2, 3]}    # x3 is along a3 (the bell crank's L32 arm)
  tool: wrist.end                        # DH frame 6 origin (d6 = 0.257 beyond the wrist centre)

gravity: [0.0, 0.0, -9.81]               # global Z is up (DH base frame)

damping:
  type: rayleigh
  ratio: 0.02                            # assumed: 2 % of critical, typical of bolted steel structures with bearings (paper prints no coefficients)
  frequencies_hz: [6.84, 40.0]           # assumed anchors: the fundamental and ~6 f1, spanning the modes the motion excites
  reason: Rayleigh coefficients not printed in the paper

test_pose:
  pose: {theta: [0.0, 1.5707963267948966, 0.0, 0.0, 0.0]}   # paper: "upright position", 5 entries as printed
  measured_hz: 6.836                     # paper: hammer test, 14 points
  computed_hz: 6.84                      # paper: numerical model

trajectory:                              # Eq. (24)
  type: circle
  start: [0.5532, 0.0, 0.329]            # paper: p0 = (0.5532, 0, 0.329 + R)
  radius: 0.05                           # paper
  omega: 1.5707963267948966              # paper: 0.5 pi rad/s
  t_end: 40.0                            # assumed: 10 periods T = 2 pi / omega (paper gives no duration)

ik:
  kp: 100.0                              # assumed: Eq. (6) gains are not printed; kp = wn^2, kv = 2 wn with wn = 10 rad/s (critically damped error)
  kv: 20.0
  tolerance: 1.0e-12                     # Newton tolerance on the wrist position [m]
  reason: positions are Newton-corrected at every time, so the feedback acts only on the round-off residual

solver:
  method: newmark                        # paper: implicit Newmark (and RK4)
  dt: 0.01                               # paper: "the integral step is 0.01 s"
  newmark_beta: 0.25                     # average acceleration (unconditionally stable, no numerical damping)
  newmark_gamma: 0.5
  initial_state: rest                    # assumed: elastic coordinates start at zero, as Eq. (23) with U(0) = 0

# What the model is checked against (the report turns each reference into a check per backend) and the
# study it reproduces (its sections: figure numbers, the paper-style Rosenstein, Fig. 5's variants,
# the assumptions table). Neither enters the model's hash: they change no computed number.
publication:
  citation: "Dynamic response and chaotic behavior of a controllable flexible robot (Liu et al.)"
  rosenstein_mle: {x: 0.4036, y: 0.1910, rz: 0.1755, combined: 0.3058}   # paper, Fig. 11 (units not stated)
references:
  - quantity: frequency_hz
    mode: 1                              # paper: the first mode
    value: 6.84                          # paper: numerical model, Sec. 4.2
    label: "the paper's computed 6.84 Hz"
    source: "paper, Sec. 4.2 (its numerical model at the upright test pose)"
    tolerance: {rel: 0.005, reason: "fe is calibrated to the paper's computed 6.84 Hz; the other backends share the sections, so they inherit the check at their own tolerance"}
    backends:
      exudyn: {rel: 0.025, reason: "exudyn is not calibrated itself: it shares fe's sections, so its tolerance is its tolerance against fe (2 %) plus fe's (0.5 %)"}
      mujoco: {rel: 0.035, reason: "mujoco is not calibrated itself: it shares fe's sections, so its tolerance is its tolerance against fe (3 %) plus fe's (0.5 %)"}
  - quantity: frequency_hz
    mode: 1                              # paper: the first mode
    value: 6.836                         # paper: hammer test, 14 points, Sec. 4.2
    label: "the paper's measured 6.836 Hz"
    source: "paper, Sec. 4.2 (hammer test at the upright test pose, 14 points)"
    tolerance: {rel: 0.01, reason: "the paper's computed value differs from its hammer test by 0.11 %; 1 % allows that plus the calibration tolerance"}
    backends:
      exudyn: {rel: 0.03, reason: "as f1_paper_computed.exudyn, plus the paper's 0.11 % model-test difference and the calibration tolerance"}
      mujoco: {rel: 0.04, reason: "as f1_paper_computed.mujoco, plus the paper's 0.11 % model-test difference and the calibration tolerance"}
