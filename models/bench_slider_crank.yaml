# Bench: the flexible slider-crank (rigid crank, flexible connecting rod, slider block).
# Quantity: largest rod-midpoint transverse deflection over four crank revolutions / rod length.
# The rod is two members joined rigidly in line at its midpoint so that the midpoint is the model's
# output point (the last member's end).
name: bench_slider_crank
description: Rigid crank 0.15 m at 150 rad/s driving a flexible steel rod 0.30 m x 6 mm diameter and a slider of half the rod's mass, starting collinear (top dead centre) and undeformed.
material:
  name: steel
  youngs_modulus: 2.0e11                 # E = 200 GPa (benchmark)
  density: 7870.0                        # rho = 7870 kg/m^3 (benchmark)
  poisson: 0.3                           # unused by the planar models
members:
  - {name: crank, length: 0.15, area: 2.827433388e-5, rigid: true, source: "rigid crank 0.15 m (benchmark); section: the rod's (its mass moves rigidly and does not enter)"}
  - {name: rod_b, length: 0.15, area: 2.827433388e-5, second_moment: 6.361725124e-11, elements: 2, source: "midpoint to slider: half the 0.30 m rod; A = pi d^2/4, I = pi d^4/64, d = 6 mm"}
  - {name: rod_a, length: 0.15, area: 2.827433388e-5, second_moment: 6.361725124e-11, elements: 2, source: "crank pin to midpoint: half the 0.30 m rod (last member: its end is the output point)"}
linkage:
  plane: xy
  ground_points: {O: [0.0, 0.0]}        # crank axis; the slider moves on the x axis through it
  joints:
    - {name: crank_motor, type: motor, ground: O, a: crank.start}
    - {name: crank_pin, type: pin, a: rod_a.start, b: crank.end}
    - {name: rod_mid, type: rigid, a: rod_a.end, b: rod_b.start, angle_deg: 0.0}   # one straight rod
    - {name: slider, type: slider, ground: O, a: rod_b.end, axis_deg: 0.0, bearing_mass: 0.03337772}  # slider block: half the rod mass, 7870 x 2.8274e-5 x 0.30 / 2 kg
  assembly_deg: {crank: 0.0, rod_a: 0.0} # collinear start: crank and rod along +x (top dead centre)
bearings: {mass_per_hinge: 0.0}          # no bearing masses: the benchmark has only the slider block
gravity: [0.0, 0.0, 0.0]                 # no gravity (benchmark)
damping: {type: rayleigh, alpha: 0.0, beta: 0.0}   # undamped (benchmark)
test_pose:
  pose: {motors_deg: {crank_motor: 0.0}}
trajectory:
  type: motor
  motor: crank_motor
  kind: constant_speed                   # 150 rad/s from t = 0 (benchmark), rod undeformed and elastically at rest
  omega: 150.0
  t_end: 0.16755160819                   # four revolutions, 4 x 2 pi / 150 s
solver: {method: newmark, dt: 1.0e-4}    # about 76 steps per period of the rod's first bending mode (about 132 Hz)
