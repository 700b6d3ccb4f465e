# Bench: the spin-up beam of Kane, Ryan & Banerjee (1987) / Simo & Vu-Quoc (1986).
# Quantity: minimum (signed) transverse tip deflection in the hub frame and its time.
name: bench_spin_up
description: "Clamped beam on a hub of zero radius spun up by theta(t) = (ws/Ts)[t^2/2 + (Ts/2pi)^2 (cos(2 pi t/Ts) - 1)] for t <= Ts, then ws (t - Ts/2)."
material:
  name: Kane et al. 1987 beam
  youngs_modulus: 2.8e7                  # EA = 2.8e7 N with A = 1 m^2 (Kane et al. 1987)
  density: 1.2                           # rhoA = 1.2 kg/m with A = 1 m^2 (Kane et al. 1987)
  poisson: 0.3                           # unused by the planar models
members:
  - {name: beam, length: 10.0, area: 1.0, second_moment: 5.0e-4, elements: 4, source: "L = 10 m, EI = 1.4e4 N m^2 (Kane et al. 1987); elements: meshing hint"}
linkage:
  plane: xy
  ground_points: {hub: [0.0, 0.0]}      # zero hub radius (Kane et al. 1987)
  joints:
    - {name: hub, type: motor, ground: hub, a: beam.start}
gravity: [0.0, 0.0, 0.0]                 # no gravity (Kane et al. 1987)
damping: {type: rayleigh, alpha: 0.0, beta: 0.0}   # undamped (Kane et al. 1987)
test_pose:
  pose: {motors_deg: {hub: 0.0}}
trajectory:
  type: motor
  motor: hub
  kind: spin_up
  omega: 4.0                             # ws = 4 rad/s (Kane et al. 1987; the bench also runs 6 rad/s)
  ramp_time: 15.0                        # Ts = 15 s (Kane et al. 1987)
  t_end: 20.0                            # the minimum lies near 7 s; 20 s covers the ramp and a third of the free vibration after it
solver: {method: newmark, dt: 0.01}
