"""The L-BFGS memory (pairs kept) of the learned planner's optimiser: 10 (the default) against fewer. Each pair
costs the two-loop direction two dependent dot products, each a device kernel of a GPU iteration (session 48's
trace: ~90 kernels an iteration), so fewer pairs make an iteration cheaper there; this measures what they cost in
iterations, solved problems and plan duration, which do not depend on the device.

  PYTHONPATH=. python results/lbfgs_memory_s49/ab.py --family mixed --num 40 --memories 10,5 --out DIR

The first N held-out problems of a family, planned with PTDM (2 rounds of 5 samples) under each memory in turn,
problem by problem in one process (this VM's speed drifts); the planner's verdict (exact clearances), not the MJX
referee. DIR/lbfgs_memory_<family>_<device tag>.json has every plan.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import subprocess

import jax
import numpy as np
from tqdm import tqdm

from envgen import heldout
from ptdm_jax import benchmarking
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib


def main() -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--num", type=int, default=40)
  parser.add_argument("--memories", default="10,5")
  parser.add_argument("--method", default="ptdm")
  parser.add_argument("--out", default=os.path.dirname(os.path.abspath(__file__)))
  args = parser.parse_args()
  problems = heldout.heldout_problems(args.family, args.num)
  capacity = scene_lib.common_capacity([p.scene for p in problems])
  memories = [int(m) for m in args.memories.split(",")]
  planners = {}
  for m in memories:
    config = dataclasses.replace(planner_lib.LEARNED_TRAJOPT, lbfgs_memory=m)
    method = planner_lib.LearnedMethod(args.method, family=args.family, attempts=2, trajopt_config=config)
    planners[m] = planner_lib.Planner(method, min_capacity=capacity)
    p = problems[0]
    planners[m].plan([p.scene], [p.start], [p.goal])  # compiles
  rows = {m: [] for m in memories}
  for p in tqdm(problems, desc="problems"):
    for m in memories:
      o = planners[m].plan([p.scene], [p.start], [p.goal])[0]
      rows[m].append({"id": p.id, "success": o.success, "plan_time_ms": o.plan_time_ms, "duration_s": o.duration_s,
                      "iterations": o.info["iterations"], "attempt": o.info.get("attempt")})
  both = [i for i in range(len(problems)) if all(rows[m][i]["success"] for m in memories)]
  summary = {}
  for m in memories:
    r = rows[m]
    summary[m] = {"solved": sum(x["success"] for x in r),
                  "plan_time_ms_median": float(np.median([x["plan_time_ms"] for x in r])),
                  "iterations_median": float(np.median([x["iterations"] for x in r])),
                  "iterations_mean": float(np.mean([x["iterations"] for x in r])),
                  "duration_s_mean_both_solved": float(np.mean([r[i]["duration_s"] for i in both])) if both else None}
  commit = os.environ.get("PTDM_JAX_COMMIT") or subprocess.run(["git", "rev-parse", "--short", "HEAD"],
                                                                capture_output=True, text=True).stdout.strip()
  out = {"device": benchmarking.device_name(), "jax": jax.__version__, "commit": commit, "family": args.family,
         "method": args.method, "num": args.num, "seed": heldout.HELDOUT_SEED, "both_solved": len(both),
         "summary": summary, "rows": rows}
  os.makedirs(args.out, exist_ok=True)
  path = os.path.join(args.out, f"lbfgs_memory_{args.family}_{benchmarking.device_tag()}.json")
  with open(path, "w") as f:
    json.dump(out, f, indent=1)
  print(json.dumps(summary, indent=1))
  print("wrote", path)
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
