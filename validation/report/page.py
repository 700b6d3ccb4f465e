"""The report's pages (``index.html`` and ``report.md``): what a reader sees first.

Top: the conclusion in three sentences, the per-backend verdict table, then the figures in the
paper's order, each with a caption that says what it shows, what to look for, and the data
file(s) it was drawn from. Below, folded (``<details>``): the indicators in full, the headline
numbers, the mode-shape MAC table, the checks and the provenance.

This module renders what the report computed (the summary ``S``) and computes nothing: the
verdict comes from the verdict section (``S["verdict"]``; a backend's own in
``S["backends"][name]["verdict"]`` with its ``class`` and ``sentence``), every other block and
caption from its section (:mod:`.sections`). Every table, paragraph and folded section is one of
:mod:`.document`'s models, rendered twice, as Markdown (report.md) and as HTML (index.html)."""

from __future__ import annotations

import base64
import html
import json
import re
from pathlib import Path

from .document import Items, Para, Section, Strong, Table, blocks_html, blocks_markdown


# ---------------------------------------------------------------------------- figures and captions
def _captions():
    from .sections import SECTIONS  # noqa: F811
    return sorted((c for s in SECTIONS for c in s.captions), key=lambda c: c.rank)


def figure_entry(stem: str, paper: bool = True):
    """(label, title, text, kind, backend) of a figure by its file stem (the sections' captions; the
    longest prefix wins); a generic entry for a figure no section knows (every figure gets a
    caption). ``paper``: the model reproduces the publication (its figure labels and wording)."""
    best = None
    for c in _captions():
        if stem.startswith(c.prefix) and (best is None or len(c.prefix) > len(best.prefix)):
            best = c
    if best is None:
        return "", stem.replace("_", " "), "Drawn by the report from the data in summary.json.", "summary", None
    backend = stem[len(best.prefix):] or None
    if backend and backend.startswith(("mle_", "R", "w")):       # fig13_mle_R, fig14_mle_w: no backend
        backend = None
    title = best.title if paper or best.generic_title is None else best.generic_title
    text = best.text if paper or best.generic_text is None else best.generic_text
    label = best.paper_label if paper else ""
    return label, title.format(b=backend or "all backends"), text, best.kind, backend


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
    """All figure paths by their captions' ranks (the paper's order; unknown ones last, in the report's order)."""
    paths = [Path(p) for ps in figs.values() for p in ps]
    caps = _captions()

    def key(p):
        hits = [c for c in caps if p.stem.startswith(c.prefix)]
        return max(hits, key=lambda c: len(c.prefix)).rank if hits else 10 ** 6
    return sorted(paths, key=key)          # stable: backends keep the report's order within a figure


