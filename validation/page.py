"""The report's pages (``index.html`` and ``report.md``): what a reader sees first.

Top: the conclusion in three sentences, the per-backend verdict table, then the figures in the
paper's order, each with a caption that says what it shows, what to look for, and the data
file(s) it was drawn from. Below, folded (``<details>``): the indicators in full, the headline
numbers, the mode-shape MAC table, the checks and the provenance.

This module renders what the report computed (the summary ``S``) and computes nothing: the
verdict comes from :mod:`.verdict` (``S["verdict"]``; a backend's own in
``S["backends"][name]["verdict"]`` with its ``class`` and ``sentence``). Every table, paragraph
and folded section is built once as a small document model (:class:`Table`, :class:`Para`,
:class:`Heading`, :class:`Items`, :class:`Section`) and rendered twice, as Markdown (report.md)
and as HTML (index.html)."""

from __future__ import annotations

import base64
import html
import json
import re
from dataclasses import dataclass, field
from pathlib import Path


# ---------------------------------------------------------------------------- the document model
@dataclass(frozen=True)
class Strong:
    """Emphasised cell text (Markdown ``**…**``, HTML ``<b>``)."""
    text: str


def _cell_md(c) -> str:
    if isinstance(c, Strong):
        return f"**{_cell_md(c.text)}**"
    return str(c).replace("|", "/")


def _inline_html(text) -> str:
    """Escaped text with Markdown's ``code`` marks as <code>."""
    return re.sub(r"`([^`]*)`", r"<code>\1</code>", html.escape(str(text)))


def _cell_html(c) -> str:
    if isinstance(c, Strong):
        return f"<b>{_cell_html(c.text)}</b>"
    return _inline_html(c)


@dataclass(frozen=True)
class Table:
    """A table: header, rows of cells (str or :class:`Strong`), optional HTML row classes and id."""
    head: list
    rows: list
    row_classes: list | None = None
    id: str | None = None

    def markdown(self) -> list[str]:
        return (["| " + " | ".join(self.head) + " |", "|" + "---|" * len(self.head)]
                + ["| " + " | ".join(_cell_md(c) for c in r) + " |" for r in self.rows])

    def html(self) -> str:
        ident = f' id="{self.id}"' if self.id else ""
        classes = self.row_classes or [None] * len(self.rows)
        return (f"<table{ident}><tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in self.head) + "</tr>"
                + "".join((f"<tr class={k}>" if k else "<tr>") + "".join(f"<td>{_cell_html(c)}</td>" for c in r)
                          + "</tr>" for r, k in zip(self.rows, classes)) + "</table>")


@dataclass(frozen=True)
class Para:
    """A paragraph (Markdown's ``code`` marks become <code> in HTML)."""
    text: str
    id: str | None = None
    cls: str | None = None

    def markdown(self) -> list[str]:
        return [self.text]

    def html(self) -> str:
        attrs = (f' id="{self.id}"' if self.id else "") + (f" class={self.cls}" if self.cls else "")
        return f"<p{attrs}>{_inline_html(self.text)}</p>"


@dataclass(frozen=True)
class Heading:
    text: str
    level: int = 2

    def markdown(self) -> list[str]:
        return ["#" * self.level + " " + self.text]

    def html(self) -> str:
        return f"<h{self.level}>{html.escape(self.text)}</h{self.level}>"


@dataclass(frozen=True)
class Items:
    """A bulleted list."""
    items: list

    def markdown(self) -> list[str]:
        return [f"- {i}" for i in self.items]

    def html(self) -> str:
        return "<ul>" + "".join(f"<li>{_inline_html(i)}</li>" for i in self.items) + "</ul>"


def blocks_markdown(blocks) -> list[str]:
    """Markdown lines of blocks, each after a blank line."""
    out = []
    for b in blocks:
        out += ["", *b.markdown()]
    return out


def blocks_html(blocks) -> str:
    return "".join(b.html() for b in blocks)


@dataclass(frozen=True)
class Section:
    """A folded section of the details: ``### title`` in Markdown, ``<details>`` in HTML (with
    ``summary`` as its label when given)."""
    title: str
    blocks: list = field(default_factory=list)
    summary: str | None = None
    open: bool = False

    def markdown(self) -> list[str]:
        return [f"### {self.title}", *blocks_markdown(self.blocks)]

    def html(self) -> str:
        return details_block(self.summary or self.title, blocks_html(self.blocks), open_=self.open)

