"""Conformance on generated mechanisms (validation/family.py, issue 11): seeded, so the same
mechanisms on every machine. The default suite runs a small set (frequencies, delivered damping,
one short response); the whole family is marked slow."""

import math

import pytest

from flexchaos.backends import available
from flexchaos.validation.studies import family

SEED = 0


@pytest.fixture(scope="module")
def mechanisms():
    return family.generate(SEED, 5)      # one of each kind


def test_generator_draws_what_it_names(mechanisms):
    kinds = [m.name.split("_", 1)[1].rsplit("_", 1)[0] for m in mechanisms]
    assert kinds == list(family.KINDS)
    for m in mechanisms:
        assert all(mem.source for mem in m.members)           # every number with its reason
        assert m.damping.reason and m.damping.ratio == 0.02
        if m.name.startswith(("family_crank_rocker", "family_near_toggle", "family_double_rocker")):
            a, b, c = (m.member(n).length for n in ("crank", "coupler", "rocker"))
            d = m.linkage.ground_points["D"][0]
            s = sorted([a, b, c, d])
            grashof = s[0] + s[3] <= s[1] + s[2]
            lo, hi = family.transmission_range(a, b, c, d)
            if m.name.startswith("family_double_rocker"):
                assert not grashof
            else:
                assert grashof and a == s[0]
                worst = min(lo, 180 - hi)
                assert (8 <= worst <= 15) if "near_toggle" in m.name else (30 <= worst <= 60)
    # the same seed, the same family
    assert [m.hash for m in family.generate(SEED, 2)] == [m.hash for m in mechanisms[:2]]


def _assert_rows(rows):
    checked = [r for r in rows if r["passed"] is not None]
    assert checked, rows
    bad = [r for r in checked if not r["passed"]]
    assert not bad, family.format_rows(bad)


@pytest.mark.parametrize("index", [0, 2, 3])     # crank-rocker, double rocker, slider-crank
def test_frequencies_and_delivered_damping(mechanisms, index):
    variants = tuple(v for v in ("fe", "exudyn", "mujoco") if v in available())
    rows = family.check_mechanism(mechanisms[index], variants, n_poses=2, response=False)
    _assert_rows(rows)
    freq = [r for r in rows if r["check"].startswith("f1-f3")]
    assert len(freq) == len(variants) - 1
    if index != 2:
        damp = [r for r in rows if r["check"].startswith("delivered zeta") and r["backend"] in ("fe", "exudyn")]
        assert len(damp) == len([v for v in variants if v in ("fe", "exudyn")])


@pytest.mark.exudyn
def test_linear_response_fe_vs_exudyn(mechanisms):
    pytest.importorskip("exudyn")
    m = mechanisms[0]                            # crank-rocker, 16 mm rods: linear regime
    rows = family.check_mechanism(m, ("fe", "exudyn"), n_poses=1, t_end=0.05)
    rms = [r for r in rows if r["check"].startswith("RMS")]
    assert len(rms) == 3 and all("linear" in r["note"] for r in rms)
    _assert_rows(rows)


@pytest.mark.slow
def test_whole_family_frequencies_and_damping_every_backend():
    """Ten mechanisms on every installed backend and variant: frozen-pose frequencies and delivered
    damping within their tolerances. (The response RMS rows are not asserted here: mujoco's
    axially rigid chain misses 10 % on two four-bars and fe 5 % on a near-toggle four-bar in
    0.05 s runs; docs/family.md.)"""
    variants = tuple(v for v in family.VARIANTS if family.VARIANTS[v][0] in available())
    rows = []
    for m in family.generate(SEED, 10):
        rows += family.check_mechanism(m, variants, response=False)
    _assert_rows([r for r in rows if r["check"] not in ("modes",)])
    assert not any(math.isnan(r["value"]) for r in rows if r["value"] is not None)


def test_axially_rigid_twin_keeps_bending_and_mass(mechanisms):
    """The axially rigid twin (family.axially_rigid): EA × 1000, EI and ρA unchanged."""
    m = mechanisms[1]
    t = family.axially_rigid(m)
    for a, b in zip(m.members, t.members):
        assert t.bending_stiffness(b) == pytest.approx(m.bending_stiffness(a), rel=1e-12)
        assert t.mass_per_length(b) == pytest.approx(m.mass_per_length(a), rel=1e-12)
        assert t.axial_stiffness(b) == pytest.approx(family.AXIAL_RIGID_FACTOR * m.axial_stiffness(a), rel=1e-12)
    assert t.damping.coefficients() == m.damping.coefficients()


