"""Hardening, the report page in a real browser (issue 7, item 8).

Headless Chromium opens the report's ``index.html``: the page loads without console messages,
every figure decodes (a copy of the page with a probe script appended reports each image's
natural size after the load event), and the screenshot is a rendered page with figures on it
(not blank). Negative controls show the checks can fail: a page with a broken figure and a page
that logs a console error. Skipped, with the reason, when no Chromium is installed (``.ci/run``
installs Debian's ``chromium`` when it can)."""

from __future__ import annotations

import re
import shutil
import subprocess

import numpy as np
import pytest

from flexchaos.models import load_model

BROWSER = next((shutil.which(b) for b in ("chromium", "chromium-browser", "google-chrome") if shutil.which(b)), None)
pytestmark = pytest.mark.skipif(BROWSER is None, reason="no chromium/chromium-browser/google-chrome on PATH "
                                                        "(apt-get install chromium; .ci/run does this when it can)")

FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking", "--disable-component-update",
         "--no-first-run", "--disable-sync", "--disable-extensions", "--hide-scrollbars"]
PROBE = """<script>window.addEventListener("load", () => {
  const imgs = [...document.images];
  const bad = imgs.filter(i => !(i.complete && i.naturalWidth > 0 && i.naturalHeight > 0));
  const p = document.createElement("pre"); p.id = "probe";
  p.textContent = "figures=" + imgs.length + " broken=" + bad.length + " tables=" + document.querySelectorAll("table").length;
  document.body.appendChild(p);
});</script>"""


def _browser(tmp_path, page, *extra):
    r = subprocess.run([BROWSER, *FLAGS, f"--user-data-dir={tmp_path / 'profile'}", "--enable-logging=stderr", "--v=0",
                        "--virtual-time-budget=5000", *extra, page.as_uri()],
                       capture_output=True, text=True, timeout=180)
    assert r.returncode == 0, r.stderr[-2000:]
    return r


def _console(stderr):
    return [line for line in stderr.splitlines() if ":CONSOLE" in line]


def _probe(tmp_path, html, name):
    page = tmp_path / name
    page.write_text(html.replace("</body>", PROBE + "</body>"))
    dom = _browser(tmp_path, page, "--dump-dom").stdout
    m = re.search(r'<pre id="probe">figures=(\d+) broken=(\d+) tables=(\d+)</pre>', dom)
    assert m, dom[-2000:]
    return tuple(int(v) for v in m.groups())


@pytest.fixture(scope="module")
def page(tmp_path_factory):
    """A small real report (fe, a reduced smoke preset) -> its index.html."""
    from flexchaos.validation import report as rep
    out = tmp_path_factory.mktemp("report")
    rep.PRESETS["_browser"] = rep.Preset.from_absolute(load_model("controllable_robot"),
        t_end=4.0, t_transient=1.0, radii=(0.05,), omegas=(1.5708,), n_poses=2, bif_freqs=(0.16,), bif_samples=1,
        benettin={"fe": {"dt": 1e-3, "t_transient": 0.5, "t_total": 1.0, "renorm_interval": 0.5},
                                           "other": {"dt": None, "t_transient": 0.5, "t_total": 1.0,
                                                     "renorm_interval": 0.5}},
        n_surrogates=9)
    try:
        rep.run_report("controllable_robot", backends=("fe",), preset="_browser", out=out)
    finally:
        del rep.PRESETS["_browser"]
    return out / "index.html"


def test_report_page_renders_with_its_figures_and_no_console_errors(page, tmp_path):
    figs = sorted((page.parent / "figures").glob("*.*"))
    n_figs = len(figs)
    assert n_figs >= 9 and "motion.gif" in [p.name for p in figs]       # the animation plays inline
    r = _browser(tmp_path, page, "--dump-dom")          # the page itself, untouched
    assert not _console(r.stderr), _console(r.stderr)
    assert "flexchaos report: controllable_robot" in r.stdout and 'id="verdict"' in r.stdout
    figures, broken, tables = _probe(tmp_path, page.read_text(), "probed.html")
    assert (figures, broken) == (n_figs, 0) and tables >= 2

    shot = tmp_path / "shot.png"
    _browser(tmp_path, page, f"--screenshot={shot}", "--window-size=1300,5000")
    import matplotlib.image as mpimg
    img = mpimg.imread(shot)[..., :3]
    assert img.shape[0] >= 4000 and img.shape[1] >= 1200
    ink = (img.mean(axis=2) < 0.9).mean()               # not a blank page
    assert ink > 0.02
    # figure-coloured pixels (matplotlib's default blue C0 = #1f77b4) are on the page
    blue = (np.abs(img[..., 0] - 0x1F / 255) < 0.08) & (np.abs(img[..., 1] - 0x77 / 255) < 0.08) & \
           (np.abs(img[..., 2] - 0xB4 / 255) < 0.08)
    assert blue.sum() > 500


def test_the_browser_checks_catch_a_broken_figure_and_a_console_error(page, tmp_path):
    html = page.read_text()
    first = re.search(r'src="data:image/png;base64,([A-Za-z0-9+/=]{200})', html)
    broken_html = html.replace(first.group(1), "A" * 200, 1)      # one figure's data destroyed
    figures, broken, _ = _probe(tmp_path, broken_html, "broken.html")
    assert broken == 1 and figures >= 9
    noisy = tmp_path / "noisy.html"
    noisy.write_text(html.replace("</body>", "<script>console.error('figure failed')</script></body>"))
    assert any("figure failed" in line for line in _console(_browser(tmp_path, noisy, "--dump-dom").stderr))
