"""Chaos found and confirmed on the slider-crank with a rod–slider clearance: the positive control
(c = 0.5 mm, 5000 rpm) and the negative one (c = 0.05 mm), every indicator
(validation/clearance_chaos.py on the reference ODE of validation/clearance_reference.py).

Default suite: the series indicators on records shipped in tests/data (clearance_series.npz,
checked against its SHA-256 manifest: the compiled adaptive integrator is not bit-reproducible
across machines), and a short Benettin ensemble with bounds from its measured scatter. Slow: the
full-length controls and the Benettin table."""

import json
from pathlib import Path

import numpy as np
import pytest

from flexchaos.analysis.benettin import benettin_lle
from flexchaos.validation.bench import clearance_chaos as cc

DATA = Path(__file__).parent / "data"


@pytest.fixture(scope="module")
def shipped():
    import sys
    sys.path.insert(0, str(DATA))
    from make_series import array_sha256
    data = dict(np.load(DATA / "clearance_series.npz"))
    manifest = json.loads((DATA / "clearance_series.sha256.json").read_text())
    assert set(data) == set(manifest)
    for k, v in data.items():
        assert array_sha256(v) == manifest[k], f"{k}: SHA-256 differs from the manifest"
    out = {}
    for name in ("chaotic", "periodic"):
        rec = {k: data[f"{name}_{k}"] for k in ("strobe", "dense", "surrogate")}
        rec["dense_dt"] = float(data[f"{name}_dense_dt"][0])
        out[name] = rec
    return out


def test_shipped_chaotic_record_every_series_indicator_says_chaos(shipped):
    r = cc.series_indicators(shipped["chaotic"], cc.SHORT)
    assert r["zero_one_points"] >= 1000 and r["zero_one_K"] > 0.9 and r["zero_one_verdict"] == "chaotic"
    assert r["rosenstein_divergence"] and r["rosenstein_rise"] >= 1.0
    assert 300 < r["mle_rosenstein"] < 500                 # Benettin: 400 ± 33 1/s (ensemble below)
    assert r["surrogate_rejected"] and r["surrogate_statistic"] < r["surrogate_median"]


def test_shipped_periodic_record_every_series_indicator_says_regular(shipped):
    r = cc.series_indicators(shipped["periodic"], cc.SHORT)
    assert r["zero_one_verdict"] == "regular (repeats)"   # the once-per-revolution samples repeat
    assert not r["rosenstein_divergence"] and r["rosenstein_rise"] < 0.6
    assert not r["surrogate_rejected"]


@pytest.mark.parametrize("config, mean, each, of_mean", [(cc.CHAOTIC, 400.0, 150.0, 37.0),
                                                        (cc.PERIODIC, -406.3, 10.0, 5.0)])
def test_benettin_short_ensemble(config, mean, each, of_mean):
    """Five seeds, 25 revolutions after 20 of transient. Measured over ten seeds: chaotic
    400 ± 33 1/s (330..452), periodic −406.3 ± 0.5 1/s. Bounds: each within 4.5 sd of the
    measured mean, the mean of the five within 2.5 sd/√5 (chaotic); ±10 and ±5 1/s (periodic,
    whose spread is mostly the seed-independent transient)."""
    src = cc.ReferenceSource(config)
    T = src.period
    lams = [benettin_lle(src.system(20), d0=1e-8, renorm_interval=T / 4, n_renorm=100, seed=s).exponent
            for s in range(5)]
    assert all(abs(v - mean) < each for v in lams), lams
    assert abs(np.mean(lams) - mean) < of_mean, lams


