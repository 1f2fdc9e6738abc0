"""PTDM (shipped model, 5 samples a round, up to ROUNDS rounds) at batch 1 on held-out problems 0..NUM-1 of FAMILY:
per problem, whether it was solved and in which round, its T.D. and T.P. A round's samples do not depend on the cap,
so the success rate at every smaller cap is read off the same run.

  python results/attempts_mixed_s37/rounds.py FAMILY NUM ROUNDS > OUT.json
"""
import json
import sys

import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, planner as planner_lib, scene as scene_lib

family, num, rounds = sys.argv[1], int(sys.argv[2]), int(sys.argv[3])
problems = heldout.heldout_problems(family, 100)
cap = scene_lib.common_capacity([p.scene for p in problems], (1, 1, 1))
planner = planner_lib.Planner("ptdm", min_capacity=cap, family=family, num_samples=5, attempts=rounds,
                              checkpoint=planner_lib.shipped_checkpoint("ptdm", family))
rows = []
for i, p in enumerate(problems[:num]):
  out = planner.plan([p.scene], [p.start], [p.goal], ids=[p.id])[0]
  rows.append({"i": i, "success": bool(out.success), "round": out.info["attempt"] + 1 if out.success else None,
               "duration_s": out.duration_s if out.success else None, "plan_ms": out.plan_time_ms})
  print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
solved_by = {k: sum(1 for r in rows if r["success"] and r["round"] <= k) for k in range(1, rounds + 1)}
print(json.dumps({"device": benchmarking.device_name(), "commit": benchmarking._source_commit(),
                  "seed": heldout.HELDOUT_SEED, "family": family, "of": num, "rounds": rounds,
                  "solved_within_rounds": solved_by, "failed": [r["i"] for r in rows if not r["success"]],
                  "plan_ms_median": float(np.median([r["plan_ms"] for r in rows[1:]])), "rows": rows}))
