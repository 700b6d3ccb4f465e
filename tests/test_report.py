"""The report (smoke preset, fe only), the tolerance table and run configs."""

import json
import re

import numpy as np
from html.parser import HTMLParser

import pytest

from flexchaos.cli import main
from flexchaos.errors import FlexchaosError
from flexchaos.validation.report import run_report
from flexchaos.validation.tolerances import TOLERANCES, check


@pytest.fixture(scope="module")
def report(tmp_path_factory):
    out = tmp_path_factory.mktemp("report")
    return out, run_report("controllable_robot", backends=("fe", "nope"), preset="smoke", out=out)


def test_summary_has_the_headline_numbers(report):
    out, S = report
    data = json.loads((out / "summary.json").read_text())
    B = data["backends"]["fe"]
    assert B["f1_test_pose_hz"] == pytest.approx(6.84, rel=0.005)
    assert set(B["mle_rosenstein"]) == {"x", "y", "rz", "combined"}
    assert B["mle_model"] < 0
    assert set(B["zero_one_K"]) == {"x", "y", "rz"}
    # the 0-1 test: the main run's few decorrelated samples give no verdict (not a number); the
    # once-per-period run says what it found with how it sampled
    for c in ("x", "y", "rz"):
        main_run = B["zero_one"]["main_run"][c]
        assert main_run["verdict"] == "too short" and main_run["K"] is None
        strobe = B["zero_one"]["once_per_period"][c]
        assert "once per trajectory period" in strobe["sampling"]
        assert strobe["verdict"] in ("too short", "regular", "regular (repeats)")
        assert B["zero_one_K"][c] == strobe["K"]
    assert B["wall_s"] > 0
    assert "nope" in data["skipped"]
    for c in data["checks"]:
        assert set(c) >= {"name", "backend", "value", "reference", "tolerance", "passed"}


def test_summary_records_what_the_report_cost(report):
    out, S = report
    assert S["jobs"] == 1 and len(S["load_average"]) == 3
    assert S["cpu_s_workers"]["fe: exponents vs R"][2] == 2      # two radii in the smoke preset
    c = S["cost"]
    assert 0 < c["cpu_s_this_process"] <= S["cpu_s_process"] and c["projected_wall_s"] > c["cpu_s_this_process"]
    assert c["largest_parts"] and all(v["projected_s"] >= 0 for v in c["parts"].values())


def test_outputs_written(report):
    out, S = report
    for f in ("index.html", "report.md", "summary.json", "fe_response.nc", "fe_modes.nc"):
        assert (out / f).is_file(), f
    figs = sorted(p.name for p in (out / "figures").glob("*.png"))
    assert "fig12_bifurcation_fe.png" in figs and "divergence_fe.png" in figs and len(figs) >= 9


def test_html_is_self_contained_and_parses(report):
    out, S = report

    class P(HTMLParser):
        imgs, srcs = 0, []

        def handle_starttag(self, tag, attrs):
            if tag == "img":
                self.imgs += 1
                self.srcs.append(dict(attrs)["src"])

    p = P()
    p.feed((out / "index.html").read_text())
    assert p.imgs >= 9 and all(s.startswith(("data:image/png;base64,", "data:image/gif;base64,")) for s in p.srcs)
    assert sum(s.startswith("data:image/gif;base64,") for s in p.srcs) == 1          # the animation


def test_verdict_follows_from_indicators(report):
    """One verdict per backend; the linear-periodic claim only for fe and only with its Floquet
    numbers; the class follows from the sign of the largest exponent."""
    out, S = report
    B = S["backends"]["fe"]
    assert "model-based exponent" in S["verdict"]
    V = B["verdict"]
    assert V["class"] in ("regular", "chaotic", "unstable", "undecided")
    fl = B["floquet"]["largest_exponent"]
    assert ("cannot be chaotic" in V["sentence"]) == (fl is not None)
    assert f"{fl:.4g}" in V["sentence"]
    assert V["class"] == ("regular" if fl < 0 else "unstable")
    assert "cannot be chaotic" not in S["verdict"].replace(V["sentence"], "")


