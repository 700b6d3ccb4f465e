"""Generate the chaotic test series shipped with the tests (tests/data/chaotic_series.npz) and
their SHA-256 manifest (tests/data/chaotic_series.sha256.json).

Run once; the tests load the file and check every array against the manifest, so a test on a
chaotic series sees the same numbers on every machine. The generators
(:func:`flexchaos.analysis.testsystems.flow_series`, pure-Python RK4) are themselves
bit-reproducible; `tests/test_series_data.py` checks that regenerating gives the shipped bytes.
Observational noise comes from numpy's PCG64 with fixed seeds.

    python tests/data/make_series.py
"""

from __future__ import annotations

import hashlib
import json
from pathlib import Path

import numpy as np

HERE = Path(__file__).resolve().parent
NPZ = HERE / "chaotic_series.npz"
MANIFEST = HERE / "chaotic_series.sha256.json"


def array_sha256(a: np.ndarray) -> str:
    """SHA-256 of an array's float64 little-endian C-order bytes (independent of the zip)."""
    return hashlib.sha256(np.ascontiguousarray(a, dtype="<f8").tobytes()).hexdigest()


def build() -> dict[str, np.ndarray]:
    from flexchaos.analysis import testsystems as ts
    out = {}
    # Rosenstein's length for Lorenz (N = 5000, dt = 0.01), five initial conditions (ensemble)
    for s in range(5):
        out[f"lorenz_x_{s}"] = ts.lorenz_series(5000, 0.01, x0=(1 + 0.5 * s, 1, 1))
    out["lorenz_xyz"] = ts.lorenz_series(5000, 0.01, full=True)
    out["lorenz_x_20000"] = ts.lorenz_series(20000, 0.01)
    out["lorenz_x_2048_dt002"] = ts.lorenz_series(2048, 0.02)
    # spiral-type and hyperchaotic flows at their usual sampling (N = 5000); five records each
    # (the transient lengthened by 37 time units per record, as benchmarks/accuracy_lyapunov.py did
    # until 2026-12-16: at dt = 0.1 these 500-unit records overlap, stretches of one trajectory of
    # 650 time units; the benchmark now uses disjoint stretches, the shipped bytes stay as they are)
    for name in ("rossler_classic", "sprott_jerk", "rossler_hyper"):
        out[f"{name}_x"] = ts.flow_series(name, 5000)
    for name in ("sprott_jerk", "rossler_hyper"):
        fl = ts.FLOWS[name]
        for s in range(1, 5):
            out[f"{name}_x_{s}"] = ts.flow_series(name, 5000, transient=fl.transient + 37.0 * s)
    # the classic Rössler's record 6 of the accuracy benchmark (benchmarks/accuracy_lyapunov.py:
    # disjoint stretches of one trajectory, 37 time units apart): the record whose y(i) rises by
    # only 0.88 e-folds in the default horizon's window (tests/test_analysis_rosenstein.py)
    fl = ts.FLOWS["rossler_classic"]
    stride = 5000 + int(round(37.0 / fl.dt))
    out["rossler_classic_x_record6"] = ts.flow_series("rossler_classic", 6 * stride + 5000)[6 * stride:]
    rng = np.random.default_rng(2024)
    x = out["rossler_classic_x"]
    out["rossler_classic_x_noise1"] = x + 0.01 * x.std() * rng.standard_normal(x.size)
    return out


def write(data: dict[str, np.ndarray], npz: Path, manifest: Path) -> None:
    """The arrays as a compressed .npz and their SHA-256 manifest beside it."""
    np.savez_compressed(npz, **data)
    manifest.write_text(json.dumps({k: array_sha256(v) for k, v in sorted(data.items())}, indent=1) + "\n")
    print(f"wrote {npz.name} ({npz.stat().st_size / 1e3:.0f} kB, {len(data)} arrays) and {manifest.name}")


def main() -> None:
    write(build(), NPZ, MANIFEST)


if __name__ == "__main__":
    main()
