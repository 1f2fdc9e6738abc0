"""The optimiser's forms interleaved problem by problem in one process (this VM's speed drifts): PTDM (2 rounds)
on the first N held-out Mixed problems, the planner's verdict. Needs `switches.patch` (two TrajOptConfig switches,
`gram` and `ravel_grad`) applied to c2d44ae's trajopt.py with session 49's two patches; prints each form's solved
count, median T.P. and median ms an iteration, and writes /tmp/p50/abv_N.json (kept here as ab_cpu.json).

  PYTHONPATH=. python results/cpu_direction_s50/ab.py 30
"""
import dataclasses
import json
import sys

import numpy as np
from tqdm import tqdm

from envgen import heldout
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib

VARIANTS = {"base": dict(gram=False, ravel_grad=False), "ravel": dict(gram=False, ravel_grad=True),
            "ravel+gram": dict(gram=True, ravel_grad=True)}
num = int(sys.argv[1])
problems = heldout.heldout_problems("mixed", num)
capacity = scene_lib.common_capacity([p.scene for p in problems])
planners = {}
for name, kw in VARIANTS.items():
  config = dataclasses.replace(planner_lib.LEARNED_TRAJOPT, **kw)
  method = planner_lib.LearnedMethod("ptdm", family="mixed", attempts=2, trajopt_config=config)
  planners[name] = planner_lib.Planner(method, min_capacity=capacity)
  p = problems[0]
  planners[name].plan([p.scene], [p.start], [p.goal])
rows = {n: [] for n in VARIANTS}
for p in tqdm(problems):
  for n in VARIANTS:
    o = planners[n].plan([p.scene], [p.start], [p.goal])[0]
    rows[n].append((o.success, o.plan_time_ms, o.info["iterations"]))
for n, r in rows.items():
  a = np.array(r, float)
  print(n, "solved", int(a[:, 0].sum()), "T.P. median %.1f" % np.median(a[:, 1]), "iters median", np.median(a[:, 2]),
        "ms/iter median %.3f" % np.median(a[:, 1] / a[:, 2]))
json.dump(rows, open("/tmp/p50/abv_%d.json" % num, "w"))