def test_periodic_exponent_depends_steeply_on_the_held_approach_velocity():
    """The negative control's contact lasts from the first revolution on, and the law's damping
    keeps the v⁻ of the impact that began it (0.2562 m/s on the reference). The reference's
    exponent with that memory set to mujoco's v⁻ (0.2389 m/s, 7 % less) is 24 % less negative:
    why the backends' periodic exponents differ (docs/bench.md). 25 revolutions after 20 (and
    20 to settle), measured over four seeds: -308.3 ± 0.1, -406.8 ± 0.2 and (v⁻ = 0.30 m/s,
    past the collision of the two slowest Floquet multipliers, where it flattens) -425.1 ±
    0.1 1/s; bounds ±10 1/s as the short ensemble's."""
    from dataclasses import replace
    s = replace(cc.SHORT, transient=20, benettin_revs=25)
    assert cc.ReferenceSource(cc.PERIODIC).system(20).approach_velocities()[0] == pytest.approx(0.25615, abs=1e-4)
    lam = {v: cc.reference_at_approach(cc.PERIODIC, v, s)[0] for v in (0.2389, 0.2562, 0.30)}
    assert abs(lam[0.2389] + 308.3) < 10 and abs(lam[0.2562] + 406.8) < 10 and abs(lam[0.30] + 425.1) < 10, lam
    assert lam[0.2389] - lam[0.2562] > 80 > lam[0.2562] - lam[0.30]


def test_iaaft_is_not_a_null_for_a_forced_periodic_orbit(shipped):
    """Why the pseudo-periodic null: IAAFT rejects the exactly periodic control too."""
    from flexchaos.analysis.surrogates import surrogate_test
    x = shipped["periodic"]["surrogate"]
    assert surrogate_test(x, null="iaaft", n_surrogates=19, dim=4, horizon=12, seed=0, max_points=None).rejected


# ---------------------------------------------------------------- full length (slow)
@pytest.fixture(scope="module")
def controls():
    return {name: cc.indicators(cc.ReferenceSource(cfg)) for name, cfg in (("chaotic", cc.CHAOTIC),
                                                                           ("periodic", cc.PERIODIC))}


@pytest.mark.slow
def test_positive_control_every_indicator_agrees(controls):
    r = controls["chaotic"]
    assert all(r["chaotic"].values()), r["chaotic"]
    assert r["zero_one_points"] >= 1000 and r["zero_one_K"] > 0.9
    assert r["rosenstein_rise"] >= 1.0
    assert abs(r["mle_rosenstein"] - r["mle_benettin"]) < 0.25 * r["mle_benettin"]


@pytest.mark.slow
def test_negative_control_every_indicator_disagrees(controls):
    r = controls["periodic"]
    assert not any(r["chaotic"].values()), r["chaotic"]
    assert r["mle_benettin"] < 0 and r["zero_one_verdict"].startswith("regular")


@pytest.mark.slow
def test_benettin_table_is_stable():
    """Over d0 = 1e-9..1e-6, renormalisation every 1/8..1 revolution, tolerances 1e-8..1e-10 (and
    a 4x smaller step cap), contact stiffness x0.5 and x2: every exponent within 20 % of the
    table's median and > 0 by many standard errors."""
    rows = cc.benettin_table()
    lam = np.array([r["exponent"] for r in rows])
    med = np.median(lam)
    assert np.all(np.abs(lam - med) < 0.2 * med), lam
    assert all(r["exponent"] > 5 * r["stderr"] for r in rows)


@pytest.mark.slow
def test_backend_source_samples_whole_revolutions_on_fe():
    """BackendSource (the bench's view of a backend) on fe's flexible slider-crank with a
    clearance: a grid of whole steps per revolution (a multiple of 200), records at exactly
    k T / per_rev after the transient, and a dynamical system that starts there."""
    from flexchaos.models import load_model
    m = load_model("bench_slider_crank")
    joints = m.model_dump()["linkage"]["joints"]
    for j in joints:
        if j["name"] == "slider":
            j["clearance"] = {"radial": 5e-4, "stiffness": 6.95e10, "restitution": 0.9}
    m = m.with_updates(linkage={"joints": joints})
    src = cc.BackendSource("fe", cc.CHAOTIC, model=m, dt=4e-5)
    T = src.period
    assert src.steps % 200 == 0 and src.dt <= 4e-5 and src.dt * src.steps == pytest.approx(T)
    t, e = src.record(1, 1, 4)
    assert t == pytest.approx(T * np.array([1.25, 1.5, 1.75, 2.0]), rel=1e-12)
    assert e.shape == (4, 2) and np.all(np.hypot(*e.T) < 2 * 5e-4) and np.ptp(e) > 0
    sys_ = src.system(1, 1)
    assert sys_.time == pytest.approx(T, rel=1e-12)


