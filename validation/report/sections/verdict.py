"""One verdict per backend that claims only what is shown (regular, chaotic, unstable or
undecided, with its reasons), the short overall text, and the verdict table; and the checks of
the model's references that need the whole run (RMS, the largest exponent)."""

from __future__ import annotations

import math

from ..document import Heading, Para, Table
from ..references import reference_checks
from ..section import ReportSection

KEYS = ("x", "y", "rz", "combined")
#: |largest Floquet exponent| x period below which the multipliers are on the unit circle (an
#: undamped model: the monodromy's rounding, measured 7e-13 on the undamped bench slider-crank)
MARGINAL = 1e-6


# ---------------------------------------------------------------------------- verdicts
def _largest(B):
    fl = B.get("floquet", {}).get("largest_exponent")
    return fl if fl is not None else B.get("mle_model")


def _zero_one_verdicts(B) -> tuple[dict, str]:
    """The 0-1 test's verdict per channel and how the series was sampled: the once-per-period
    run where the report made one, else the main run."""
    z = B.get("zero_one", {})
    src = z.get("once_per_period")
    if not isinstance(src, dict) or "error" in src:
        src = z.get("main_run") or {}
    verdicts = {c: v.get("verdict") for c, v in src.items() if isinstance(v, dict)}
    how = next((v.get("sampling", "") for v in src.values() if isinstance(v, dict)), "")
    return verdicts, how


def backend_verdict(name, B, paper: bool = True) -> dict:
    """{"class": regular | chaotic | unstable | undecided, "reasons": [...], "sentence"}. ``paper``:
    the model reproduces the publication (its equation numbers in the sentence)."""
    fl = B.get("floquet", {}).get("largest_exponent")
    ben = B.get("mle_model")
    K = [v for v in B.get("zero_one_K", {}).values() if v is not None]
    div = [k for k, r in B.get("rosenstein", {}).items() if r.get("exponential_divergence")]
    est = B.get("estimable", {})
    reasons = []
    if fl is not None:
        reasons.append(f"largest Floquet exponent {fl:.4g} 1/s")
    if ben is not None:
        reasons.append(f"Benettin {ben:.4g} 1/s")
    if K:
        reasons.append(f"0-1 K {min(K):.2f}-{max(K):.2f}")
    zv, zhow = _zero_one_verdicts(B)
    if zv:
        groups = {}
        for c, v in zv.items():
            groups.setdefault(v, []).append(c)
        reasons.append(f"0-1 test ({zhow}): " + "; ".join(f"{v} in {', '.join(cs)}" for v, cs in groups.items()))
    zero_one_regular = bool(zv) and all(str(v).startswith("regular") for v in zv.values())
    not_est = [k for k, v in est.items() if not v]
    if not_est:
        reasons.append(f"post-transient Rosenstein not estimable for {', '.join(not_est)}")
    if div:
        reasons.append(f"exponential divergence in {', '.join(div)}")
    lam = fl if fl is not None else ben
    if lam is None:
        return {"class": "undecided", "reasons": reasons + ["no model-based exponent: a gap, not a vote"],
                "sentence": f"`{name}`: undecided — no model-based exponent could be computed, and the series "
                            "indicators alone cannot separate chaos from a slowly decaying transient."}
    if fl is not None and ben is not None and (fl < 0) != (ben < 0):
        return {"class": "undecided", "reasons": reasons + ["Floquet and Benettin disagree in sign"],
                "sentence": f"`{name}`: undecided — the Floquet exponent ({fl:.3g} 1/s) and Benettin's ({ben:.3g} "
                            "1/s) disagree in sign."}
    period = (B.get("floquet") or {}).get("period")
    if fl is not None and period and abs(fl) * period <= MARGINAL:
        return {"class": "marginal", "reasons": reasons + [f"|λ1| T = {abs(fl) * period:.2g}: on the unit circle"],
                "sentence": f"`{name}`: marginal — the Floquet multipliers lie on the unit circle (largest exponent "
                            f"{fl:.3g} 1/s, |λ1| T = {abs(fl) * period:.2g} per period): an undamped linear periodic "
                            "system neither converges nor diverges; neither regular nor chaotic."}
    if name == "fe" and fl is not None:
        cls = "regular" if fl < 0 else "unstable"
        eq = "Eq. (23) is linear in U" if paper else "fe's model is linear in the elastic coordinates"
        s = (f"`fe`: {cls} — {eq} with T-periodic coefficients, so it cannot be chaotic: every "
             f"trajectory's Lyapunov exponents are its Floquet exponents, the largest {fl:.4g} 1/s "
             f"(multipliers of size {math.exp(fl * B['floquet']['period']):.4g} per period)"
             + (", and all trajectories converge to the one periodic response" if fl < 0 else
                ": a parametric instability, the response grows without bound") + ".")
        return {"class": cls, "reasons": reasons, "sentence": s}
    if lam < 0:
        src = "its Floquet exponent around the periodic orbit" if fl is not None else "Benettin's exponent"
        s = (f"`{name}`: regular — nearby trajectories converge at {lam:.4g} 1/s ({src}), so the response settles "
             "on a stable periodic orbit" + (f"; the 0-1 test agrees (K ≤ {max(K):.2f})" if K and max(K) < 0.5 else
                                            "; the 0-1 test agrees (" + ", ".join(sorted(set(zv.values()))) + ")"
                                            if zero_one_regular else "") + ".")
        return {"class": "regular", "reasons": reasons, "sentence": s}
    if K and min(K) > 0.5 and div:
        return {"class": "chaotic", "reasons": reasons,
                "sentence": f"`{name}`: chaotic — the largest exponent is positive ({lam:.4g} 1/s), the 0-1 test "
                            f"gives K ≥ {min(K):.2f} and the divergence curves rise exponentially."}
    return {"class": "undecided", "reasons": reasons + ["positive exponent without the other signs of chaos"],
            "sentence": f"`{name}`: undecided — the largest exponent is positive ({lam:.4g} 1/s): the orbit is "
                        "unstable, but the 0-1 test and the divergence curves do not show chaos."}


