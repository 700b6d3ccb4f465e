"""Generate the slider-crank-with-clearance records shipped with the tests
(tests/data/clearance_series.npz) and their SHA-256 manifest (clearance_series.sha256.json).

The records come from the reference ODE (validation/clearance_reference.py, compiled, adaptive):
unlike the pure-Python flows of make_series.py they are not bit-reproducible across machines, so
they are generated once and shipped; the default tests read them (checked against the manifest),
so the estimators' verdicts on them are the same everywhere. Lengths: validation.clearance_chaos.SHORT.

    python tests/data/make_clearance_series.py
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from make_series import write  # noqa: E402  (run from tests/data or with it on sys.path)

HERE = Path(__file__).resolve().parent
NPZ = HERE / "clearance_series.npz"
MANIFEST = HERE / "clearance_series.sha256.json"


def build() -> dict[str, np.ndarray]:
    from flexchaos.validation.bench import clearance_chaos as cc
    out = {}
    for name, cfg in (("chaotic", cc.CHAOTIC), ("periodic", cc.PERIODIC)):
        rec = cc.records(cc.ReferenceSource(cfg), cc.SHORT)
        for k in ("strobe", "dense", "surrogate"):
            out[f"{name}_{k}"] = np.asarray(rec[k], float)
        out[f"{name}_dense_dt"] = np.array([rec["dense_dt"]])
    return out


def main() -> None:
    write(build(), NPZ, MANIFEST)


if __name__ == "__main__":
    main()