# ---------------------------------------------------------------- backends' long records (default: fixed data)
def _stub_source(steps=200):
    """A BackendSource without a backend: its sampled run is sample j = 1, 2, ... at t = j T/per_rev
    with e_x = j, e_y = −j (the indices of the sub-samples are then the samples' own numbers)."""
    src = cc.BackendSource.__new__(cc.BackendSource)
    src.period, src.steps, src.name = 1.0, steps, "stub"

    def sampled(n_transient, n_rev, per_rev):
        j = np.arange(1, n_rev * per_rev + 1, dtype=float)
        return {"t": n_transient + j / per_rev, "ex": j[:, None], "ey": -j[:, None]}
    src.sampled = sampled
    return src


def test_backend_records_are_sub_samples_of_one_sampled_run():
    """records() of a backend takes the strobe (end of every revolution), the journal path (the
    first `dense` revolutions at 200 per revolution) and the surrogate series (every 4th sample:
    50 per revolution) from one run, at the samples records() takes from separate runs."""
    s = cc.Settings(transient=3, strobe=120, dense=7, surrogate_points=300)
    rec = cc.records(_stub_source(), s)
    np.testing.assert_array_equal(rec["strobe"], 200.0 * np.arange(1, 121))
    assert rec["dense"].shape == (7 * 200, 2) and rec["dense"][-1].tolist() == [1400.0, -1400.0]
    np.testing.assert_array_equal(rec["surrogate"], 4.0 * np.arange(1, 301))
    assert rec["dense_dt"] == 1.0 / 200


def test_long_statistics_on_a_fixed_record():
    """long_statistics on a fixed record of 2 revolutions at 4 samples each: impacts per
    revolution (not the one already on at the start), contact share, mean force, quantiles, the
    Poincaré occupation of the strobe."""
    c = 1e-3
    rec = {"t": np.arange(1, 9) / 4.0,
           "ex": np.array([0, 0, 0, 0.5e-3, 0, 0, 0, -0.95e-3])[:, None],
           "ey": np.array([0, 0, 0, 0.5e-3, 0, 0, 0, 0.05e-3])[:, None],
           "delta": np.array([-1, 1, 1, -1, -1, 1, -1, -1])[:, None] * 1e-6,
           "fn": np.array([0, 100, 300, 0, 0, 400, 0, 0], float)[:, None],
           "impacts": np.array([[0, 0.0, 5.0, 900, 0.1, 1e-6],        # on at the record's start: not counted
                                [0, 0.3, 1.0, 300, 0.7, 1e-6], [0, 1.4, 3.0, 400, 1.6, 1e-6]])}
    st = cc.long_statistics(rec, c, 1.0, 4)
    assert st["revolutions"] == 2 and st["impacts_per_rev"] == 1.0
    assert st["contact_share"] == 3 / 8 and st["mean_force"] == 100.0
    assert st["impact_velocity_p50"] == 2.0 and st["peak_force_max"] == 400.0
    h = np.array(st["poincare_histogram"])
    assert h.sum() == 2 and st["poincare_cells"] == 2 and st["poincare_halves_tv"] == 1.0
    assert cc.total_variation(h, h) == 0.0