def captions(S, figs, out: Path):
    """[(path, label, title, text, files, what the files are)] in the paper's order."""
    out = Path(out)
    rows = []
    for p in _ordered(figs):
        label, title, text, kind, backend = figure_entry(p.stem, paper="paper" in S)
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
        s = f"At the test pose fe gives f1 = {f:.3f} Hz"
        if S.get("paper", {}).get("f1_computed_hz"):
            s += (f" (the paper: {S['paper']['f1_computed_hz']} Hz computed, "
                  f"{S['paper']['f1_measured_hz']} Hz measured)")
        if others:
            s += "; " + ", ".join(others)
        if macs:
            s += f", with the same first mode shapes (MAC ≥ {min(macs):.3f})"
        out.append(s + ".")
    else:
        out.append("At the test pose f1 is " + ", ".join(f"{B[n]['f1_test_pose_hz']:.3f} Hz on {n}" for n in names) + ".")
    classes = {n: (B[n].get("verdict") or {}).get("class") for n in names if isinstance(B[n].get("verdict"), dict)}
    if classes and all(c == "no motion" for c in classes.values()):
        out.append("The model defines no trajectory, so the report compares frequencies and mode shapes only.")
    elif classes:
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
    if not S.get("references", True):
        s += " (the model declares no references: these are the cross-backend checks only)"
    A = S.get("agreement")
    if A:
        s += f"; {A['n_passed']} of {A['n_checked']} cross-backend comparisons within their tolerance"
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
        f1 = B.get("f1_test_pose_hz")
        rows.append([n, V.get("class", "—"), "—" if f1 is None else f"{f1:.4f}", _fmt(fl, 4), _fmt(B.get("mle_model"), 4),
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
        rms = r.get("rms") or {}
        rows.append([name, f"{B['f1_test_pose_hz']:.4f}", ", ".join(f"{v:.2f}" for v in B["frequencies_hz"][:4]),
                     *(f"{rms[c]:.3e}" if c in rms else "—" for c in ("x", "y", "rz")),
                     f"{r.get('dominant_hz', float('nan')):.3f}",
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
    if (S.get("animation") or {}).get("not_drawn"):
        out.append(Para(f"The animation is not drawn: {S['animation']['not_drawn']}."))
    out += [Para(f"Failed sweep point `{n}` {f['sweep']}[{f['index']}] ({json.dumps(f['params'])}): {f['error']}",
                 cls="failed")
            for n, B in S["backends"].items() for f in B.get("sweeps", {}).get("failed_points", [])]
    return out


def details(S) -> list[Section]:
    """The folded part: the indicators in full (the verdict table, then the sections' blocks),
    headline numbers, MAC, the sections that fold on their own (agreement, clearance), checks,
    provenance."""
    from .sections import SECTIONS, by_name
    inner, own = [], []
    for sec in SECTIONS:
        b = sec.blocks(S)
        if b and sec.details_title:
            own.append(Section(sec.details_title, b))
        elif b:
            inner += b
    head = []
    if "paper" in S:
        p, m = S["paper"], S["paper"]["mle_rosenstein"]
        head.append(Para(f"Paper: f1 = {p['f1_computed_hz']} Hz computed, {p['f1_measured_hz']} Hz measured; "
                         f"Rosenstein MLE x {m['x']}, y {m['y']}, rz {m['rz']}, combined {m['combined']}."))
    n_fail = sum(not c["passed"] for c in S["checks"])
    out = [Section("What the indicators say", [*head, Para(S["verdict"], id="verdict"), *by_name("verdict").table(S),
                                               *inner],
                   summary="What the indicators say: every indicator, Floquet exponents"),
           Section("Headline numbers", [Table(HEAD, headline_rows(S))])]
    mac = mac_table(S)
    if mac is not None:
        out.append(Section("Mode shapes: MAC between backends", [
            Para("Modal assurance criterion of mode k with mode k at the common stations (1 = the same shape)."), mac]))
    out += own
    out.append(Section("Checks", [*references_blocks(S), checks_table(S)],
                       summary=f"Checks ({len(S['checks']) - n_fail} of {len(S['checks'])} pass)", open=n_fail > 0))
    prov = [f"versions: `{json.dumps(S['provenance']['versions'])}`",
            "wall time per part [s]: " + ", ".join(f"{k} {v:.1f}" for k, v in S["wall_s_parts"].items())]
    prov += [f"`{n}` settings: `{json.dumps(v)}`" for n, v in S["provenance"]["settings"].items()]
    out.append(Section("Provenance", [Items(prov)]))
    return out


def references_blocks(S) -> list:
    """What the model is checked against, or that it declares nothing (a model without references)."""
    refs = S.get("references")
    if refs is None:
        return []
    if not refs:
        return [Para("The model declares no references (measured or published numbers): the checks are the "
                     "cross-backend ones only.")]
    return [Para("The model's references (each a check per backend below, with its tolerance):"),
            Table(["quantity", "value", "label", "source"],
                  [[r["quantity"], f"{r['value']:g}", r["label"], r["source"]] for r in refs])]


# ---------------------------------------------------------------------------- markdown
def markdown(S, figs, out) -> str:
    """report.md: title, conclusion, verdict table, what did not run, captioned figures, details."""
    L = [f"# flexchaos report: {S['model']}", "",
         f"Model hash `{S['model_hash']}`, preset `{S['preset']}`, {S['wall_s']:.0f} s wall time.", "",
         "## Conclusion", "", " ".join(conclusion(S)), "", "## Verdict per backend", ""]
    L += Table(VHEAD, verdict_rows(S)).markdown()
    L += blocks_markdown(notes(S))
    L += ["", "## " + figures_heading(S), ""]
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


def figures_heading(S) -> str:
    return "Figures, in the paper's order" if "paper" in S else "Figures"


def _img(p: Path) -> str:
    data = base64.b64encode(p.read_bytes()).decode()
    mime = "image/gif" if p.suffix == ".gif" else "image/png"
    return f'<img alt="{html.escape(p.stem)}" src="data:{mime};base64,{data}">'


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
<h2>{html.escape(figures_heading(S))}</h2>{''.join(figures)}
<h2>Details</h2>{''.join(sec.html() for sec in details(S))}
</body></html>
"""


def strip_images(text: str) -> str:
    """The page without its embedded images (for tests and text searches)."""
    return re.sub(r"data:image/(png|gif);base64,[A-Za-z0-9+/=]+", "", text)
