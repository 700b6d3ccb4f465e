"""Floquet exponents per backend where the motion is periodic and the model smooth: fe from the
exact monodromy of its Newmark scheme, the others by finite differences around the periodic
orbit; checks fe's Benettin against fe's Floquet (1 %) and the others against fe (5 %)."""

from __future__ import annotations

import numpy as np

from ....errors import FlexchaosError, SimulationError
from ...tolerances import check
from ..document import Heading, Table
from ..section import ReportSection


class Floquet(ReportSection):
    name = "floquet"

    def applies(self, ctx):
        # a periodic orbit of a smooth system: a clearance joint's impacts make the period map non-smooth
        # (fe refuses it; Benettin's exponent is the model-based one there)
        return ctx.plan.periodic and not ctx.clearance

    def compute(self, ctx):
        S, o = ctx.S, ctx.plan.floquet_other
        for name, sim in ctx.sims.items():
            B = S["backends"][name]
            with ctx.timer(f"{name}: Floquet exponents"):
                try:
                    if name == "fe":
                        res = sim.floquet()
                    else:
                        res = sim.floquet(n_dirs=o["n_dirs"], n_iter=o["n_iter"], t_transient=o["t_transient"])
                except (NotImplementedError, SimulationError, FlexchaosError) as exc:
                    B["floquet"] = {"error": str(exc), "largest_exponent": None, "exponents": []}
                    continue
            mu = np.sort(np.abs(res.multipliers))[::-1]
            B["floquet"] = {"largest_exponent": res.largest_exponent, "exponents": [float(e) for e in res.exponents[:10]],
                            "multipliers_abs": [float(a) for a in mu[:10]],
                            "frequencies_hz": [float(f) for f in res.frequencies_hz[:10]],
                            "period": res.period, "n_steps": res.n_steps, "method": res.method,
                            "n_resolved": int(res.exponents.size), "notes": list(res.notes),
                            "orbit_residual": res.info.get("orbit_residual"), "periods": res.info.get("periods")}
        fe = S["backends"].get("fe", {}).get("floquet", {}).get("largest_exponent")
        if fe is not None:
            ben = S["backends"]["fe"].get("mle_model")
            if ben is not None:
                S["checks"].append(check("model-based exponent (Benettin) vs the largest Floquet exponent", "fe", ben,
                                         fe, "benettin_vs_floquet.fe"))
            for name in ctx.sims:
                other = S["backends"][name].get("floquet", {}).get("largest_exponent")
                if name != "fe" and other is not None:
                    S["checks"].append(check("largest Floquet exponent vs fe", name, other, fe, f"floquet_vs_fe.{name}"))

    def blocks(self, S):
        if not any("floquet" in B for B in S["backends"].values()):
            return []
        rows = []
        for n, B in S["backends"].items():
            F = B.get("floquet", {})
            if F.get("largest_exponent") is None:
                rows.append([n, "—", "", "", F.get("error", "not computed"), ""])
                continue
            rows.append([n, F["method"], f"{F['period']:.4g}", str(F["n_steps"]),
                         ", ".join(f"{e:.4g}" for e in F["exponents"]),
                         ", ".join(f"{f:.4g}" for f in F["frequencies_hz"][:6])])
        return [Heading("Floquet exponents"),
                Table(["backend", "method", "period [s]", "steps", "exponents [1/s] (first 10)", "frequencies [Hz]"],
                      rows)]


SECTION = Floquet()
