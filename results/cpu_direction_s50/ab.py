"""The optimiser's forms interleaved problem by problem in one process (this VM's speed drifts), the order
alternating: PTDM (2 rounds) on the first N held-out Mixed problems, the planner's verdict. Needs `switches.patch`
(two TrajOptConfig switches, `gram` and `ravel_grad`) applied to c2d44ae's trajopt.py with session 49's two
patches. Prints each form's solved count, median T.P. and ms an iteration, and the paired ratio of ms an
iteration against the first form; writes DIR/ab_N_<forms>.json, every (success, T.P. ms, iterations).

  PYTHONPATH=. python results/cpu_direction_s50/ab.py 50 ravel,ravel+gram [DIR]
"""
import dataclasses
import json
import os
import sys

import numpy as np
from tqdm import tqdm

from envgen import heldout
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib

ALL = {"base": dict(gram=False, ravel_grad=False), "ravel": dict(gram=False, ravel_grad=True),
       "ravel+gram": dict(gram=True, ravel_grad=True)}
num = int(sys.argv[1])
VARIANTS = {n: ALL[n] for n in (sys.argv[2].split(",") if len(sys.argv) > 2 else ALL)}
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
for i, p in enumerate(tqdm(problems)):
  for n in (list(VARIANTS) if i % 2 == 0 else list(VARIANTS)[::-1]):  # alternate the order: no form always first
    o = planners[n].plan([p.scene], [p.start], [p.goal])[0]
    rows[n].append((o.success, o.plan_time_ms, o.info["iterations"]))
for n, r in rows.items():
  a = np.array(r, float)
  print(n, "solved", int(a[:, 0].sum()), "T.P. median %.1f" % np.median(a[:, 1]), "iters median", np.median(a[:, 2]),
        "ms/iter median %.3f" % np.median(a[:, 1] / a[:, 2]))
first = next(iter(rows))
for n in list(rows)[1:]:  # paired, problem by problem: this form's ms an iteration over the first form's
  a, b = np.array(rows[n], float), np.array(rows[first], float)
  ratio = (a[:, 1] / a[:, 2]) / (b[:, 1] / b[:, 2])
  print(f"{n} / {first}: ms an iteration, paired median %.3f, mean %.3f" % (np.median(ratio), np.mean(ratio)))
out = sys.argv[3] if len(sys.argv) > 3 else os.path.dirname(os.path.abspath(__file__))
with open(os.path.join(out, "ab_%d_%s.json" % (num, "_".join(rows))), "w") as f:
  json.dump(rows, f)
