"""Session 30: for held-out Cuboids problems (argv 2, comma-separated) and a method (argv 1), every candidate that
passed the optimiser's acceptance, shortest first, and whether it passes the confirmation; prints JSON lines.

  PYTHONPATH=$PWD python results/runner_up_s30/candidates.py classical 1,67,94
"""
import sys, json, numpy as np, jax
from envgen import heldout
from ptdm_jax import planner as planner_lib, scene as scene_lib
method, ids = sys.argv[1], [int(x) for x in sys.argv[2].split(",")]
problems = heldout.heldout_problems("cuboids", max(ids) + 1)
cap = scene_lib.common_capacity([p.scene for p in heldout.heldout_problems("cuboids", 50)])
kw = dict(attempts=2) if method == "ptdm" else {}
pl = planner_lib.Planner(method, min_capacity=cap, **kw)
for i in ids:
  p = problems[i]
  out = pl.plan([p.scene], [p.start], [p.goal])[0]
  batch = scene_lib.pad_and_stack([p.scene], cap)
  probs = planner_lib.prepare_batch(batch, np.asarray([p.start], np.float32), np.asarray([p.goal], np.float32))
  res, cands = pl.method.solve(probs, 0)
  a = jax.device_get(res.assessment)
  feas = np.asarray(a.feasible).reshape(-1); dur = np.asarray(a.duration).reshape(-1)
  best = int(np.asarray(res.best).reshape(-1)[0])
  order = [int(k) for k in np.argsort(np.where(feas, dur, np.inf)) if feas[k]]
  verdicts = []
  for k in order:
    r2 = res._replace(best=np.asarray([k]))
    traj = jax.device_get(pl._best(r2, cands, probs))
    c = pl._confirm(batch, traj, np.array([True]))[0]
    verdicts.append((k, round(float(dur[k]), 2), c[1], c[2]))
  print(json.dumps({"method": method, "problem": i, "plan_success": out.success, "failure": out.info.get("failure"),
                    "best": best, "feasible": order, "verdicts": verdicts}), flush=True)
