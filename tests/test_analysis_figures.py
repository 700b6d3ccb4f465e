"""Every figure function draws (Agg, object API) and returns a Figure that saves to PNG."""

import numpy as np
from matplotlib.figure import Figure

from flexchaos.analysis import figures as F
from flexchaos.analysis import testsystems as ts
from flexchaos.analysis.phase import stroboscopic
from flexchaos.analysis.rosenstein import lyapunov_rosenstein
from flexchaos.analysis.spectrum import amplitude_spectrum
from flexchaos.analysis.sweep import Bifurcation


def test_all_figures_render(tmp_path):
    t = np.arange(3000) * 0.01
    x = ts.quasiperiodic_series(3000, 0.01)
    v = np.gradient(x, 0.01)
    figs = [
        F.time_history(t, x, label="x"),
        F.amplitude_spectrum_plot(amplitude_spectrum(x, 0.01), fmax=5),
        F.phase_portrait_plot(x, v),
        F.poincare_plot(stroboscopic(t, np.column_stack([x, v]), period=1.0)),
        F.divergence_plot(lyapunov_rosenstein(ts.henon_series(500), 1.0)),
        F.bifurcation_plot(Bifurcation("R", np.array([1.0, 2.0]), [np.array([0.1]), np.array([0.2, 0.3])], [])),
        F.indicator_plot([1, 2, 3], [0.1, 0.4, 0.2], flags=[False, True, False], ylabel="MLE [1/s]"),
    ]
    for k, fig in enumerate(figs):
        assert isinstance(fig, Figure)
        path = tmp_path / f"f{k}.png"
        fig.savefig(path)
        assert path.stat().st_size > 1000


def test_figures_draw_on_given_axes():
    fig = Figure()
    ax1, ax2 = fig.subplots(1, 2)
    out = F.time_history([0, 1], [0, 1], ax=ax1)
    F.divergence_plot(lyapunov_rosenstein(ts.logistic_series(500, x0=0.3), 1.0), ax=ax2)
    assert out is fig and len(ax2.lines) >= 2