def test_verdict_gap_is_not_a_vote():
    from flexchaos.validation.report.sections.verdict import backend_verdict, verdicts
    S = {"paper": {"mle_rosenstein": {}}, "backends": {
        "fe": {"floquet": {"largest_exponent": -0.86, "period": 4.0}, "mle_model": -0.863, "zero_one_K": {"x": 0.1}},
        "exudyn": {"floquet": {"error": "x", "largest_exponent": None}, "mle_model": None, "zero_one_K": {"x": 0.9}}}}
    text = verdicts(S)
    assert S["backends"]["exudyn"]["verdict"]["class"] == "undecided"
    assert "gap" in text and "Every backend with a model-based exponent (fe)" in text
    assert backend_verdict("mujoco", {"floquet": {"largest_exponent": -0.85}, "mle_model": 0.2})["class"] == "undecided"
    assert backend_verdict("mujoco", {"mle_model": -0.85, "zero_one_K": {"x": 0.1}})["class"] == "regular"


def test_summary_has_floquet_paper_style_and_estimable(report):
    out, S = report
    data = json.loads((out / "summary.json").read_text())
    B = data["backends"]["fe"]
    assert B["floquet"]["largest_exponent"] == pytest.approx(-0.8603, rel=1e-3)
    assert len(B["floquet"]["exponents"]) == 10
    assert set(B["mle_rosenstein_paper_style"]) == {"x", "y", "rz", "combined"}
    assert set(B["estimable"]) == {"x", "y", "rz", "combined"} and all(isinstance(v, bool) for v in B["estimable"].values())
    assert B["verdict"]["class"] == "regular"
    assert np.array(data["stability"]["largest_exponent"]).shape == (2, 2)
    assert any(c["name"].startswith("model-based exponent (Benettin) vs the largest Floquet") for c in data["checks"])
    groups = {r["parameter"] for r in B["rosenstein_sensitivity"]}
    assert groups == {"embedding dimension", "delay [samples]", "fit window [s]", "record length [s]",
                      "transient cut [s]", "sampling step [s]"}
    F = data["fig5"]
    assert len(F["vs_omega"]["floquet"]) == len(F["omegas"]) and len(F["vs_R"]["frozen_mean"]) == len(F["radii"])
    assert all(abs(f - 6.87) < 0.02 for f in F["vs_omega"]["floquet"])
    md = (out / "report.md").read_text()
    for title in ("## Verdict per backend", "## Floquet exponents", "## Stability map (fe)", "## Fig. 5, computed",
                  "## Rosenstein's slope"):
        assert title in md


def test_estimable_flags_a_repeating_series():
    """A periodic signal sampled a whole number of times per period, with a faint decaying
    transient (as the robot's responses), has its neighbours one period later at the transient's
    size: not estimable; a noisy one has real neighbours."""
    from flexchaos.analysis import lyapunov_rosenstein
    from flexchaos.validation.report.sections.exponents import estimable
    t = np.arange(20000) * 0.01
    x = (np.sin(2 * np.pi * 0.25 * t) + 0.3 * np.sin(2 * np.pi * 0.5 * t + 0.4)
         + 1e-6 * np.exp(-t / 30) * np.sin(2 * np.pi * 1.7 * t))
    r = lyapunov_rosenstein(x, 0.01)
    e = estimable(r, x)
    assert not e["estimable"] and e["why"] == "not estimable (the series repeats to 1e-7)"
    y = x + 1e-2 * np.random.default_rng(0).standard_normal(x.size)
    assert estimable(lyapunov_rosenstein(y, 0.01), y)["estimable"]


def test_sweeps_resume(report, tmp_path):
    out, S = report
    files = sorted((out / "sweeps").rglob("*.json"))
    assert files
    stamps = {f: f.stat().st_mtime_ns for f in files}
    run_report("controllable_robot", backends=("fe",), preset="smoke", out=out)
    assert all(f.stat().st_mtime_ns == stamps[f] for f in files)      # points were reused, not recomputed


def test_failing_check_shows_as_failing():
    row = check("f1", "exudyn", 7.5, 6.84, "f1_vs_fe.exudyn")
    assert row["passed"] is False and row["value"] == 7.5
    assert check("f1", "exudyn", float("nan"), 6.84, "f1_vs_fe.exudyn")["passed"] is False
    assert all(t.reason for t in TOLERANCES.values())
    # a model's reference brings its own tolerance and reason
    from flexchaos.models import load_model
    from flexchaos.validation.report.references import reference_checks, tolerance_for
    m = load_model("controllable_robot")
    ref = m.references[0]
    row = check("f1", "mujoco", 7.5, ref.value, tolerance_for(ref, "mujoco"))
    assert row["passed"] is False and row["tolerance"] == 0.035 and "mujoco is not calibrated" in row["reason"]
    assert reference_checks(m, "fe") == []                       # nothing computed: no check


