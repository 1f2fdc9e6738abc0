import json, sys, time
import numpy as np
from envgen import heldout
from ptdm_jax import planner as planner_lib, scene as scene_lib, benchmarking
ps = heldout.heldout_problems("cuboids", 120)[50:120]
cap = scene_lib.common_capacity([p.scene for p in ps])
out = {}
for method in ("classical", "ptdm"):
  kw = dict(min_capacity=cap) if cap else {}
  if method == "ptdm": kw |= dict(num_samples=5, attempts=2)
  pl = planner_lib.Planner(method, **kw)
  benchmarking.warm_up(pl, [[p] for p in ps[:1]])
  rows = []
  for p in ps:
    o = pl.plan([p.scene], [p.start], [p.goal], ids=[p.id])[0].to_json()
    rows.append((p.id, o["success"], o.get("duration_s"), o["plan_time_ms"], o.get("failure")))
  out[method] = rows
  ok = [r for r in rows if r[1]]
  print(method, len(ok), "/", len(rows), "median ms", np.median([r[3] for r in rows]), file=sys.stderr)
json.dump(out, sys.stdout)
