"""The H100 benchmark's PTDM failures (held-out Cuboids, session 31), re-planned on this CPU with reasons."""
import sys, json
import numpy as np
from envgen import heldout
from ptdm_jax import planner as planner_lib, scene as scene_lib

ids = [63, 88, 104, 110, 128, 145, 151, 168, 197, 224]
ckpt = sys.argv[1]
methods = sys.argv[2].split(",") if len(sys.argv) > 2 else ["ptdm", "classical"]
problems = heldout.heldout_problems("cuboids", 256)
cap = scene_lib.common_capacity([p.scene for p in problems], (1, 1, 1))
chosen = [problems[i] for i in ids]
out = {}
for m in methods:
  kw = dict(checkpoint=ckpt, family="cuboids", num_samples=5, attempts=2) if m.startswith("ptdm") else {}
  planner = planner_lib.Planner(m, min_capacity=cap, **kw)
  res = planner.plan([p.scene for p in chosen], [p.start for p in chosen], [p.goal for p in chosen], ids=ids)
  out[m] = [{"id": r.id, "success": r.success, "duration": r.duration_s, "info": r.info} for r in res]
  for r in out[m]:
    print(m, r, file=sys.stderr)
print(json.dumps(out, indent=1, default=str))