def test_clearance_compare_tables_flag_what_is_outside():
    """The cross-backend tables from a bench record (fixed numbers): a statistic 30 % off the
    reference is flagged outside its 5 % tolerance, the others within; exponents 10 % apart are
    within 25 %, and a skipped backend is listed with its reason."""
    from flexchaos.validation.bench import clearance_compare as ccmp
    base = {"impacts_per_rev": 12.0, "contact_share": 0.78, "mean_force": 1700.0, "impact_velocity_p10": 0.2,
            "impact_velocity_p50": 1.0, "impact_velocity_p90": 2.5, "peak_force_p50": 1e4, "peak_force_p90": 2.2e4,
            "peak_force_max": 4e4, "poincare_histogram": [[5, 5], [0, 10]], "poincare_halves_tv": 0.1}
    per = {**{k: None for k in base}, "contact_share": 1.0, "mean_force": 1480.0,
           "poincare_histogram": [[20, 0], [0, 0]], "poincare_halves_tv": 0.0}
    notes = lambda st, sp: {"statistics": st, "statistics_periodic": sp, "mle_benettin": "stderr 20 1/s; surrogate (pps) p = 0.025, rejected True",  # noqa: E731
                            "zero_one_K": "chaotic (1000 once-per-revolution samples)", "mle_rosenstein": "divergence True"}
    bench = {"reference_values": {"mle_benettin": 400.0, "mle_benettin_periodic": -400.0},
             "backends": {"fe": {"values": {"mle_benettin": 440.0, "mle_benettin_periodic": -420.0},
                                 "notes": notes({**base, "mean_force": 1700 * 1.3}, per), "wall_s": 1.0},
                          "mujoco": {"values": {"mle_benettin": 420.0, "mle_benettin_periodic": -380.0},
                                     "notes": notes(base, per), "wall_s": 1.0}},
             "missing": {"exudyn": "skipped: rigid member 'rod' must be clamped to a motor"}}
    text, ok = ccmp.tables(bench, {"": base, "_periodic": per})
    assert not ok
    # a backend run on one configuration only (`flexchaos bench --config periodic`): "not run" there
    only = {k: v for k, v in bench["backends"]["mujoco"]["notes"].items() if not k.startswith("statistics") or k.endswith("_periodic")}
    part = {**bench, "backends": {**bench["backends"], "mujoco": {**bench["backends"]["mujoco"], "notes": only}}}
    ptext, _ = ccmp.tables(part, {"": base, "_periodic": per})
    assert "| c = 0.5 mm (chaotic) | mujoco | not run |" in ptext
    assert "mujoco" not in next(line for line in ptext.splitlines() if line.startswith("- c = 0.5 mm"))
    rows = [line for line in ptext.splitlines() if line.startswith("| c = 0.5 mm (chaotic) | ") and "not run" in line]
    assert len({line.count("|") for line in ptext.splitlines() if line.startswith("| c = 0.5 mm (chaotic) | impacts")}) == 1
    assert len(rows) >= 3
    row = next(line for line in text.splitlines() if "mean normal force" in line and "0.5 mm" in line)
    assert row.count("**outside**") == 2 and "+30.0%" in row        # fe vs the reference and vs mujoco
    assert "fe against reference +10.0% (within)" in text and "OUTSIDE" not in text
    assert "exudyn: skipped: rigid member 'rod'" in text
    assert text.count("**outside**") == 2


@pytest.mark.slow
@pytest.mark.parametrize("backend, spp, name", [
    ("fe", 6000, "chaotic"), ("fe", 6000, "periodic"),
    pytest.param("mujoco", 200, "chaotic", marks=pytest.mark.mujoco),
    pytest.param("mujoco", 200, "periodic", marks=pytest.mark.mujoco),   # with the step-count clock (docs/bench.md)
    pytest.param("exudyn", 200, "chaotic", marks=pytest.mark.exudyn),
    pytest.param("exudyn", 200, "periodic", marks=pytest.mark.exudyn)])
def test_backend_rows_on_full_records_agree_with_the_reference(backend, spp, name, controls):
    """The bench's rows on full records (fe about 5 min of CPU per control, mujoco about 12, exudyn
    about 17): every
    indicator gives the reference's verdict, the 0-1 test on >= 1000 once-per-revolution
    samples; the largest exponent within 25 % of the reference's (clearance_mle_across_backends);
    the chaotic record's statistics within their tolerances."""
    from flexchaos.validation.bench import clearance_compare as ccmp
    from flexchaos.validation.tolerances import TOLERANCES
    cfg = cc.CHAOTIC if name == "chaotic" else cc.PERIODIC
    r, ref = cc.indicators(cc.BackendSource(backend, cfg, steps_per_rev=spp)), controls[name]
    assert r["zero_one_points"] >= 1000
    assert TOLERANCES["clearance_mle_across_backends"].passed(r["mle_benettin"], ref["mle_benettin"])
    assert r["chaotic"] == ref["chaotic"], (r["chaotic"], ref["chaotic"])
    if name == "chaotic":
        for key, _, tkey, _ in ccmp.STATS:
            assert ccmp.check(tkey, r["statistics"][key], ref["statistics"][key])[1], key
        tv = cc.total_variation(r["statistics"]["poincare_histogram"], ref["statistics"]["poincare_histogram"])
        assert tv <= TOLERANCES["clearance_long_poincare_tv"].abs