# ---------------------------------------------------------------------------- figures and captions
#: figure file stems (prefixes; the longest match wins) in the paper's order: (prefix, label,
#: title, what it shows and what to look for, data-file kind). ``{b}`` is the backend in the stem.
FIGURES = [
    ("linkage", "Figs. 1-2", "The linkage the model describes",
     "The mechanism at the test pose and at the start of the trajectory, to scale: members labelled with their "
     "lengths and coloured by rigid body, joints by type, the DH frames of the serial description over it and the "
     "wrist's circle. Look for: the last DH frame on the tool point (the serial and closed-chain readings agree), "
     "both loops assembled as parallelograms, the circle within reach.", "model"),
    ("modes", "Fig. 4 (Sec. 4.2)", "Mode shapes at the test pose",
     "The first four mode shapes of every backend over the undeformed linkage (grey), with their frequencies; the "
     "shapes are interpolated to common stations, each backend with its own element. Look for: the backends' "
     "curves on top of each other (MAC values in the details) and which member carries each mode.", "modes"),
    ("motion", "(not in the paper)", "The motion along the circle",
     "One revolution after one from rest, every backend side by side: the rigid linkage in grey, the deformed one "
     "with the elastic displacement magnified by the factor in the picture, and the wrist's trail. Look for: the "
     "deflection is mostly the sag under gravity, changing slowly with the pose; the backends move alike.", "frames"),
    ("fig5_f1", "Fig. 5", "First natural frequency along the trajectory",
     "f1 at frozen poses over one revolution (mean and range) against the radius R (left) and the speed ω (right). "
     "Look for: whether f1 falls with R as the paper reports; no dependence on ω, since frozen poses do not move.", "sweep:f1_R"),
    ("fig5_computed_", "Fig. 5 (computed)", "f1 of the moving structure ({b})",
     "f1 against R (left) and ω (right) three ways: the frozen-pose mean over the circle, the Floquet frequency of "
     "the leading mode (the frequency the moving structure rings at, phase tracked through the period) and the same "
     "with geometric stiffness from gravity and the inertial axial loads. Look for: how far the motion moves f1 "
     "from the frozen poses, and the direction of the trend with R against the paper's.", "summary"),
    ("fig5_window_", "Fig. 5 (computed, fixed window)", "f1 from whole revolutions against a fixed window ({b})",
     "f1 against R (left) and ω (right): the frozen-pose mean over whole revolutions, over the fixed window of the "
     "model's run (40 s from the circle's start), the FFT peak near f1 of the wrist response over that window, and "
     "(left) the window of a fraction of revolutions that makes f1 fall fastest with R. Look for: which reading, "
     "if any, falls with R and ω as the paper's f1 does.", "summary"),
    ("response_x", "Fig. 6", "Wrist response in x",
     "Elastic displacement, velocity and acceleration of the wrist tip in x relative to the rigid motion, and the "
     "displacement's amplitude spectrum. Look for: the start transient decaying within seconds, then a periodic "
     "response locked to the trajectory's period; spectral lines at its harmonics and near f1.", "response"),
    ("response_y", "Fig. 7", "Wrist response in y",
     "As Fig. 6 for the plane's y (global Z). Look for: the gravity sag as the mean, varying with the pose.",
     "response"),
    ("response_rz", "Fig. 8", "Wrist response about z",
     "As Fig. 6 for the rotation about the plane normal.", "response"),
    ("phase_", "Figs. 9-10", "Phase portraits and Poincaré maps ({b})",
     "Phase portraits after the transient (top) and Poincaré points (bottom: velocity-zero crossings, and once per "
     "trajectory period in red). Look for: a closed curve and a few repeating once-per-period points (periodic "
     "motion) rather than a filled band and a cloud (chaos).", "response"),
    ("divergence_paper_style_", "Fig. 11 (paper style)", "Rosenstein on the whole record ({b})",
     "The divergence curves as the paper computes them (the start transient kept) with the fitted lines. Look for: "
     "how little the fitted lines rise (in e-folds) — a slope is not a divergence.", "response"),
    ("divergence_", "Fig. 11", "Rosenstein divergence curves ({b})",
     "Mean log distance of initially nearest neighbours against time, after the transient, with the fitted line and "
     "window. Look for: a straight rise of at least one e-fold (exponential divergence); a flat or saturating curve "
     "makes the slope meaningless.", "response"),
    ("fig12_bifurcation_", "Fig. 12", "Bifurcation diagram ({b})",
     "Once-per-period samples of the wrist response after the transient against the excitation frequency. Look for: "
     "one point per frequency is period-1 motion; spreading points would be bifurcations or chaos.", "sweep:bifurcation"),
    ("fig13_", "Fig. 13", "Largest Lyapunov exponent against the radius",
     "Rosenstein slopes per channel against R (stars: exponential divergence found). Look for: whether any positive "
     "value comes with a star; without one it is not evidence of chaos.", "sweep:mle_R"),
    ("fig14_", "Fig. 14", "Largest Lyapunov exponent against the speed",
     "As Fig. 13 against the trajectory's angular velocity ω.", "sweep:mle_w"),
    ("clearance_map_", "(not in the paper)", "The robot with a clearance joint ({b})",
     "Left: the smallest and largest reaction of the ideal pins E and C over a revolution against ω, from the rigid "
     "motion (dashed: ω*, where it passes through zero). Right: fe with a clearance on the pin, Benettin's largest "
     "exponent per (ω, clearance) point, marker by verdict, size by the time in free flight. Look for: the pins "
     "loaded at the paper's speed; contact loss and any positive exponent only where the load nears zero.", "summary"),
    ("stability_map_", "(not in the paper)", "Stability map ({b})",
     "Largest Floquet exponent of the linear periodic system over radius and speed. Look for: negative everywhere "
     "except in the parametric-resonance tongues.", "sweep:stability"),
]


