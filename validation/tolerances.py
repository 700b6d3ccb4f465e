"""The one tolerance table: every check in the report and in the tests reads its tolerance here.

``rel`` is a relative tolerance on |value/reference − 1|; ``abs`` an absolute one. Each entry
states why that tolerance is the right one."""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Tolerance:
    rel: float | None = None
    abs: float | None = None
    reason: str = ""

    def passed(self, value: float, reference: float) -> bool:
        if self.rel is not None:
            if reference == 0:           # no relative difference to a zero: only zero itself agrees
                return value == 0
            return abs(value / reference - 1.0) <= self.rel
        return abs(value - reference) <= self.abs

    @property
    def value(self) -> float:
        return self.rel if self.rel is not None else self.abs


TOLERANCES: dict[str, Tolerance] = {
    # the published and measured numbers a model is checked against are the model's own (its
    # ``references``, each with its tolerance and reason): models/controllable_robot.yaml has the paper's f1
    "f1_vs_fe.exudyn": Tolerance(rel=0.02, reason="geometrically exact ANCF vs the linear KED element on the same "
                                 "sections; differences from joint modelling (rigid corners, pins) stay within 2 %"),
    "f1_vs_fe.mujoco": Tolerance(rel=0.03, reason="a pseudo-rigid hinge chain converges to beam theory at second "
                                 "order; at the default discretisation 3 % covers it"),
    "rms_vs_fe.exudyn": Tolerance(rel=0.10, reason="the response is dominated by the quasi-static sag and the start "
                                  "transient; 10 % allows the differing damping and joint models"),
    "rms_vs_fe.mujoco": Tolerance(rel=0.15, reason="hinge chains are axially rigid and lump the mass; 15 %"),
    "dominant_frequency_vs_fe.exudyn": Tolerance(rel=0.02, reason="the dominant peak is the trajectory frequency "
                                                 "or the fundamental, which the backends share within 2 %"),
    "dominant_frequency_vs_fe.mujoco": Tolerance(rel=0.03, reason="as f1: 3 % for the hinge chain"),
    "mode_mac_vs_fe": Tolerance(abs=0.02, reason="MAC of a backend's mode k with fe's at the common stations: "
                                "the same sections and joints give the same shapes (measured at the test pose: exudyn "
                                "1.0000, mujoco's chain 0.9993 for modes 3-4); below 0.98 a mode is another shape or "
                                "swapped with its neighbour, not a discretisation difference"),
    "mode_shape_vs_euler_bernoulli": Tolerance(abs=1e-3, reason="MAC of the cantilever's first three shapes with "
                                               "Euler-Bernoulli's: 1 - MAC is 2e-8 (fe), 9e-7 (exudyn) and 5e-4 "
                                               "(mujoco's 16-piece chain, mode 3)"),
    "family_frequency_vs_fe.exudyn": Tolerance(rel=0.005, reason="generated mechanisms (validation/family.py): both "
                                               "converged beam models of the same sections at a frozen pose"),
    "family_frequency_vs_fe.fe": Tolerance(rel=0.005, reason="fe with geometric stiffness: the quasi-static axial "
                                           "forces at a frozen pose without gravity are zero, so the frequencies are fe's"),
    "family_frequency_vs_fe.mujoco": Tolerance(rel=0.03, reason="as f1_vs_fe.mujoco: a hinge chain at its default "
                                               "discretisation"),
    "family_damping": Tolerance(rel=0.10, reason="issue 11: a backend delivers the model's modal damping at the first "
                                "three modes within 10 % (its damped eigenvalues through its integrator's step map)"),
    "family_rms_vs_exudyn.fe": Tolerance(rel=0.05, reason="issue 11: in the linear regime (peak deflection < 0.5 % of "
                                         "the link) KED and geometrically exact beams share the physics"),
    "family_rms_vs_exudyn.mujoco": Tolerance(rel=0.10, reason="issue 11: hinge chains in the linear regime"),
    "family_large_rms_vs_exudyn.mujoco": Tolerance(rel=0.05, reason="issue 11, large deflection (peak above 0.5 % "
                                                   "of the output link): a chain of rigid pieces turns them exactly, "
                                                   "as exudyn's ANCF does; 5 %: three times its f1 error at the "
                                                   "default refine (1.5 %), for phase drift over the revolutions"),
    # the report's cross-backend agreement table (validation/report/sections/agreement.py): every quantity of
    # every pair of backends; a pair without fe gets the sum of the two backends' tolerances against fe
    "damping_ratio_vs_fe.exudyn": Tolerance(rel=0.02, reason="modes() reports the model's Rayleigh ratio at the "
                                            "backend's own frequency; zeta(w) = alpha/2w + beta w/2 moves by at most "
                                            "the relative frequency difference, so the frequency tolerance bounds it"),
    "damping_ratio_vs_fe.mujoco": Tolerance(rel=0.03, reason="as damping_ratio_vs_fe.exudyn, with mujoco's "
                                            "frequency tolerance"),
    "benettin_vs_fe.exudyn": Tolerance(rel=0.05, reason="Benettin's two-trajectory estimate of the same least-damped "
                                       "rate as fe's (a smooth model: the largest Floquet exponent); 5 % as for the "
                                       "Floquet exponents, the preset's averaging time included"),
    "benettin_vs_fe.mujoco": Tolerance(rel=0.05, reason="as benettin_vs_fe.exudyn"),
    "peak_vs_fe.exudyn": Tolerance(rel=0.10, reason="the largest elastic excursion of the output point over the run: "
                                   "the same start transient and quasi-static sag as the RMS, so the RMS's tolerance"),
    "peak_vs_fe.mujoco": Tolerance(rel=0.15, reason="as peak_vs_fe.exudyn, with mujoco's RMS tolerance"),
    "model_lle_vs_modal_decay.fe": Tolerance(rel=0.02, reason="for Eq. (23), linear in U, nearby trajectories "
                                             "converge at the least-damped modal rate −ζ1ω1 (dt = 1e-3 s)"),
    "benettin_vs_floquet.fe": Tolerance(rel=0.01, reason="Eq. (23) is linear and T-periodic: Benettin's two-trajectory "
                                        "estimate must converge to the largest Floquet exponent; 1 % covers the "
                                        "finite averaging time (measured 0.36 % over 10 s)"),
    "floquet_vs_fe.exudyn": Tolerance(rel=0.05, reason="the least-damped mode of the orbit: the same Rayleigh damping "
                                      "and f1 within 2 %, so −ζ1ω1 within a few %; measured 0.24 %"),
    "floquet_vs_fe.mujoco": Tolerance(rel=0.05, reason="as floquet_vs_fe.exudyn, with f1 within 3 %; measured 0.39 %"),
    "rosenstein_floor": Tolerance(abs=1e-5, reason="nearest neighbours closer than 1e-5 of the embedded attractor's "
                                  "size are the same point one period later (a periodic response repeating to the "
                                  "integrator's error), not neighbours on an attractor; a chaotic or quasi-periodic "
                                  "record of a few thousand samples has them at 1e-3..1e-2"),
    # clearance joints: exudyn and mujoco against fe on the flexible slider-crank with the
    # benchmark's slider-pin clearance, 4 ms (about 25 impacts) at dt = 1e-5 s
    # (tests/test_clearance_engines.py). A rattling pin's trajectories differ between backends
    # and steps; the statistics' spread over steps (fe: dt 1e-5 .. 5e-6; exudyn: 4-8 internal
    # steps, dt 6e-6 .. 1e-5; mujoco: contact step 1e-6 .. 5e-7) sets the bounds (docs/clearance.md)
    "clearance_free_flight_vs_fe.exudyn": Tolerance(abs=0.05, reason="fraction of the time in free flight: fe's "
                                                    "own spread over four steps is 0.731-0.763; exudyn's 0.748-0.766"),
    "clearance_free_flight_vs_fe.mujoco": Tolerance(abs=0.08, reason="as for exudyn, plus mujoco's bias: its axially "
                                                    "rigid chain hits harder and flies longer (0.771-0.788 over 4 ms, "
                                                    "+0.03..+0.06 on fe's; over a revolution 0.579 against 0.466-0.537)"),
    "clearance_mean_force_vs_fe": Tolerance(rel=0.06, reason="time-mean normal force, set by the slider block's "
                                            "inertia load: fe's spread over steps is 2.7 % (164.4-168.8 N), exudyn's "
                                            "163.6-173.4 N, mujoco's 168.8-172.4 N; twice fe's spread"),
    "clearance_peak_force_vs_fe.exudyn": Tolerance(rel=0.25, reason="largest normal force: not step-converged, it "
                                                   "depends on one impact's speed; fe spreads 3461-4203 N over steps "
                                                   "(-16 %..+1 % of its 4145 N at 1e-5 s), exudyn 3419-3988 N"),
    "clearance_peak_force_vs_fe.mujoco": Tolerance(rel=1.5, reason="mujoco's hinge chain is axially rigid, so the "
                                                   "first (axial) impact meets the whole rod instead of its end: "
                                                   "8.35-8.37 kN over contact steps, 2.0x fe's 4.1 kN (exudyn with EA "
                                                   "x100 gives 6.6 kN); up to 2.5x fe's"),
    # the all-rigid clearance_slider_crank's long records (1000 revolutions after 100, contact
    # variables 200 times per revolution, about 12 600 impacts at c = 0.5 mm): every backend against
    # the reference ODE and against each other (validation/clearance_compare.py). The sampling
    # error of these statistics is small (a quantile of 12 600 impacts: ~1 %); what separates the
    # backends is how each integrates the contact (the reference: adaptive Dormand-Prince with
    # located contacts; fe: Newmark at 2e-6 s, substeps and located starts, the rod's small
    # rigid-body coordinates about the ideal motion; mujoco: the force applied explicitly from the
    # state at each 1e-6 s step, starts interpolated in delta). The bounds were set before the long
    # runs, from 100-revolution runs of all three (docs/bench.md), at about twice their spread.
    "clearance_mle_across_backends": Tolerance(rel=0.25, reason="issue 13: the largest exponents of the backends "
                                               "within 25 % of each other (and of the reference)"),
    "clearance_long_impacts_per_rev": Tolerance(rel=0.10, reason="impacts per revolution: 11.5-12.7 over the three "
                                                "on 100 revolutions (fe 8 % below the reference)"),
    "clearance_long_contact_share": Tolerance(abs=0.03, reason="share of the samples in contact: 0.771-0.791 over "
                                              "the three on 100 revolutions"),
    "clearance_long_mean_force": Tolerance(rel=0.05, reason="time-mean normal force, set by the rod's and the "
                                           "slider's inertia loads (the mechanism, not the contact model): within "
                                           "1.3 % over the three on 100 revolutions"),
    "clearance_long_impact_velocity": Tolerance(rel=0.15, reason="quantiles (10/50/90 %) of the impacts' approach "
                                                "velocities: within 11 % over the three on 100 revolutions (p50 "
                                                "1.02 against 1.13 m/s); grazing impacts (p10, 0.2 m/s) depend most on "
                                                "how a start is detected"),
    "clearance_long_peak_force": Tolerance(rel=0.15, reason="quantiles (50/90 %) of the impacts' peak forces: within "
                                           "7 % over the three on 100 revolutions"),
    "clearance_long_peak_force_max": Tolerance(rel=0.30, reason="the largest peak force of a record is one extreme "
                                               "impact: 38.7-44.0 kN over the three on 100 revolutions (13 %)"),
    "clearance_long_poincare_tv": Tolerance(abs=0.25, reason="total variation between two records' Poincare "
                                            "occupations (1000 once-per-revolution points on 0.2 c cells): two "
                                            "independent records of the same attractor differ by about the "
                                            "record's own halves (printed beside it); 0.25 allows that and a "
                                            "little more"),
}


def tolerance(name: str) -> Tolerance:
    return TOLERANCES[name]


def check(name: str, backend: str, value: float, reference: float, key: "str | Tolerance | None" = None) -> dict:
    """One row of the checks table: {name, backend, value, reference, tolerance, passed, reason}.
    ``key``: the tolerance table's entry (default ``name``), or a :class:`Tolerance` (a model's
    reference brings its own)."""
    tol = key if isinstance(key, Tolerance) else TOLERANCES[key or name]
    ok = bool(tol.passed(value, reference)) if value == value else False   # NaN never passes
    return {"name": name, "backend": backend, "value": float(value), "reference": float(reference),
            "tolerance": tol.value, "kind": "rel" if tol.rel is not None else "abs", "passed": ok,
            "reason": tol.reason}
