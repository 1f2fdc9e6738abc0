"""PTDM (shipped model, 5 samples, 2 rounds) on held-out problems lo..hi of a family: verdicts, T.D., iterations."""
import sys, json
import numpy as np
from envgen import heldout
from ptdm_jax import planner as planner_lib, scene as scene_lib
family, lo, hi = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
problems = heldout.heldout_problems(family, 100)
cap = scene_lib.common_capacity([p.scene for p in problems], (1, 1, 1))
pl = planner_lib.Planner("ptdm", min_capacity=cap, family=family, num_samples=5, attempts=2,
                         checkpoint=planner_lib.shipped_checkpoint("ptdm", family))
rows = []
for i in range(lo, hi):
  p = problems[i]
  out = pl.plan([p.scene], [p.start], [p.goal], ids=[p.id])[0]
  rows.append({"i": i, "success": bool(out.success), "duration_s": out.duration_s, "iterations": out.info["iterations"],
               "plan_ms": out.plan_time_ms})
  print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
print(json.dumps({"family": family, "solved": sum(r["success"] for r in rows), "of": len(rows),
                  "failed": [r["i"] for r in rows if not r["success"]],
                  "iterations_median": float(np.median([r["iterations"] for r in rows])), "rows": rows}))