def figure_entry(stem: str):
    """(label, title, text, kind, backend) of a figure by its file stem; a generic entry for a
    figure this table does not know (every figure gets a caption)."""
    best = None
    for prefix, label, title, text, kind in FIGURES:
        if stem.startswith(prefix) and (best is None or len(prefix) > len(best[0])):
            best = (prefix, label, title, text, kind)
    if best is None:
        return "", stem.replace("_", " "), "Drawn by the report from the data in summary.json.", "summary", None
    prefix, label, title, text, kind = best
    backend = stem[len(prefix):] or None
    if backend and backend.startswith(("mle_", "R", "w")):       # fig13_mle_R, fig14_mle_w: no backend
        backend = None
    return label, title.format(b=backend or "all backends"), text, kind, backend


def data_files(out: Path, kind: str, backend, backends) -> list[str]:
    """The files (relative to ``out``) a figure was drawn from."""
    names = [backend] if backend else list(backends)
    if kind in ("modes", "response", "frames"):
        return [f"{n}_{kind}.nc" for n in names if (out / f"{n}_{kind}.nc").is_file()]
    if kind.startswith("sweep:"):             # the sweep's point folders (JSON records) and the summary
        label = kind.partition(":")[2]
        dirs = sorted(p.relative_to(out).as_posix() + "/" for n in names for p in (out / "sweeps").glob(f"{n}_{label}*")
                      if p.is_dir())
        return dirs + ["summary.json"]
    if kind == "model":
        return []
    return ["summary.json"]


def _ordered(figs) -> list[Path]:
    """All figure paths in the paper's order (unknown ones last, in the report's order)."""
    paths = [Path(p) for ps in figs.values() for p in ps]
    rank = {prefix: i for i, (prefix, *_) in enumerate(FIGURES)}

    def key(p):
        stem = p.stem
        hits = [pre for pre in rank if stem.startswith(pre)]
        return rank[max(hits, key=len)] if hits else len(FIGURES)
    return sorted(paths, key=key)          # stable: backends keep the report's order within a figure


