# A run config: which model, which backend, which task. `flexchaos run models/run_example.yaml`;
# `--backend exudyn` on the command line overrides the backend named here.
model: controllable_robot     # a bundled name or a path (relative to this file)
backend: fe
task: simulate                # modes | simulate | chaos | report
settings:
  radius: 0.05                # m, Eq. (24)
  omega: 1.5707963267948966   # rad/s
  t_end: 20.0                 # s
  dt: 0.01                    # s (the paper's step)
out: run_example.nc
