"""One configuration of the bench's clearance case on exudyn: the same call the bench makes
(validation/bench._clearance_values: clearance_chaos.indicators(BackendSource(backend, cfg,
options=level options, steps_per_rev=level spp), Settings())), its result dict written as JSON."""
import json, sys, time
from flexchaos.validation import bench as B, clearance_chaos as cc
name = sys.argv[1]
cfg = {"chaotic": cc.CHAOTIC, "periodic": cc.PERIODIC}[name]
opts, spp = B.CASE_LEVELS["clearance_slider_crank"]["exudyn"][0]
t0 = time.perf_counter()
res = cc.indicators(cc.BackendSource("exudyn", cfg, options=opts, steps_per_rev=spp), cc.Settings())
res["process_wall_s"] = time.perf_counter() - t0
res["commit"] = sys.argv[2]
open(f"out/bench_exudyn_parts/{name}.json", "w").write(json.dumps(res, indent=1, default=float))
print(name, "done", res["mle_benettin"], res["zero_one_K"], res["wall_s"])
