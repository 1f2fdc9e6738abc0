"""CPU A/B at batch 1: the shipped (session 30) model against the session 31 fine-tuned one, same process."""
import sys, json
import numpy as np
from envgen import heldout
from ptdm_jax import benchmarking, planner as planner_lib, scene as scene_lib

num = int(sys.argv[2]) if len(sys.argv) > 2 else 12
problems = heldout.heldout_problems("cuboids", 50)[:num]
cap = scene_lib.common_capacity(heldout.heldout_problems("cuboids", 50) and [p.scene for p in problems], (1, 1, 1))
models = {"shipped": "/work/main/assets/checkpoints/cuboids", "finetuned": sys.argv[1]}
planners = {}
for name, ck in models.items():
  p = planner_lib.Planner("ptdm", min_capacity=cap, family="cuboids", num_samples=5, attempts=2, checkpoint=ck)
  benchmarking.warm_up(p, [[q] for q in problems])
  planners[name] = p
rows = {n: [] for n in models}
for k, q in enumerate(problems):
  order = list(models) if k % 2 == 0 else list(models)[::-1]
  for name in order + order:
    out = planners[name].plan([q.scene], [q.start], [q.goal], ids=[q.id])[0]
    rows[name].append((out.plan_time_ms, out.info["iterations"], out.success, out.duration_s or float("nan")))
print(json.dumps({n: {"plan_ms_median": float(np.median([r[0] for r in v])),
                      "iterations_median": float(np.median([r[1] for r in v])),
                      "solved": int(sum(r[2] for r in v)), "runs": len(v),
                      "duration_mean": float(np.nanmean([r[3] for r in v]))} for n, v in rows.items()}, indent=1))