def captions(S, figs, out: Path):
    """[(path, label, title, text, files, what the files are)] in the paper's order."""
    out = Path(out)
    rows = []
    for p in _ordered(figs):
        label, title, text, kind, backend = figure_entry(p.stem)
        files = data_files(out, kind, backend, S["backends"])
        if kind == "frames" and S.get("animation"):
            a = S["animation"]
            text += (f" Here: elastic displacement ×{a['factor']:g}, {a['frames']} frames from t = {a['t_start']:g} s, "
                     f"{a['frame_step']:g} s apart (real time).")
        if kind == "model":
            text += f" Drawn from the model ({S['model']}, hash {S['model_hash']}); no data file."
            files = [f for f in (S.get("exports") or {}).values() if (out / f).is_file()]
            if files:
                text += " The built systems in the engines' own form open in MuJoCo's viewer and Exudyn's renderer."
        rows.append((p, label, title, text, files, "Engine files" if kind == "model" else "Data"))
    return rows


# ---------------------------------------------------------------------------- the top
def _pct(v, ref):
    return f"{100 * (v / ref - 1):+.2f} %"


def conclusion(S) -> list[str]:
    """Three sentences: the structure (frequencies and shapes), the dynamics (the verdicts, or
    the model-based exponents while no per-backend verdict exists), the checks."""
    B = S["backends"]
    names = list(B)
    out = []
    if "fe" in B:
        f = B["fe"]["f1_test_pose_hz"]
        others = [f"{n}'s" + (" f1 differs" if i == 0 else "") + f" by {_pct(B[n]['f1_test_pose_hz'], f)}"
                  for i, n in enumerate(x for x in names if x != "fe")]
        macs = [min(d["diagonal"]) for pair, d in (S.get("mode_mac") or {}).items() if pair.startswith("fe vs ")]
        s = (f"At the test pose fe gives f1 = {f:.3f} Hz (the paper: {S['paper']['f1_computed_hz']} Hz computed, "
             f"{S['paper']['f1_measured_hz']} Hz measured)")
        if others:
            s += "; " + ", ".join(others)
        if macs:
            s += f", with the same first mode shapes (MAC ≥ {min(macs):.3f})"
        out.append(s + ".")
    else:
        out.append("At the test pose f1 is " + ", ".join(f"{B[n]['f1_test_pose_hz']:.3f} Hz on {n}" for n in names) + ".")
    classes = {n: (B[n].get("verdict") or {}).get("class") for n in names if isinstance(B[n].get("verdict"), dict)}
    if classes:
        out.append("Verdict per backend: " + ", ".join(f"{n} {c or 'undecided'}" for n, c in classes.items())
                   + " (the table below gives each one's reasoning).")
    else:
        mm = {n: B[n].get("mle_model") for n in names}
        have = {n: v for n, v in mm.items() if v is not None}
        s = "The model-based exponent (two nearby trajectories) is " + (
            ", ".join(f"{v:.3f} 1/s on {n}" for n, v in have.items()) if have else "not available")
        if have:
            s += ("; nearby trajectories converge on every backend" if all(v < 0 for v in have.values())
                  else "; it is not negative everywhere (see the indicators below)")
        out.append(s + ".")
    checks = S.get("checks", [])
    failed = [c for c in checks if not c["passed"]]
    s = f"{len(checks) - len(failed)} of {len(checks)} checks pass"
    if failed:
        s += "; failing: " + "; ".join(f"{c['name']} on {c['backend']}" for c in failed[:3]) + \
             (f" and {len(failed) - 3} more" if len(failed) > 3 else "")
    if S.get("skipped"):
        s += f"; not run: {', '.join(S['skipped'])}"
    out.append(s + ".")
    return out


VHEAD = ["backend", "verdict", "f1 [Hz]", "Floquet λ1 [1/s]", "Benettin [1/s]", "Rosenstein, combined [1/s]",
         "0-1 K (x, y, rz)", "checks passed", "why"]


def _fmt(v, n=4):
    return "—" if v is None else f"{v:.{n}g}"


def verdict_rows(S):
    rows = []
    for n, B in S["backends"].items():
        V = B.get("verdict") if isinstance(B.get("verdict"), dict) else {}
        ros = (B.get("rosenstein") or {}).get("combined") or {}
        comb = B.get("mle_rosenstein", {}).get("combined")
        ros_cell = _fmt(comb, 3) + ("" if not ros else (" (divergence)" if ros.get("exponential_divergence")
                                                      else " (no divergence)"))
        mine = [c for c in S.get("checks", []) if c["backend"] == n]
        fl = (B.get("floquet") or {}).get("largest_exponent")
        rows.append([n, V.get("class", "—"), f"{B['f1_test_pose_hz']:.4f}", _fmt(fl, 4), _fmt(B.get("mle_model"), 4),
                     ros_cell,
                     ", ".join(_fmt(v, 2) for v in B.get("zero_one_K", {}).values()),
                     f"{sum(c['passed'] for c in mine)} / {len(mine)}",
                     V.get("sentence", "—").replace("`", "")])
    return rows


