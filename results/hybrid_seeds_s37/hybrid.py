"""PTDM with the classical planner's route seeds as extra candidates in its one optimiser call
(`Planner("ptdm", route_seeds=True)`): the network's 10 pruned samples plus the classical planner's routes x arm
profiles, all screened together. (The JSON files here were made at f03700e by this script's first form, which
swapped the same seeding into the planner from outside; the option does the same, active in the first round only.)
FAMILY's shipped model, 5 samples, ROUNDS rounds, batch 1, held-out problems IDS (`all`: 0-99).

  python results/hybrid_seeds_s37/hybrid.py ROUNDS 10,12,18 [FAMILY, default mixed] > OUT.json
"""
import json
import sys

import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, planner as planner_lib, scene as scene_lib

rounds, family = int(sys.argv[1]), sys.argv[3] if len(sys.argv) > 3 else "mixed"
ids = range(100) if sys.argv[2] == "all" else [int(i) for i in sys.argv[2].split(",")]
problems = heldout.heldout_problems(family, 100)
cap = scene_lib.common_capacity([p.scene for p in problems], (1, 1, 1))
planner = planner_lib.Planner("ptdm", min_capacity=cap, family=family, num_samples=5, attempts=rounds,
                              checkpoint=planner_lib.shipped_checkpoint("ptdm", family), route_seeds=True)
rows = []
for i in ids:
  p = problems[i]
  out = planner.plan([p.scene], [p.start], [p.goal], ids=[p.id])[0]
  rows.append({"i": i, "success": bool(out.success), "round": out.info.get("attempt", 0) + 1 if out.success else None,
               "duration_s": out.duration_s if out.success else None, "plan_ms": out.plan_time_ms,
               "iterations": out.info["iterations"]})
  print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
print(json.dumps({"device": benchmarking.device_name(), "commit": benchmarking._source_commit(),
                  "seed": heldout.HELDOUT_SEED, "family": family, "rounds": rounds,
                  "solved": sum(r["success"] for r in rows), "of": len(rows), "failed": [r["i"] for r in rows if not r["success"]],
                  "plan_ms_median": float(np.median([r["plan_ms"] for r in rows[1:]])), "rows": rows}))
