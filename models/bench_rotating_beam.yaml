# Bench: a cantilever spinning in its own plane (chordwise vibration, centrifugal stiffening).
# Reference: lambda1 = omega1 sqrt(rhoA L^4/EI) at delta = Omega sqrt(rhoA L^4/EI) (Wright et al. 1982;
# derived in validation/bench_reference.py). Only EA, EI and rhoA enter a planar Euler-Bernoulli beam,
# so E, rho, A, I below are chosen to give the spin-up beam's products (bench_spin_up.yaml).
name: bench_rotating_beam
description: Clamped-free beam on a hub of zero radius, spun up smoothly to a constant speed Omega; the chordwise frequency is measured in the free vibration after the ramp.
material:
  name: spin-up beam products
  youngs_modulus: 2.8e7                  # EA = 2.8e7 N with A = 1 m^2 (Kane et al. 1987 beam)
  density: 1.2                           # rhoA = 1.2 kg/m with A = 1 m^2
  poisson: 0.3                           # unused by the planar models (kept at the default)
members:
  - {name: beam, length: 10.0, area: 1.0, second_moment: 5.0e-4, elements: 4, source: "EI = E I = 1.4e4 N m^2 (Kane et al. 1987); elements: meshing hint, the bench refines it"}
linkage:
  plane: xy
  ground_points: {hub: [0.0, 0.0]}      # zero hub radius: the clamp is on the rotation axis
  joints:
    - {name: hub, type: motor, ground: hub, a: beam.start}
gravity: [0.0, 0.0, 0.0]                 # the reference has no gravity
damping: {type: rayleigh, alpha: 0.0, beta: 0.0}   # undamped: the reference is the undamped frequency
test_pose:
  pose: {motors_deg: {hub: 0.0}}
  note: "delta = 0: lambda1 = 1.875104^2 = 3.516015 (Euler-Bernoulli); omega1 = lambda1 sqrt(EI/(rhoA L^4)) = 3.7977 rad/s"
trajectory:
  type: motor
  motor: hub
  kind: spin_up                          # smooth ramp (zero rate and acceleration at t = 0): leaves a small free vibration at the end
  omega: 10.801234497                    # delta = 10 (Omega = delta sqrt(EI/(rhoA L^4)), sqrt = 1.0801234 rad/s); the bench sets delta = 2, 4, 6, 10
  ramp_time: 37.0328                     # 4 delta / sqrt(EI/(rhoA L^4)): keeps the ramp deflection below 4 % of L (linear regime) and the residual vibration about 4e-5 L
  t_end: 50.0                            # ramp + about 12 periods of the rotating first mode to measure the frequency
solver: {method: newmark, dt: 0.01}      # default step; the bench sets its own steps per period
