# A steel cantilever, clamped at x = 0, for the analytic check against Euler-Bernoulli theory.
# Same format as the robot; the section is given explicitly.
name: cantilever
description: Clamped-free steel beam 0.6 m x 0.04 m x 0.02 m (in-plane height 0.02 m).
material:
  name: steel
  youngs_modulus: 2.06e11                # handbook value
  density: 7850.0                        # handbook value
  poisson: 0.3
members:
  - {name: beam, length: 0.6, area: 8.0e-4, second_moment: 2.6666666666666667e-8, elements: 4, source: "b = 0.04, h = 0.02: A = b h, I = b h^3 / 12"}
linkage:
  plane: xy
  ground_points: {root: [0.0, 0.0]}
  joints:
    - {name: clamp, type: motor, ground: root, a: beam.start}
gravity: [0.0, 0.0, 0.0]                 # no gravity: the analytic check is about stiffness and mass only
damping: {type: rayleigh, alpha: 0.0, beta: 0.0}
test_pose:
  pose: {motors_deg: {clamp: 0.0}}
  note: "Euler-Bernoulli: f_n = (beta_n L)^2 / (2 pi L^2) sqrt(EI / rho A), beta_n L = 1.875104, 4.694091, 7.854757"
# The analytic frequencies as references (the report checks each backend against them). Euler-Bernoulli
# is the exact answer for the model the backends build (slender: L/h = 30; none of them models shear).
references:
  - {quantity: frequency_hz, mode: 1, value: 45.97339091, label: "Euler-Bernoulli's 45.973 Hz", source: "(beta_1 L)^2 / (2 pi L^2) sqrt(EI / rho A), beta_1 L = 1.875104",
     tolerance: {rel: 0.005, reason: "fe's quintic and exudyn's ANCF elements converge to Euler-Bernoulli (measured within 1e-5 and 6e-4 up to mode 3 at 4 elements)"},
     backends: {mujoco: {rel: 0.03, reason: "a hinge chain converges at second order; at its default discretisation 3 % (as f1_vs_fe.mujoco; measured -0.2 %)"}}}
  - {quantity: frequency_hz, mode: 2, value: 288.1103229, label: "Euler-Bernoulli's 288.11 Hz", source: "beta_2 L = 4.694091",
     tolerance: {rel: 0.005, reason: "as mode 1"},
     backends: {mujoco: {rel: 0.03, reason: "as mode 1 (measured -0.6 %)"}}}
  - {quantity: frequency_hz, mode: 3, value: 806.7172466, label: "Euler-Bernoulli's 806.72 Hz", source: "beta_3 L = 7.854757",
     tolerance: {rel: 0.005, reason: "as mode 1"},
     backends: {mujoco: {rel: 0.03, reason: "as mode 1 (measured -1.0 %)"}}}
