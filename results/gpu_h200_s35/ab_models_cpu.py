"""Two PTDM models at batch 1 in one process, on the same held-out problems, interleaved so that the VM's drift
falls on both (order alternating per problem, each problem planned twice by each model).

  python results/gpu_h200_s35/ab_models_cpu.py FAMILY OLD_CHECKPOINT NEW_CHECKPOINT NUM > out.json
"""
import json
import sys

import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, planner as planner_lib, scene as scene_lib

family, old, new, num = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
problems = heldout.heldout_problems(family, num, shipped=True)
capacity = scene_lib.common_capacity([p.scene for p in problems], (1, 1, 1))
planners = {}
for name, checkpoint in (("old", old), ("new", new)):
  planners[name] = planner_lib.Planner("ptdm", min_capacity=capacity, family=family, num_samples=5, attempts=2,
                                       checkpoint=checkpoint)
  benchmarking.warm_up(planners[name], [[p] for p in problems])
rows = {name: [] for name in planners}
for k, p in enumerate(problems):
  order = ["old", "new"] if k % 2 == 0 else ["new", "old"]
  for name in order + order:
    out = planners[name].plan([p.scene], [p.start], [p.goal], ids=[p.id])[0]
    rows[name].append({"id": p.id, "plan_ms": out.plan_time_ms, "iterations": out.info["iterations"],
                       "success": bool(out.success), "duration_s": out.duration_s})
summary = {name: {"plan_ms_median": float(np.median([r["plan_ms"] for r in v])),
                  "iterations_median": float(np.median([r["iterations"] for r in v])),
                  "solved_runs": int(sum(r["success"] for r in v)), "runs": len(v),
                  "duration_s_mean": float(np.mean([r["duration_s"] or np.nan for r in v]))}
           for name, v in rows.items()}
print(json.dumps({"device": "cpu", "family": family, "problems": num, "old": old, "new": new,
                  "summary": summary, "runs": rows}, indent=1))
