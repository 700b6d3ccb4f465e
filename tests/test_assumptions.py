"""The assumptions table (validation/assumptions.py) and Fig. 5 over a fixed window
(validation/fig5_window.py): the variants and their calibrations, the Floquet step refinement,
the window mean and the FFT peak against closed forms, the texts on fixed numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from flexchaos.backends import create
from flexchaos.validation.studies import assumptions as A
from flexchaos.validation.report.sections import fig5_window as W


# ---------------------------------------------------------------- assumptions
@pytest.mark.slow       # two calibrations of the robot (about 20 s)
def test_variants_are_calibrated_and_change_one_thing_each(robot):
    vs = {v.key: v for v in A.variants(robot)}
    assert set(vs) == {"model", "zeta_0.005", "zeta_0.01", "zeta_0.05", "springs", "mass"}
    assert vs["zeta_0.05"].model.damping.ratio == 0.05
    assert vs["zeta_0.05"].model.sections == robot.sections
    sp = vs["springs"].model
    assert sp.sections.stiffness_factor == A.SOLID_SECTIONS
    assert sorted(j.name for j in sp.spring_joints()) == sorted(A.SPRING_JOINTS)
    assert len({j.torsional_stiffness for j in sp.spring_joints()}) == 1          # one fitted stiffness
    ms = vs["mass"].model
    assert {m.name for m in ms.distributed_members()} == {"left_crank", "pull_rod", "rear_arm", "auxiliary_rod",
                                                            "right_crank", "wrist"}
    assert ms.member("forearm").mass_distribution is None                          # 0.185 x uniform: kept
    assert vs["mass"].params["f1_before_refit"] < 6.84                             # end-heavy: softer
    for key in ("springs", "mass"):
        f1 = float(create("fe", vs[key].model).modes(n=1).frequency_hz[0])
        assert f1 == pytest.approx(6.84, rel=1e-6)


def test_inertia_table_flags_what_cannot_be_matched(robot):
    rows = {r["member"]: r for r in A.inertia_table(robot)}
    assert rows["forearm"]["beta"] is None and rows["forearm"]["ratio"] == pytest.approx(0.1849, abs=1e-3)
    assert rows["wrist"]["beta"] == pytest.approx(3.75 * (rows["wrist"]["ratio"] - 1))
    assert "rotating_arm" not in rows                       # no inertia printed for the bell crank's arms


class _FakeSim:
    """floquet(dt) -> an exponent that converges as dt shrinks (spurious at coarse steps)."""

    def __init__(self, values):
        self.values, self.calls = values, []

    def floquet(self, dt):
        self.calls.append(dt)
        lam = self.values[dt]

        class R:
            period, n_steps, largest_exponent = 4.0, int(round(4.0 / dt)), lam
        return R()


def test_converged_floquet_halves_the_step_until_the_exponent_settles():
    sim = _FakeSim({1e-3: -0.17, 5e-4: -0.68, 2.5e-4: -0.8603, 1.25e-4: -0.8604})
    res, trail = A.converged_floquet(sim)
    assert sim.calls == [1e-3, 5e-4, 2.5e-4, 1.25e-4]
    assert res.largest_exponent == -0.8604 and [round(lam, 4) for _, lam in trail] == [-0.17, -0.68, -0.8603, -0.8604]
    sim = _FakeSim({1e-3: -0.8603, 5e-4: -0.8606})
    res, trail = A.converged_floquet(sim)
    assert sim.calls == [1e-3, 5e-4] and res.largest_exponent == -0.8606


def _md(parts):
    """The report parts as plain text lines (tables as '| a | b |' rows)."""
    lines = []
    for p in parts:
        if p[0] == "table":
            lines += ["| " + " | ".join(map(str, r)) + " |" for r in [p[1], *p[2]]]
        elif p[0] == "items":
            lines += [f"- {i}" for i in p[1]]
        else:
            lines.append(p[1])
    return "\n".join(lines)


def _row(key, label, zeta, f, rms, lam):
    return {"key": key, "label": label, "change": "c", "params": {"zeta": zeta}, "frequencies_hz": f,
            "rms": dict(zip(A.CHANNELS, rms)), "largest_exponent": lam, "floquet_dt": 5e-4,
            "floquet_trail": [(1e-3, lam), (5e-4, lam)]}


def test_table_text_follows_the_numbers():
    T = {"settings": {"t_end": 200.0, "t_transient": 20.0, "radius": 0.05, "omega": 1.5708, "dt": 0.01},
         "rows": [_row("model", "the model", 0.02, [6.84, 10.9, 45.7, 53.1], [1e-3, 2e-3, 4e-3], -0.86),
                  _row("zeta_0.05", "ζ = 5 %", 0.05, [6.84, 10.9, 45.7, 53.1], [1e-3, 2e-3, 4e-3], -2.15),
                  _row("springs", "compliance in joint springs", 0.02, [6.84, 12.0, 42.9, 126.2],
                       [2e-3, 1e-3, 4e-3], -0.86)]}
    text = _md(A.parts({"assumptions": T}))
    assert "| compliance in joint springs | 6.840 | 12.000 | 42.900 | 126.200 |" in text
    assert "negative in every variant" in text and "2.00x, 0.50x, 1.00x the model's" in text
    T["rows"][1]["largest_exponent"] = 0.1
    text = _md(A.parts({"assumptions": T}))
    assert "positive in ζ = 5 %" in text and "the damping sets the exponent" not in text


# ---------------------------------------------------------------- Fig. 5 over a fixed window
@pytest.mark.parametrize("n", [7, 8])
def test_window_mean_is_the_interpolants_exact_mean(n):
    phi = 2 * np.pi * np.arange(n) / n
    f = 6.8 + 0.01 * np.cos(phi) + 0.004 * np.sin(2 * phi)
    for w, T in ((1.0, 2 * np.pi * 3), (0.7, 10.0), (1.5708, 40.0)):
        P = w * T
        exact = 6.8 + 0.01 * math.sin(P) / P + 0.004 * (1 - math.cos(2 * P)) / (2 * P)
        assert W.window_mean(f, w, T) == pytest.approx(exact, abs=1e-12)
    assert W.window_mean(f, 1.0, 2 * np.pi * 5) == pytest.approx(f.mean(), abs=1e-12)   # whole revolutions


def test_fft_peak_finds_a_line_between_bins():
    dt, T = 0.01, 40.0
    t = np.arange(0, T, dt)
    for f0 in (6.8713, 6.8876):
        x = np.sin(2 * np.pi * f0 * t) + 0.3 * np.sin(2 * np.pi * 0.25 * t)
        assert W.fft_peak(x, dt, 6.9) == pytest.approx(f0, abs=0.2 / T)       # within a fifth of a bin


def test_window_scan_finds_the_windows_that_fall():
    """f1(φ; R) = 6.8 − R sin φ: whole revolutions give 6.8 at every R, the first n revolutions
    6.8 − R (1 − cos 2πn)/(2πn): a fall with R for every window that cuts a revolution."""
    radii = [0.01, 0.05, 0.09]
    phi = 2 * np.pi * np.arange(16) / 16
    sc = W.window_scan(radii, [6.8 - R * np.sin(phi) for R in radii], revolutions=[0.5, 1.0, 1.5, 2.0, 3.0])
    assert sc["n_falling"] == 2 and sc["steepest"]["revolutions"] == 0.5
    assert sc["steepest"]["slope_hz_per_m"] == pytest.approx(-2 / np.pi, rel=1e-9)
    assert W._fmt_ranges(sc) == "0.5, 1.5"


def test_shape_words():
    x = [1, 2, 3, 4]
    assert W.shape(x, [1.0, 2.0, 3.0, 4.0]).startswith("rises from 1.0000 to 4.0000")
    assert "its largest 3.0000 Hz at R = 3 m, then falls to 2.0000" in W.shape(x, [1.0, 2.0, 3.0, 2.0])
    assert W.shape(x, [5.0] * 4) == "stays at 5.0000 Hz"


def test_reading_on_fixed_numbers():
    F = {"t_window": 40.0, "channel": "y", "bin_hz": 0.025, "radius_default": 0.05, "omega_default": math.pi / 2,
         "radii": [0.01, 0.05, 0.09, 0.13], "omegas": [0.25, 1.0, 2.0],
         "vs_R": {"whole_revolutions": [6.8678, 6.8726, 6.8743, 6.8709], "window_mean": [6.8678, 6.8726, 6.8743, 6.8709],
                  "fft_peak": [6.7216, 7.0443, 7.0304, 7.0208], "revolutions": 10.0},
         "vs_omega": {"whole_revolutions": [6.8726] * 3, "window_mean": [6.8693, 6.8716, 6.8724],
                      "fft_peak": [6.6454, 6.9555, 7.1126], "revolutions": [1.59, 6.37, 12.73]}}
    text = W.reading(F)
    assert "the window mean is the same" in text
    assert "does not measure f1" in text and "6.75, 7.00 Hz" in text
    assert "its smallest at ω = 0.25 rad/s" in text and "Neither fixed-window reading falls with ω" in text
    F["vs_omega"]["window_mean"] = [6.8724, 6.8716, 6.8693]
    assert "A fixed window reproduces a fall with ω" in W.reading(F)
    F["vs_R"]["window_scan"] = {"revolutions": [0.5, 1.0], "slope_hz_per_m": [-0.1, 0.05], "n_falling": 1,
                                "steepest": {"revolutions": 0.5, "slope_hz_per_m": -0.1,
                                             "window_mean": [6.865, 6.862, 6.859, 6.851]}}
    text = W.reading(F)
    assert "can make f1 fall with R: 1 of 2 windows" in text and "candidate cause of the paper's fall with R" in text