def test_benettin_table_rows_change_what_they_say(tmp_path, capsys):
    """The per-source Benettin table (issue 13: stability over d0, the renormalisation interval,
    the time step and the contact stiffness, on every backend): each row's source has the step and
    the stiffness the row names; the reference's rows run; the formatted table states the spread
    about the median it shows; the CLI refuses an unknown source and a file that is not a table."""
    from flexchaos import backends
    from flexchaos.validation.bench import CASE_LEVELS
    base = {"d0": 1e-8, "per_rev": 4, "rtol": 1e-9, "cap": 2000, "step": 1.0, "stiffness_factor": 1.0}
    K0 = cc.Mechanism.from_model(**cc.CHAOTIC).law.stiffness
    if "fe" in backends.names():
        spp = CASE_LEVELS["clearance_slider_crank"]["fe"][0][1]
        src, text = cc._table_source("fe", cc.CHAOTIC, {**base, "step": 0.5})
        assert src.steps == 2 * spp and text == f"{src.dt:.3g} s"
        src, _ = cc._table_source("fe", cc.CHAOTIC, {**base, "stiffness_factor": 2.0})
        pin = next(j for j in src.model.linkage.joints if j.clearance is not None)
        assert pin.clearance.stiffness == pytest.approx(2 * K0) and pin.clearance.radial == cc.CHAOTIC["radial"]
    for name in ("mujoco", "exudyn"):
        if name in backends.names():
            one, _ = cc._table_source(name, cc.CHAOTIC, base)
            half, text = cc._table_source(name, cc.CHAOTIC, {**base, "step": 0.5})
            assert half.sim.contact_step == pytest.approx(one.sim.contact_step / 2) and text.endswith(" s")
            assert half.steps == one.steps
    rows = cc.benettin_table(cc.Settings(transient=2), source="reference", n_rev=2)
    assert len(rows) == len(cc.TABLE_VARIANTS)
    assert [r["d0"] for r in rows[:4]] == [1e-9, 1e-8, 1e-7, 1e-6]
    assert rows[-1]["stiffness_factor"] == 2.0 and rows[9]["step"] == "rtol 1e-10, cap T/8000"
    e = np.array([r["exponent"] for r in rows])
    assert np.all(e > 0)
    text = cc.format_benettin_table(rows)
    assert f"within {100 * np.max(np.abs(e / np.median(e) - 1)):.0f} % of the median ({np.median(e):.0f} 1/s)" in text
    assert text.count("\n| 1e-") == len(rows)
    from flexchaos.cli import main
    assert main(["study", "clearance-chaos", "--benettin-table", "fee"]) == 2
    assert "one of reference, fe, mujoco, exudyn" in capsys.readouterr().err
    bad = tmp_path / "x.json"
    bad.write_text("{}")
    assert main(["study", "clearance-chaos", "--from-json", str(bad)]) == 2
    assert "not a --benettin-table file" in capsys.readouterr().err


def test_indicators_report_progress_stage_by_stage():
    """indicators() (10-40 minutes per configuration on a backend) says when each stage ends:
    the transient, Benettin with its exponent, the records, the series indicators."""
    lines = []
    tiny = cc.Settings(transient=2, strobe=100, dense=10, surrogate_points=500, n_surrogates=19, benettin_revs=4)
    r = cc.indicators(cc.ReferenceSource(cc.CHAOTIC), tiny, progress=lines.append)
    assert len(lines) == 4
    assert "reference, c = 0.5 mm: 2 revolutions of transient" in lines[0]
    assert f"Benettin over 4 revolutions, {r['mle_benettin']:.0f}" in lines[1]
    assert "the records" in lines[2] and f"0-1 {r['zero_one_verdict']}" in lines[3]
