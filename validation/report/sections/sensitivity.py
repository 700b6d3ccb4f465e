"""Rosenstein's slope with one setting varied at a time (embedding dimension, delay, fit window,
record length, transient cut, sampling step), for a model that reproduces a publication: how much
the published numbers depend on choices the publication does not print."""

from __future__ import annotations

from ....errors import FlexchaosError
from ..document import Heading, Para, Table
from ..section import ReportSection
from .exponents import _f, estimable

SENSITIVITY = {
    "embedding dimension": [("dim", d) for d in (2, 3, 5, 8)],
    "delay [samples]": [("delay", d) for d in (1, 5, 20, 50)],
    "fit window [s]": [("fit_range", r) for r in ((0.0, 0.5), (0.2, 1.0), (0.5, 2.0), (1.0, 4.0))],
    "record length [s]": [("length", L) for L in (10.0, 20.0, None)],
    "transient cut [s]": [("cut", c) for c in (0.0, 2.0, 5.0, 10.0, 20.0)],
    "sampling step [s]": [("step", k) for k in (1, 2, 5)],
}


def rosenstein_sensitivity(ds, *, channel: str = "x", t_transient: float = 10.0, quick: bool = False,
                           cache: dict | None = None) -> list[dict]:
    """Rosenstein's slope on one channel with one setting varied at a time from the automatic
    choice after ``t_transient``: embedding dimension, delay, fit window, record length (after
    the cut), transient cut, sampling step. Each row: the setting, the slope, the fitted rise
    [e-folds], the divergence verdict and whether the estimate is estimable at all. Settings the
    estimator refuses (too short a record for them) are rows with the reason. The rows that
    embed the same series the same way (the fit windows, the automatic choice repeated) share
    one divergence curve (``lyapunov_rosenstein``'s ``cache``; pass one to share it with other
    estimates on the same record)."""
    from ....analysis import lyapunov_rosenstein
    t = ds.time.values
    dt = float(t[1] - t[0])
    cache = {} if cache is None else cache
    rows = []
    for group, items in SENSITIVITY.items():
        for key, val in (items[:2] if quick else items):
            cut, length, step, kw = t_transient, None, 1, {}
            if key == "cut":
                cut = val
            elif key == "length":
                length = val
            elif key == "step":
                step = val
            else:
                kw[key] = val
            x = ds[channel].values[t >= cut - 1e-9]
            if length is not None:
                x = x[: int(round(length / dt)) + 1]
            x = x[::step]
            row = {"parameter": group, "value": list(val) if isinstance(val, tuple) else
                   ("whole" if val is None else (dt * val if key == "step" else val)), "channel": channel}
            try:
                r = lyapunov_rosenstein(x, dt * step, cache=cache, **kw)
            except FlexchaosError as exc:   # the estimator's refusal (e.g. too few points) is a row, not a crash
                row.update(mle=None, rise=None, exponential_divergence=None, estimable=None, error=str(exc))
                rows.append(row)
                continue
            e = estimable(r, x)
            row.update(mle=_f(r.mle), rise=_f(r.verdict_rise), exponential_divergence=bool(r.exponential_divergence),
                       estimable=e["estimable"], why=e.get("why"), dim=r.embedding_dimension, delay=r.delay)
            rows.append(row)
    return rows


class Sensitivity(ReportSection):
    name = "sensitivity"

    def applies(self, ctx):
        return ctx.publication is not None and ctx.plan.has_motion

    def compute(self, ctx):
        for name, ds in ctx.responses.items():
            with ctx.timer(f"{name}: Rosenstein sensitivity"):
                ctx.S["backends"][name]["rosenstein_sensitivity"] = rosenstein_sensitivity(
                    ds, t_transient=ctx.plan.t_transient, quick=ctx.plan.sensitivity_short,
                    cache=ctx.ros_cache.pop(name, None))

    def blocks(self, S):
        L = []
        for n, B in S["backends"].items():
            rows = B.get("rosenstein_sensitivity")
            if not rows:
                continue
            if not L:
                L = [Heading("Rosenstein's slope: how it moves with the settings"),
                     Para("One setting varied at a time from the automatic choice after the transient (channel x). A "
                          "slope means something only where the fitted line rises by at least one e-fold.")]
            body = []
            for r in rows:
                if r.get("error"):
                    body.append([r["parameter"], str(r["value"]), "—", "—", "—", r["error"][:80]])
                    continue
                body.append([r["parameter"], str(r["value"]), f"{r['mle']:.3g}", f"{r['rise']:.2g}",
                             "yes" if r["exponential_divergence"] else "no",
                             "yes" if r["estimable"] else r.get("why") or "no"])
            L += [Para(f"`{n}`"), Table(["parameter", "value", "slope [1/s]", "rise [e-folds]", "divergence",
                                         "estimable"], body)]
            mles = [r["mle"] for r in rows if r.get("mle") is not None]
            rises = [r["rise"] for r in rows if r.get("rise") is not None]
            if mles:
                L.append(Para(f"Slopes from {min(mles):.3g} to {max(mles):.3g} 1/s "
                              f"({sum(m > 0 for m in mles)} positive of {len(mles)}); largest rise {max(rises):.2g} "
                              "e-folds."))
        return L


SECTION = Sensitivity()
