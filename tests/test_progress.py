"""Progress lines (flexchaos/progress.py and the backends' use of it): plural units, a run that
reports at intervals ends at its total, and the build phase is announced."""

from __future__ import annotations

import logging

import pytest

from flexchaos import progress
from flexchaos.cli import main


@pytest.fixture
def lines(caplog):
    caplog.set_level(logging.INFO, logger="flexchaos")
    lg = logging.getLogger("flexchaos")
    old = lg.propagate
    lg.propagate = True               # the CLI's handler stops propagation; caplog listens at the root
    yield lambda: [r.getMessage() for r in caplog.records]
    lg.propagate = old


def test_phase_lines_have_plural_units_and_finish_reaches_the_total(monkeypatch, lines):
    monkeypatch.setattr(progress, "on_terminal", lambda: False)
    b = progress.bar(2000, "exudyn generalized_alpha", unit="sample")
    b.update_to(1961)                 # the last update of a run that reports every 0.2 s of wall time
    b.finish()
    b.close()
    silent = progress.bar(10, "quiet", enabled=False)      # a run without progress finishes too
    silent.finish()
    silent.close()
    one = progress.bar(1, "x", unit="step")
    one.update(1)
    one.close()
    out = lines()
    assert "exudyn generalized_alpha: started (2000 samples)" in out        # was "(2000 sample)"
    assert any(l.startswith("exudyn generalized_alpha: 2000 of 2000 samples done") for l in out)   # was 1961
    assert "x: started (1 step)" in out


def test_a_phase_without_a_count(lines):
    with progress.phase("exudyn: building the system"):
        pass
    with pytest.raises(RuntimeError), progress.phase("never done"):
        raise RuntimeError
    with progress.phase("silent", enabled=False):
        pass
    out = lines()
    assert out[0] == "exudyn: building the system ..." and out[1].startswith("exudyn: building the system: done in ")
    assert "never done ..." in out and not any(l.startswith("never done:") for l in out)
    assert not any("silent" in l for l in out)


@pytest.mark.exudyn
def test_exudyn_run_announces_its_build_and_ends_at_its_total(tmp_path, capsys):
    pytest.importorskip("exudyn")
    rc = main(["simulate", "crank_rocker", "--backend", "exudyn", "--t-end", "0.5", "--dt", "5e-4",
               "--out", str(tmp_path / "r.nc")])
    err = capsys.readouterr().err
    assert rc == 0, err
    assert "exudyn: building the system (crank_rocker, refine 2) ..." in err      # the build passed silently
    assert "exudyn generalized_alpha: started (1000 steps)" in err and "1000 of 1000 steps done" in err
