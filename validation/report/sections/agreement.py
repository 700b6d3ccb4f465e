"""The cross-backend agreement table: every quantity the backends share (frequencies and damping
ratios at the test pose, RMS, peak and dominant spectral line of the output point's response per
channel, the largest exponent) for every pair of backends, each with its tolerance from the one
tolerance table. Where a response measure disagrees with fe and the output point left fe's linear
regime, the measured reason stands beside the number (the output point's peak deflection against
the linear regime of the generated family's conformance, ``family.LINEAR_LIMIT``)."""

from __future__ import annotations

import numpy as np

from ...studies.family import LINEAR_LIMIT     # fe's linear regime: peak elastic deflection / output member
from ...tolerances import TOLERANCES, Tolerance
from ..document import Para, Strong, Table
from ..section import ReportSection

N_MODES = 3
CHANNELS = ("x", "y", "rz")


def pair_tolerance(kind: str, a: str, b: str) -> Tolerance | None:
    """The tolerance of quantity ``kind`` between backends ``a`` (the reference) and ``b``: the table's
    "<kind>_vs_fe.<b>" when ``a`` is fe, else the sum of both backends' (None: no entry)."""
    def own(n):
        return TOLERANCES.get(f"{kind}_vs_fe.{n}")
    if a == "fe":
        return own(b)
    ta, tb = own(a), own(b)
    if ta is None or tb is None or ta.rel is None or tb.rel is None:
        return None
    return Tolerance(rel=ta.rel + tb.rel, reason=f"neither is fe: the sum of each one's tolerance against fe "
                                                 f"({ta.rel:g} + {tb.rel:g})")


def _dominant(ds, channel):
    from ....analysis import amplitude_spectrum
    t = ds.time.values
    sp = amplitude_spectrum(ds[channel].values, float(t[1] - t[0]))
    pk = sp.peaks(1)
    return float(pk[0][0]) if len(pk) else None


def quantities(ctx) -> dict:
    """{backend: {(kind, what): value}} of what each backend computed."""
    out = {}
    for name in ctx.S["backends"]:
        q = {}
        md = ctx.modes.get(name)
        if md is not None:
            for k in range(min(N_MODES, md.sizes.get("mode", 0))):
                q[("f1", f"f{k + 1} [Hz]")] = float(md.frequency_hz.values[k])
                if "damping_ratio" in md:
                    q[("damping_ratio", f"ζ{k + 1}")] = float(md.damping_ratio.values[k])
        ds = ctx.responses.get(name)
        if ds is not None:
            for c in CHANNELS:
                v = ds[c].values
                q[("rms", f"RMS {c}")] = float(np.sqrt(np.mean(v ** 2)))
                q[("peak", f"peak {c} (abs)")] = float(np.max(np.abs(v)))
                dom = _dominant(ds, c)
                if dom is not None:
                    q[("dominant_frequency", f"dominant line {c} [Hz]")] = dom
        B = ctx.S["backends"][name]
        fl = (B.get("floquet") or {}).get("largest_exponent")
        if fl is not None:
            q[("floquet", "largest Floquet exponent [1/s]")] = float(fl)
        if B.get("mle_model") is not None:
            q[("benettin", "Benettin exponent [1/s]")] = float(B["mle_model"])
        out[name] = q
    return out


def _tol(kind, a, b, clearance):
    if kind == "benettin" and clearance:     # chaotic contact: the exponents of the backends' own systems
        return TOLERANCES["clearance_mle_across_backends"]
    return pair_tolerance(kind, a, b)


def _linear_notes(ctx) -> dict:
    """{backend: note} where the output point leaves fe's linear regime (measured on that backend's run)."""
    notes = {}
    for name, ds in ctx.responses.items():
        sim = ctx.sims.get(name)
        if sim is None:
            continue
        L = ctx.model.member(sim.tool_member).length
        peak = float(np.max(np.hypot(ds.x.values, ds.y.values)))
        if peak > LINEAR_LIMIT * L:
            notes[name] = (f"the output point deflects by up to {100 * peak / L:.2g} % of its member ({name}'s run), "
                           f"beyond the {100 * LINEAR_LIMIT:g} % where fe's model, linear in the deformation, holds")
    return notes


class Agreement(ReportSection):
    name = "agreement"
    details_title = "Cross-backend agreement"

    def applies(self, ctx):
        return len(ctx.sims) >= 2

    def compute(self, ctx):
        q = quantities(ctx)
        names = list(q)
        lin = _linear_notes(ctx)
        rows = []
        for i, a in enumerate(names):
            for b in names[i + 1:]:
                for key in q[a]:
                    if key not in q[b]:
                        continue
                    kind, what = key
                    ref, val = q[a][key], q[b][key]
                    tol = _tol(kind, a, b, ctx.clearance)
                    # both zero (an undamped model's damping ratios) agree; against a zero reference
                    # a relative difference is undefined
                    diff = (val / ref - 1.0) if ref != 0 else (0.0 if val == 0 else float("inf"))
                    if tol is None:
                        ok = None
                    elif tol.rel is not None:
                        ok = bool(abs(diff) <= tol.rel)
                    else:
                        ok = bool(abs(val - ref) <= tol.abs)
                    note = ""
                    if ok is False and "fe" in (a, b) and kind in ("rms", "peak", "dominant_frequency"):
                        other = b if a == "fe" else a        # a measured reason beside a disagreement
                        note = lin.get(other) or lin.get("fe") or ""
                    rows.append({"quantity": what, "kind": kind, "backends": f"{b} vs {a}", "reference_backend": a,
                                 "backend": b, "value": val, "reference": ref,
                                 "difference_rel": diff if np.isfinite(diff) else None,
                                 "tolerance": None if tol is None else tol.value,
                                 "tolerance_kind": None if tol is None else ("rel" if tol.rel is not None else "abs"),
                                 "passed": ok, "reason": "" if tol is None else tol.reason, "note": note})
        checked = [r for r in rows if r["passed"] is not None]
        ctx.S["agreement"] = {"rows": rows, "n_checked": len(checked), "n_passed": sum(r["passed"] for r in checked),
                              "backends": names}

    def blocks(self, S):
        A = S.get("agreement")
        if not A:
            return []
        body, classes = [], []
        for r in A["rows"]:
            d = "—" if r["difference_rel"] is None else f"{100 * r['difference_rel']:+.2f} %"
            tol = "none in the table" if r["tolerance"] is None else f"{r['tolerance']:g} ({r['tolerance_kind']})"
            res = "shown" if r["passed"] is None else ("pass" if r["passed"] else Strong("FAIL"))
            body.append([r["quantity"], r["backends"], f"{r['value']:.6g}", f"{r['reference']:.6g}", d, tol, res,
                         "; ".join(x for x in (r["reason"], r["note"]) if x)])
            classes.append(None if r["passed"] is None else ("pass" if r["passed"] else "fail"))
        return [Para(f"Every quantity every pair of backends computed ({', '.join(A['backends'])}), the second named "
                     "against the first; tolerances from the one tolerance table. "
                     f"{A['n_passed']} of {A['n_checked']} rows with a tolerance are within it."),
                Table(["quantity", "backends", "value", "reference", "difference", "tolerance", "result", "why"], body,
                      row_classes=classes)]


SECTION = Agreement()