def test_unwritable_output_folder(tmp_path, capsys):
    blocker = tmp_path / "file"
    blocker.write_text("")
    assert main(["report", "--backends", "fe", "--out", str(blocker / "sub")]) == 2
    assert f"{blocker} is not a folder" in capsys.readouterr().err        # refused before any work
    with pytest.raises(FlexchaosError, match="cannot write to the output folder"):      # from Python
        run_report("controllable_robot", backends=("fe",), preset="smoke", out=blocker / "sub")


def test_run_config_and_backend_override(tmp_path, capsys):
    cfg = tmp_path / "run.yaml"
    cfg.write_text("model: controllable_robot\nbackend: fe\ntask: modes\nsettings: {n: 2}\n")
    assert main(["run", str(cfg)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["backend"] == "fe" and len(out["frequencies_hz"]) == 2
    assert main(["run", str(cfg), "--backend", "nope"]) == 2
    assert "unknown backend 'nope'" in capsys.readouterr().err
    cfg.write_text("task: modes\ncolour: red\n")
    assert main(["run", str(cfg)]) == 2
    assert "unknown key 'colour'" in capsys.readouterr().err


def test_example_run_config_simulates(tmp_path, monkeypatch, capsys):
    from flexchaos.models.loader import BUNDLED_DIR
    monkeypatch.chdir(tmp_path)
    text = (BUNDLED_DIR / "run_example.yaml").read_text().replace("t_end: 20.0", "t_end: 1.0")
    (tmp_path / "ex.yaml").write_text(text)
    assert main(["run", str(tmp_path / "ex.yaml")]) == 0
    assert (tmp_path / "run_example.nc").is_file()


def test_changed_preset_reruns_in_the_same_folder(report, monkeypatch):
    """Sweep folders are keyed by their parameters: after an upgrade or a changed preset, a report
    in an old output folder computes the new points instead of refusing the folder."""
    from dataclasses import replace
    from flexchaos.validation import report as rep
    out, S = report
    monkeypatch.setitem(rep.PRESETS, "smoke", replace(rep.PRESETS["smoke"], radii=(0.8, 1.0)))    # 0.04, 0.05 m
    S2 = run_report("controllable_robot", backends=("fe",), preset="smoke", out=out)
    assert S2["backends"]["fe"]["sweeps"]["R"] == [0.04, 0.05]
    assert len(list((out / "sweeps").glob("fe_mle_R-*"))) == 2


def test_page_top_conclusion_verdicts_then_figures_in_the_papers_order(report):
    """The page opens with the three-sentence conclusion and the per-backend verdict table, then
    the figures in the paper's order, each captioned with its data files; the details are folded."""
    from flexchaos.validation.report.page import conclusion, strip_images
    out, S = report
    page = strip_images((out / "index.html").read_text())
    assert len(conclusion(S)) == 3
    i_conc, i_table, i_fig, i_det = (page.index(s) for s in ('id="conclusion"', 'id="verdicts"', "<figure>", "<details>"))
    assert i_conc < i_table < i_fig < i_det
    assert page.count("<figure>") == page.count("<figcaption>") == len(list((out / "figures").glob("*.*")))
    order = [m for m in re.findall(r'<img alt="([^"]+)"', page)]
    ranks = [next(i for i, p in enumerate(["linkage", "modes", "motion", "fig5", "response_x", "response_y",
                                          "response_rz", "phase", "divergence", "fig12", "fig13", "fig14"])
                  if a.startswith(p)) if not a.startswith(("stability", "clearance")) else 99 for a in order]
    assert ranks == sorted(ranks), order
    for href in re.findall(r'<a href="([^"]+)"', page):                # every data link resolves
        assert (out / href).exists(), href
    assert 'href="fe_response.nc"' in page and 'href="fe_modes.nc"' in page and 'href="fe_frames.nc"' in page
    B = S["backends"]["fe"]
    assert f"<td>{B['verdict']['class']}</td>" in page                  # the verdict the report computed, not a second one
    md = (out / "report.md").read_text()
    assert md.index("## Conclusion") < md.index("## Verdict per backend") < md.index("## Figures") < md.index("## Details")


def test_one_table_model_renders_markdown_and_html():
    """A table is built once and rendered both ways: the same cells, Markdown's pipes kept out of
    cells, code marks as <code>, a failed check bold in Markdown and a ``fail`` row in HTML."""
    from flexchaos.validation.report.page import Para, Section, checks_table, strip_images
    S = {"checks": [{"name": "f1 vs fe", "backend": "mujoco", "value": 6.9, "reference": 6.84, "tolerance": 0.03,
                     "kind": "rel", "passed": True},
                    {"name": "RMS x | y", "backend": "`exudyn`", "value": 1.5, "reference": 1.0, "tolerance": 0.1,
                     "kind": "rel", "passed": False}]}
    t = checks_table(S)
    md = t.markdown()
    assert md[0] == "| check | backend | value | reference | tolerance | result |" and len(md) == 4
    assert md[2] == "| f1 vs fe | mujoco | 6.9 | 6.84 | 0.03 (rel) | pass |"
    assert md[3] == "| RMS x / y | `exudyn` | 1.5 | 1 | 0.1 (rel) | **FAIL** |"
    h = t.html()
    assert h.count("<tr class=pass>") == 1 and h.count("<tr class=fail>") == 1
    assert "<td><code>exudyn</code></td>" in h and "<td><b>FAIL</b></td>" in h and "RMS x | y" in h
    sec = Section("Checks", [Para("two `checks`"), t], summary="Checks (1 of 2 pass)", open=True)
    assert sec.markdown()[:3] == ["### Checks", "", "two `checks`"]
    assert strip_images(sec.html()).startswith("<details open><summary>Checks (1 of 2 pass)</summary>"
                                               "<p>two <code>checks</code></p><table>")


def test_report_has_the_assumptions_table_and_fig5_over_a_fixed_window(report):
    """Issue 12, parts 4-5: the smoke preset computes the model's row of the assumptions table and
    Fig. 5 over a fixed window; both are in summary.json, report.md and the figures."""
    from flexchaos.validation.report import PRESETS
    out, S = report
    data = json.loads((out / "summary.json").read_text())
    A = data["assumptions"]
    assert A["preset"] == "smoke" and [r["key"] for r in A["rows"]] == ["model"]
    row = A["rows"][0]
    assert row["frequencies_hz"][0] == pytest.approx(6.84, rel=1e-4) and len(row["frequencies_hz"]) == 4
    assert row["largest_exponent"] < 0 and all(row["rms"][c] > 0 for c in ("x", "y", "rz"))
    assert row["largest_exponent"] == pytest.approx(data["backends"]["fe"]["floquet"]["largest_exponent"], rel=0.01)
    F = data["fig5_window"]
    assert len(F["vs_R"]["fft_peak"]) == len(PRESETS["smoke"].radii) == len(F["vs_R"]["window_mean"])
    assert len(F["vs_omega"]["window_mean"]) == len(PRESETS["smoke"].omegas)
    md = (out / "report.md").read_text()
    assert "How much the conclusions depend on what the paper leaves out (fe)" in md
    assert "Fig. 5 over a fixed time window (fe)" in md and "The paper's f1 falls with R" in md
    assert (out / "figures" / "fig5_window_fe.png").is_file()


def _tiny_preset(rep):
    from flexchaos.models import load_model
    return rep.Preset.from_absolute(load_model("controllable_robot"),
                      t_end=4.0, t_transient=1.0, radii=(0.05, 0.06), omegas=(1.5708,), n_poses=2, bif_freqs=(0.16,),
                      bif_samples=2, n_surrogates=9,
                      benettin={k: {"dt": dt, "t_transient": 0.5, "t_total": 1.0, "renorm_interval": 0.5}
                                for k, dt in (("fe", 1e-3), ("other", None))})


def _results_only(S):
    """summary.json without what depends on when and how it ran (times, costs, load, jobs)."""
    drop = {"wall_s_parts", "cpu_s_parts", "cpu_s_workers", "wall_s", "cost", "cpu_s_process", "jobs",
            "load_average", "provenance"}
    if isinstance(S, dict):
        return {k: _results_only(v) for k, v in S.items() if k not in drop and "wall_s" not in k}
    if isinstance(S, list):
        return [_results_only(v) for v in S]
    return S


def _close(a, b, path=""):
    """Equal, floats to 1e-9 relative (the sweep points ran in worker processes in one report
    and in this process in the other: BLAS may sum in another order)."""
    if isinstance(a, dict) and isinstance(b, dict):
        assert set(a) == set(b), f"{path}: keys {set(a) ^ set(b)}"
        for k in a:
            _close(a[k], b[k], f"{path}/{k}")
    elif isinstance(a, list) and isinstance(b, list):
        assert len(a) == len(b), path
        for i, (u, v) in enumerate(zip(a, b)):
            _close(u, v, f"{path}[{i}]")
    elif isinstance(a, float) and isinstance(b, float):
        if np.isnan(a) or np.isnan(b):       # "no number" (e.g. a standard error of too few intervals) in both
            assert np.isnan(a) and np.isnan(b), path
            return
        assert a == pytest.approx(b, rel=1e-9, abs=1e-300), path
    else:
        assert a == b, path


@pytest.mark.slow
def test_background_sweeps_give_the_serial_report_and_its_cost(tmp_path, monkeypatch):
    """With --jobs 2 the sweeps run in a background process beside the main runs
    (validation/prefetch.py); the report reads their points from disk: the same results as a
    serial report, and the sweep workers' CPU seconds in the cost."""
    from flexchaos.validation import report as rep
    monkeypatch.setitem(rep.PRESETS, "tiny", _tiny_preset(rep))
    S1 = run_report("controllable_robot", backends=("fe",), preset="tiny", out=tmp_path / "serial")
    S2 = run_report("controllable_robot", backends=("fe",), preset="tiny", out=tmp_path / "background", jobs=2)
    _close(_results_only(S1), _results_only(S2))
    assert S2["jobs"] == 2 and S1["jobs"] == 1
    w = S2["cpu_s_workers"]
    assert w["fe: exponents vs R"][2] == 2 and w["fe: bifurcation over the excitation frequency"][2] == 1
    assert all(v[0] > 0 and v[1] <= v[0] for v in w.values())
    for S in (S1, S2):
        c = S["cost"]
        assert c["projected_wall_s_overlapped"] <= c["projected_wall_s"]
        assert c["projected_wall_s"] >= c["cpu_s_this_process"] > 0
    # serial: the points ran in the report's own process, whose CPU time is not counted twice
    assert S1["cost"]["cpu_s_this_process"] <= S1["cpu_s_process"] - S1["cost"]["cpu_s_sweep_workers"] + 1e-6
    assert not list((tmp_path / "background").rglob("*.part"))


def test_cost_projection_spreads_sweep_points_over_the_cores():
    from flexchaos.validation.report import cost_projection
    S = {"cpu_s_parts": {"a": 10.0, "b: sweep": 0.5}, "cpu_s_workers": {"b: sweep": [40.0, 30.0, 4]},
         "cpu_s_process": 12.0}
    c = cost_projection(S, cores=2)
    # serial 10 + 0.5 + 1.5 untimed; the sweep max(40 / 2, 30) = 30 (its largest point)
    assert c["cpu_s_this_process"] == pytest.approx(12.0) and c["projected_wall_s"] == pytest.approx(42.0)
    assert c["projected_wall_s_overlapped"] == pytest.approx((12.0 + 40.0) / 2)
    S["cpu_s_workers"]["b: sweep"] = [40.0, 5.0, 8]
    assert cost_projection(S, cores=4)["projected_wall_s"] == pytest.approx(12.0 + 10.0)
    # inline (jobs = 1): the process's CPU holds the points' already
    S = {"cpu_s_parts": {"a": 10.0, "b: sweep": 40.5}, "cpu_s_workers": {"b: sweep": [40.0, 30.0, 4]},
         "cpu_s_process": 52.0}
    assert cost_projection(S, cores=2, inline=True)["cpu_s_this_process"] == pytest.approx(12.0)


def test_a_prefetched_sweep_is_read_not_recomputed(tmp_path):
    """The report's own run_sweep call after the prefetch reads the points the background
    process wrote (the same results as computing them here) and computes nothing again."""
    from flexchaos.analysis.testsystems import demo_point
    from flexchaos.analysis.sweep import run_sweep
    from flexchaos.validation.report.prefetch import Prefetch
    params = [{"r": float(r), "n": 300, "log_dir": str(tmp_path / "log")} for r in (3.6, 3.8, 4.0)]
    (tmp_path / "log").mkdir()
    pf = Prefetch([(run_sweep, (demo_point, params, tmp_path / "a"), {"jobs": 2, "seed": 3, "progress": False})], jobs=2)
    assert pf.wait(0) is None
    pf.stop()
    assert len(list((tmp_path / "log").iterdir())) == 3
    got = run_sweep(demo_point, params, tmp_path / "a", jobs=2, seed=3, progress=False)
    assert len(list((tmp_path / "log").iterdir())) == 3          # read from disk
    assert got == run_sweep(demo_point, params, tmp_path / "b", jobs=1, seed=3, progress=False)


def test_prefetched_backend_sweeps_in_one_pool_write_the_files_of_a_pool_per_sweep(tmp_path):
    """The prefetch runs its sweeps in one pool (analysis.shared_pool): the workers keep the fe
    simulator they built (tasks.simulator) and its phase tables from one sweep to the next. The
    point files are byte for byte those of each sweep computed on its own with a new simulator
    (here in this process, as jobs=1 does)."""
    from flexchaos.analysis.sweep import run_sweep, sweep_cpu
    from flexchaos.models import load_model
    from flexchaos.validation.report import tasks
    from flexchaos.validation.report.prefetch import Prefetch
    b = {"model": "controllable_robot", "model_hash": load_model("controllable_robot").hash, "backend": "fe"}
    sweeps = [(tasks.f1_along_trajectory, [{**b, "radius": R, "n_poses": 2} for R in (0.03, 0.05)], "f1"),
              (tasks.chaos_indicators, [{**b, "radius": R, "t_end": 12.0, "t_transient": 2.0} for R in (0.05, 0.03)], "mle")]
    pf = Prefetch([(run_sweep, (f, p, tmp_path / "shared" / d), {"jobs": 2, "progress": False}) for f, p, d in sweeps],
                  jobs=2)
    assert pf.wait(0) is None and pf.wait(1) is None
    pf.stop()
    for f, p, d in sweeps:
        tasks.simulator.cache_clear()
        run_sweep(f, p, tmp_path / "own" / d, jobs=1, progress=False)
        files = sorted(q.name for q in (tmp_path / "own" / d).glob("point_*"))
        assert len(files) == 2
        for name in files:
            assert (tmp_path / "shared" / d / name).read_bytes() == (tmp_path / "own" / d / name).read_bytes(), name
        assert len(sweep_cpu(tmp_path / "shared" / d)) == 2


def test_a_failed_prefetch_item_is_reported_and_the_next_runs(tmp_path):
    from flexchaos.analysis.sweep import run_sweep
    from flexchaos.analysis.testsystems import demo_point
    from flexchaos.validation.report.prefetch import Prefetch
    (tmp_path / "a").mkdir()
    (tmp_path / "a" / "sweep.json").write_text('{"params": [], "seed": 99}')     # another sweep's folder
    pf = Prefetch([(run_sweep, (demo_point, [{"r": 3.9, "n": 100}], tmp_path / "a"), {"progress": False}),
                   (run_sweep, (demo_point, [{"r": 3.9, "n": 100}], tmp_path / "b"), {"progress": False})], jobs=1)
    assert "holds a different sweep" in pf.wait(0)
    assert pf.wait(1) is None
    pf.stop()


def test_prefetch_stop_ends_the_background_process_and_its_workers(tmp_path):
    import time
    from flexchaos.analysis.testsystems import demo_point
    from flexchaos.analysis.sweep import run_sweep
    from flexchaos.validation.report.prefetch import Prefetch
    pf = Prefetch([(run_sweep, (demo_point, [{"r": 3.9, "n": 300}], tmp_path / "a"), {"jobs": 2, "progress": False}),
                   (time.sleep, (120,), {})], jobs=2)
    assert pf.wait(0) is None and (tmp_path / "a" / "point_00000.json").is_file()
    t0 = time.perf_counter()
    pf.stop()
    assert time.perf_counter() - t0 < 15 and not pf._proc.is_alive()


def test_report_has_the_robot_clearance_boundary(report):
    """Issue 13, part 4: every preset computes the pins' load boundary (validation/robot_clearance.py);
    the smoke preset runs no map point; the verdict text says what contact loss would take."""
    out, S = report
    data = json.loads((out / "summary.json").read_text())
    C = data["clearance_map"]
    assert set(C["boundary"]) == {"E", "C"} and C["points"] == []
    assert 10 < C["boundary"]["E"]["omega_star"] < 30 and C["boundary"]["E"]["paper"]["min_N"] > 200
    assert "passes through zero at ω*" in C["conclusion"] and "With a clearance joint" in data["verdict"]
    assert (out / "figures" / "clearance_map_fe.png").is_file()
    assert "The robot with a clearance joint (fe)" in (out / "report.md").read_text()