# ---------------------------------------------------------------------------- the details
HEAD = ["backend", "f1 [Hz]", "modes [Hz]", "RMS x [m]", "RMS y [m]", "RMS rz [rad]", "dominant [Hz]",
        "MLE x", "MLE y", "MLE rz", "MLE comb.", "model MLE", "0-1 K (x, y, rz)", "wall [s]"]


def headline_rows(S):
    rows = []
    for name, B in S["backends"].items():
        r = B.get("response", {})
        rows.append([name, f"{B['f1_test_pose_hz']:.4f}", ", ".join(f"{v:.2f}" for v in B["frequencies_hz"][:4]),
                     *(f"{r['rms'][c]:.3e}" for c in ("x", "y", "rz")), f"{r.get('dominant_hz', float('nan')):.3f}",
                     *(_fmt(B.get("mle_rosenstein", {}).get(c)) for c in ("x", "y", "rz", "combined")),
                     _fmt(B.get("mle_model")), ", ".join(_fmt(v, 2) for v in B.get("zero_one_K", {}).values()),
                     f"{B.get('wall_s', 0):.1f}"])
    return rows


def mac_table(S):
    """The MAC table (one row per pair of backends, one column per mode), or None."""
    mac = S.get("mode_mac") or {}
    if not mac:
        return None
    n = max(len(v["diagonal"]) for v in mac.values())
    return Table(["backends"] + [f"mode {k + 1}" for k in range(n)],
                 [[pair] + [f"{v:.4f}" for v in d["diagonal"]] for pair, d in mac.items()])


def checks_table(S):
    C = S["checks"]
    return Table(["check", "backend", "value", "reference", "tolerance", "result"],
                 [[c["name"], c["backend"], f"{c['value']:.6g}", f"{c['reference']:.6g}",
                   f"{c['tolerance']:g} ({c['kind']})", "pass" if c["passed"] else Strong("FAIL")] for c in C],
                 row_classes=["pass" if c["passed"] else "fail" for c in C])


def notes(S) -> list:
    """What did not run: skipped backends and failed sweep points (each with its reason)."""
    out = [Para(f"Skipped `{k}`: {v}") for k, v in S["skipped"].items()]
    out += [Para(f"Failed sweep point `{n}` {f['sweep']}[{f['index']}] ({json.dumps(f['params'])}): {f['error']}",
                 cls="failed")
            for n, B in S["backends"].items() for f in B.get("sweeps", {}).get("failed_points", [])]
    return out


def details(S) -> list[Section]:
    """The folded part: the indicators in full (:func:`.verdict.sections`), headline numbers, MAC,
    checks, provenance."""
    from .verdict import sections
    p, m = S["paper"], S["paper"]["mle_rosenstein"]
    paper = (f"Paper: f1 = {p['f1_computed_hz']} Hz computed, {p['f1_measured_hz']} Hz measured; "
             f"Rosenstein MLE x {m['x']}, y {m['y']}, rz {m['rz']}, combined {m['combined']}.")
    n_fail = sum(not c["passed"] for c in S["checks"])
    out = [Section("What the indicators say", [Para(paper), Para(S["verdict"], id="verdict"), *sections(S)],
                   summary="What the indicators say: every indicator, Floquet exponents"),
           Section("Headline numbers", [Table(HEAD, headline_rows(S))])]
    mac = mac_table(S)
    if mac is not None:
        out.append(Section("Mode shapes: MAC between backends", [
            Para("Modal assurance criterion of mode k with mode k at the common stations (1 = the same shape)."), mac]))
    out.append(Section("Checks", [checks_table(S)], summary=f"Checks ({len(S['checks']) - n_fail} of "
                                                             f"{len(S['checks'])} pass)", open=n_fail > 0))
    prov = [f"versions: `{json.dumps(S['provenance']['versions'])}`",
            "wall time per part [s]: " + ", ".join(f"{k} {v:.1f}" for k, v in S["wall_s_parts"].items())]
    prov += [f"`{n}` settings: `{json.dumps(v)}`" for n, v in S["provenance"]["settings"].items()]
    out.append(Section("Provenance", [Items(prov)]))
    return out


