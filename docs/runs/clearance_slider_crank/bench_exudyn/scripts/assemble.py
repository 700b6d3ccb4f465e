"""bench.json of `flexchaos bench --case clearance_slider_crank --backend exudyn` from the two
configurations computed in parallel by run_config.py (the same indicators call the bench makes):
run_bench itself runs, with clearance_chaos.indicators answering the exudyn sources from those
results (the reference row is computed here, for real)."""
import json, sys
from pathlib import Path
from flexchaos.validation import bench as B, clearance_chaos as cc
here = Path("out/bench_exudyn_parts")
parts = {n: json.loads((here / f"{n}.json").read_text()) for n in ("chaotic", "periodic")}
for n, p in parts.items():       # computed after the runs by held.py (the same system and transient)
    p["approach_held"] = json.loads((here / f"{n}_held.json").read_text())["approach_held"]
by_radial = {cc.CHAOTIC["radial"]: parts["chaotic"], cc.PERIODIC["radial"]: parts["periodic"]}
orig = cc.indicators
cc.indicators = lambda source, settings=cc.Settings(): (orig(source, settings) if source.name == "reference"
                                                        else by_radial[source.radial])
out = Path("out/bench_exudyn")
rows = B.run_bench(["clearance_slider_crank"], "exudyn", out=out)
data = json.loads((out / "bench.json").read_text())
wall = sum(p["process_wall_s"] for p in parts.values())
for r in data["records"]:
    if r["backend"] == "exudyn":
        r["wall_s"] = round(wall, 3)
for r in data["runs"]["clearance_slider_crank"]:
    r["wall_s"] = wall
data["note"] = ("exudyn's two configurations ran in two parallel processes (out/bench_exudyn_parts/run_config.py, "
                f"commit {parts['chaotic']['commit']}), each the bench's indicators call; assembled by run_bench "
                "(assemble.py); wall_s: the two processes' wall times summed; approach_held from held.py (the "
                "same system after the same transient, run afterwards: the runs' indicators predate that key)")
(out / "bench.json").write_text(json.dumps(data, indent=1, default=float))
print(B.format_table(data["records"]))