@pytest.mark.mujoco
def test_mujoco_chain_is_axially_rigid(mechanisms):
    """mujoco's hinge chain has rigid pieces: on the near-toggle four-bar (mechanism 1) its
    frequencies are fe's of the axially rigid twin (f2 within 0.3 %) and not fe's of the model
    (f2 2.3 % above); the members' axial stretch is what the chain leaves out (docs/family.md)."""
    pytest.importorskip("mujoco")
    from flexchaos.backends import create
    m = mechanisms[1]
    f_mj = create("mujoco", m).modes(n=3).frequency_hz.values
    f_fe = create("fe", m).modes(n=3).frequency_hz.values
    f_twin = create("fe", family.axially_rigid(m)).modes(n=3).frequency_hz.values
    assert abs(f_mj[1] / f_twin[1] - 1) < 0.003 < 0.02 < f_mj[1] / f_fe[1] - 1


@pytest.mark.slow
@pytest.mark.mujoco
@pytest.mark.exudyn
def test_mujoco_misfit_on_the_near_toggle_four_bar_is_the_axial_stretch(mechanisms):
    """mujoco misses exudyn's RMS x, y by 34-40 % on the near-toggle four-bar in the linear regime;
    the rows say why with the numbers, and against exudyn on the axially rigid twin it is within
    its 10 %."""
    pytest.importorskip("mujoco")
    pytest.importorskip("exudyn")
    rows = family.check_mechanism(mechanisms[1], ("exudyn", "mujoco"), n_poses=1, t_end=0.05)
    model_rows = [r for r in rows if r["check"] in ("RMS x vs exudyn", "RMS y vs exudyn")]
    assert all(r["passed"] is False and "axially rigid" in r["note"] for r in model_rows)
    twin = [r for r in rows if "axially rigid members" in r["check"]]
    assert len(twin) == 2 and all(r["passed"] for r in twin)


@pytest.mark.slow
@pytest.mark.mujoco
@pytest.mark.exudyn
def test_large_deflection_slider_crank_mujoco_within_tolerance_fe_with_its_reason():
    """The large-deflection set's slider-crank (3 mm rods, 6 rev/s, two revolutions): peak
    deflection above the linear limit; mujoco within family_large_rms_vs_exudyn.mujoco of exudyn,
    fe reported (not checked) with the reason it is not held to a tolerance there."""
    pytest.importorskip("mujoco")
    pytest.importorskip("exudyn")
    [(m, t_end)] = [(m, t) for m, t in family.large_deflection_set() if m.name == "large_slider_crank"]
    rows = family.check_mechanism(m, ("fe", "exudyn", "mujoco"), n_poses=1, t_end=t_end)
    rms = [r for r in rows if r["check"].startswith("RMS")]
    assert all("large deflection" in r["note"] for r in rms)
    mj = [r for r in rms if r["backend"] == "mujoco"]
    assert len(mj) == 3 and all(r["passed"] for r in mj)
    fe = [r for r in rms if r["backend"] == "fe"]
    assert len(fe) == 3 and all(r["passed"] is None and family.FE_LARGE_REASON in r["note"] for r in fe)


@pytest.mark.mujoco
def test_mujoco_axial_option_gives_fe_frequencies_on_the_near_toggle_four_bar(mechanisms):
    """mujoco with ``axial=True`` (a slide spring from EA per piece): the near-toggle four-bar's
    f1-f3 within 0.3 % of fe's (the axially rigid chain: f2 2.3 % above); the provenance says
    which it was."""
    pytest.importorskip("mujoco")
    from flexchaos.backends import create
    m = mechanisms[1]
    f_fe = create("fe", m).modes(n=3).frequency_hz.values
    f_ax = create("mujoco", m, axial=True).modes(n=3).frequency_hz.values
    assert max(abs(a / b - 1) for a, b in zip(f_ax, f_fe)) < 0.003


@pytest.mark.slow
@pytest.mark.mujoco
@pytest.mark.exudyn
def test_mujoco_axial_option_response_on_the_near_toggle_four_bar(mechanisms):
    """With ``axial=True`` mujoco meets its linear-regime tolerance against exudyn on the
    near-toggle four-bar that the axially rigid chain misses by 34-40 %."""
    pytest.importorskip("mujoco")
    pytest.importorskip("exudyn")
    rows = family.check_mechanism(mechanisms[1], ("exudyn", "mujoco+axial"), n_poses=1, t_end=0.05)
    rms = [r for r in rows if r["check"].startswith("RMS") and r["backend"] == "mujoco+axial"]
    assert len(rms) == 3 and all(r["passed"] for r in rms) and not any("axially rigid" in r["note"] for r in rms)