# ---------------------------------------------------------------------------- markdown
def markdown(S, figs, out) -> str:
    """report.md: title, conclusion, verdict table, what did not run, captioned figures, details."""
    L = [f"# flexchaos report: {S['model']}", "",
         f"Model hash `{S['model_hash']}`, preset `{S['preset']}`, {S['wall_s']:.0f} s wall time.", "",
         "## Conclusion", "", " ".join(conclusion(S)), "", "## Verdict per backend", ""]
    L += Table(VHEAD, verdict_rows(S)).markdown()
    L += blocks_markdown(notes(S))
    L += ["", "## Figures, in the paper's order", ""]
    for p, label, title, text, files, what in captions(S, figs, out):
        L += [f"![{p.stem}](figures/{p.name})", "",
              f"*{(label + ' — ') if label else ''}{title}.* {text}"
              + (f" {what}: " + ", ".join(f"[{f}]({f})" for f in files) + "." if files else ""), ""]
    L += ["## Details", ""]
    for k, sec in enumerate(details(S)):
        L += ([""] if k else []) + sec.markdown()
    return "\n".join(L) + "\n"


# ---------------------------------------------------------------------------- html
STYLE = """body{font-family:sans-serif;max-width:1250px;margin:2em auto;padding:0 1em;line-height:1.4}
table{border-collapse:collapse;font-size:13px}td,th{border:1px solid #ccc;padding:3px 6px;vertical-align:top}
tr.fail td{background:#fdd}tr.pass td:last-child{color:#060}img{max-width:100%}
figure{margin:1.5em 0}figcaption{font-size:14px;color:#333;max-width:1100px}
#conclusion{font-size:17px;background:#f4f7fb;border-left:4px solid #1f77b4;padding:.6em 1em}
details{margin:.6em 0}summary{cursor:pointer;font-weight:bold;font-size:17px}"""


def _img(p: Path) -> str:
    data = base64.b64encode(p.read_bytes()).decode()
    mime = "image/gif" if p.suffix == ".gif" else "image/png"
    return f'<img alt="{html.escape(p.stem)}" src="data:{mime};base64,{data}">'


def details_block(summary: str, body: str, open_: bool = False) -> str:
    return f"<details{' open' if open_ else ''}><summary>{html.escape(summary)}</summary>{body}</details>"


def html_page(S, figs, out) -> str:
    """index.html, self-contained (figures embedded; data files linked relative to the page)."""
    figures = []
    for p, label, title, text, files, what in captions(S, figs, out):
        link = (f" {what}: " + ", ".join(f'<a href="{html.escape(f)}">{html.escape(f)}</a>' for f in files) + "."
                if files else "")
        figures.append(f"<figure>{_img(p)}<figcaption><b>{html.escape((label + ' — ') if label else '')}"
                       f"{html.escape(title)}.</b> {html.escape(text)}{link}</figcaption></figure>")
    return f"""<!DOCTYPE html>
<html lang="en"><head><meta charset="utf-8"><title>flexchaos report: {html.escape(S['model'])}</title>
<style>{STYLE}</style></head>
<body><h1>flexchaos report: {html.escape(S['model'])}</h1>
<p>Model hash <code>{S['model_hash']}</code>, preset <code>{S['preset']}</code>, {S['wall_s']:.0f} s.</p>
<h2>Conclusion</h2><p id="conclusion">{html.escape(' '.join(conclusion(S)))}</p>
<h2>Verdict per backend</h2>{Table(VHEAD, verdict_rows(S), id='verdicts').html()}{blocks_html(notes(S))}
<h2>Figures, in the paper's order</h2>{''.join(figures)}
<h2>Details</h2>{''.join(sec.html() for sec in details(S))}
</body></html>
"""


def strip_images(text: str) -> str:
    """The page without its embedded images (for tests and text searches)."""
    return re.sub(r"data:image/(png|gif);base64,[A-Za-z0-9+/=]+", "", text)
