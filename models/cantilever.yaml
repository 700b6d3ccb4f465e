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