def verdicts(S) -> str:
    """B["verdict"] for every backend and the short overall text (S["verdict"])."""
    names = list(S["backends"])
    paper = "paper" in S
    for n in names:
        S["backends"][n]["verdict"] = backend_verdict(n, S["backends"][n], paper=paper)
    P = S.get("paper", {}).get("mle_rosenstein", {})
    parts = [f"The paper reports positive Rosenstein exponents (x {P.get('x')}, y {P.get('y')}, rz {P.get('rz')}, "
             f"combined {P.get('combined')} 1/s) and reads them as chaos."] if P else []
    parts += [S["backends"][n]["verdict"]["sentence"] for n in names]
    have = [n for n in names if _largest(S["backends"][n]) is not None]
    gaps = [n for n in names if n not in have]
    if have and all(_largest(S["backends"][n]) < 0 for n in have):
        parts.append("Every backend with a model-based exponent (" + ", ".join(have) + ") finds nearby trajectories "
                     "converging" + (f"; {', '.join(gaps)} gave none (a gap)" if gaps else "") + ".")
    elif gaps:
        parts.append(f"{', '.join(gaps)} gave no model-based exponent (a gap, not a vote).")
    ps = {n: [(k, r) for k, r in S["backends"][n].get("rosenstein_paper_style", {}).items()
              if r.get("mle") is not None and r["mle"] > 0] for n in names}
    ps = {n: v for n, v in ps.items() if v}
    if ps:
        rise = max(r["verdict_rise"] for v in ps.values() for _, r in v if r.get("verdict_rise") is not None)
        flagged = [f"{n} {k}" for n, v in ps.items() for k, r in v if r.get("exponential_divergence")]
        parts.append("Positive numbers like the paper's come back from Rosenstein on the whole record with the start "
                     f"transient kept ({', '.join(ps)}); where the divergence test judges them, their curves rise "
                     f"by at most {rise:.2g} e-folds"
                     + (", less than the one e-fold an exponential divergence needs: they follow the decay of the "
                        "transient, not a divergence." if not flagged else
                        f"; {', '.join(flagged)} pass the divergence test and need a closer look."))
    if S.get("clearance_map"):
        parts.append("With a clearance joint (fe, validation/robot_clearance.py): " + S["clearance_map"]["conclusion"])
    return " ".join(parts)


