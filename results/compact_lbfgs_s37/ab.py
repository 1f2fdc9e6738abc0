"""One method on held-out problems lo..hi of a family at batch 1: verdict, T.D., iterations and T.P. per problem.

Run once per code version (PYTHONPATH picks it), one process at a time:
  python results/compact_lbfgs_s37/ab.py METHOD FAMILY LO HI > OUT.json
METHOD: ptdm (the shipped model, 5 samples, 2 rounds) or classical.
"""
import json
import sys

import numpy as np

from envgen import heldout
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib

method, family, lo, hi = sys.argv[1], sys.argv[2], int(sys.argv[3]), int(sys.argv[4])
problems = heldout.heldout_problems(family, 100)
cap = scene_lib.common_capacity([p.scene for p in problems], (1, 1, 1))
options = dict(family=family, num_samples=5, attempts=2, checkpoint=planner_lib.shipped_checkpoint("ptdm", family))
pl = planner_lib.Planner(method, min_capacity=cap, **(options if method == "ptdm" else {}))
rows = []
for i in range(lo, hi):
  p = problems[i]
  out = pl.plan([p.scene], [p.start], [p.goal], ids=[p.id])[0]
  rows.append({"i": i, "success": bool(out.success), "duration_s": out.duration_s, "iterations": out.info["iterations"],
               "plan_ms": out.plan_time_ms})
  print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
print(json.dumps({"method": method, "family": family, "solved": sum(r["success"] for r in rows), "of": len(rows),
                  "failed": [r["i"] for r in rows if not r["success"]],
                  "iterations_median": float(np.median([r["iterations"] for r in rows])),
                  "plan_ms_median": float(np.median([r["plan_ms"] for r in rows[1:]])), "rows": rows}))
