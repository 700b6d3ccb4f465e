"""The bench's discretisation levels per case and backend (imported by the cases and by
:mod:`.clearance_chaos`, which has no other reason to import the suite)."""

# discretisation levels per backend, coarse -> fine: (backend options, output steps per period
# of the case's reference vibration). exudyn takes 4 internal steps per output step. fe needs
# finer steps than the others on the spinning beams: Newmark on the KED model (global
# coordinates, matrices rotated every step) goes unstable at 50 steps per period there (the stiff
# axial mode turns with the beam; docs/bench.md), so its levels start at 200.
LEVELS = {
    "fe": [({"refine": 1}, 200), ({"refine": 2}, 400), ({"refine": 4}, 800)],
    "fe+gs": [({"refine": 1, "geometric_stiffness": True}, 200), ({"refine": 2, "geometric_stiffness": True}, 400),
              ({"refine": 4, "geometric_stiffness": True}, 800)],
    "exudyn": [({"refine": 1}, 25), ({"refine": 2}, 50), ({"refine": 4}, 100)],
    "mujoco": [({"refine": 1}, 50), ({"refine": 2}, 100), ({"refine": 4}, 200)],
}
SLIDER_CRANK_REFERENCE = ("exudyn", {"refine": 8}, 400)   # converged nonlinear run (see docs/bench.md)
# cases with their own levels: (backend options, steps per revolution; None: the model's time
# step). The clearance case has one level, the chaos indicators' record lengths
# (validation/clearance_chaos.Settings); fe at 6000 steps per revolution (2e-6 s: its first
# impact within 6e-5 of the exact equations, docs/clearance.md) and once (geometric stiffness
# means nothing for rigid links); mujoco and exudyn at 200 output steps per revolution (their
# internal step is the contact step: mujoco 1e-6 s, 60 per output step; exudyn 1.25e-6 s, 48; the
# records are sampled at 200 per revolution).
CASE_LEVELS = {"clearance_slider_crank": {"fe": [({}, 6000)], "exudyn": [({}, 200)], "mujoco": [({}, 200)]}}