# ---------------------------------------------------------------------------- tables and figures
VHEAD = ["backend", "class", "Floquet λ1 [1/s]", "Benettin [1/s]", "Rosenstein after transient (x, y, rz, comb.)",
         "Rosenstein paper style (rise [e-folds])", "0-1 K (x, y, rz)", "surrogates (x)", "reasoning"]


def _ros_cell(B):
    out = []
    for k in KEYS:
        v = B.get("mle_rosenstein", {}).get(k)
        d = B.get("estimable_detail", {}).get(k, {})
        r = B.get("rosenstein", {}).get(k, {})
        if d and not d.get("estimable", True):
            out.append(f"{k}: {d.get('why', 'not estimable')}")
        else:
            out.append(f"{k}: {'—' if v is None else f'{v:.3g}'}"
                       + (" (divergence)" if r.get("exponential_divergence") else " (no divergence)"))
    return "; ".join(out)


def _ps_cell(B):
    R = B.get("rosenstein_paper_style", {})
    return "; ".join(f"{k}: {R[k]['mle']:.3g} ({R[k]['divergence_rise']:.2g})" if R[k]["mle"] is not None else f"{k}: —"
                     for k in KEYS if k in R)


def verdict_rows(S):
    rows = []
    for n, B in S["backends"].items():
        V = B.get("verdict", {})
        fl = B.get("floquet", {}).get("largest_exponent")
        sur = B.get("surrogate_x", {})
        rows.append([n, V.get("class", "—"), "—" if fl is None else f"{fl:.4g}",
                     "—" if B.get("mle_model") is None else f"{B['mle_model']:.4g}", _ros_cell(B),
                     *([_ps_cell(B)] if "paper" in S else []),
                     ", ".join("—" if v is None else f"{v:.2f}" for v in B.get("zero_one_K", {}).values()),
                     (f"p = {sur['p_value']:.2f}, {'rejected' if sur['rejected'] else 'not rejected'}" if sur else "—"),
                     V.get("sentence", "")])
    return rows


class Verdict(ReportSection):
    name = "verdict"

    def compute(self, ctx):
        S = ctx.S
        for name in S["backends"]:
            S["checks"] += reference_checks(ctx.model, name, backend_summary=S["backends"][name],
                                            kinds=("rms", "largest_exponent"))
        if not ctx.plan.has_motion:
            why = ("the model defines no trajectory: there is no motion to run, so no response and no exponent to "
                   "judge; the report compares the frequencies and mode shapes only")
            for B in S["backends"].values():
                B["verdict"] = {"class": "no motion", "reasons": [why], "sentence": why[0].upper() + why[1:] + "."}
            S["verdict"] = why[0].upper() + why[1:] + "."
            return
        S["verdict"] = verdicts(S)

    def table(self, S) -> list:
        """The verdict table with every indicator (the first block of "What the indicators say")."""
        return [Heading("Verdict per backend"),
                Para("Floquet: the largest exponent of the period map (fe exact, others by finite differences around "
                     "the orbit). Rosenstein paper style: the whole record, transient kept, with the fitted line's "
                     "rise." if "paper" in S else "Floquet: the largest exponent of the period map (fe exact, others "
                     "by finite differences around the orbit), where the motion is periodic and the model smooth."),
                Table(VHEAD if "paper" in S else [h for h in VHEAD if "paper style" not in h], verdict_rows(S))]


SECTION = Verdict()
