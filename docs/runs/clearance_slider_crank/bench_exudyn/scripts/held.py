"""The approach velocity held after the bench's transient (clearance_chaos.indicators'
approach_held), which run_config.py's results lack (computed by a later indicators): the same
system and transient (BackendSource.system(100, ...)), for the chaotic and periodic control."""
import json, sys
from flexchaos.validation import bench as B, clearance_chaos as cc
name = sys.argv[1]
cfg = {"chaotic": cc.CHAOTIC, "periodic": cc.PERIODIC}[name]
opts, spp = B.CASE_LEVELS["clearance_slider_crank"]["exudyn"][0]
s = cc.Settings()
src = cc.BackendSource("exudyn", cfg, options=opts, steps_per_rev=spp)
n_long = max(s.strobe, s.dense, -(-s.surrogate_points // s.surrogate_per_rev))
ds = src.system(s.transient, max(s.benettin_revs, n_long))
json.dump({"approach_held": float(ds.approach_velocities()[0]), "offset": ds.offset().tolist()},
          open(f"out/bench_exudyn_parts/{name}_held.json", "w"))
print(name, ds.approach_velocities(), ds.offset())
