"""The MJX referee on plans of `experiments.plan` (every 0.01 s state, whole body against the scene, self-collision).

  python results/spread_s38/referee_check.py PROBLEMS.jsonl PLANS.jsonl OUT.json [--ids-from OTHER_PLANS.jsonl]
With --ids-from: only the plans solved here and failed in OTHER_PLANS (what an option gains). --limit: the first N.
On this CPU the referee took ~14 s a plan (session 38).
"""
import argparse
import json
import sys

import numpy as np
from tqdm import tqdm

from envgen import scene_io
from ptdm_jax import benchmarking
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib


def main() -> None:
  parser = argparse.ArgumentParser()
  parser.add_argument("problems")
  parser.add_argument("plans")
  parser.add_argument("out")
  parser.add_argument("--ids-from", default=None)
  parser.add_argument("--limit", type=int, default=None)
  args = parser.parse_args()
  problems = {p.id: p for p in scene_io.read_problems(args.problems, check=False)}
  plans = [json.loads(line) for line in open(args.plans)]
  solved = [p for p in plans if p["success"]]
  if args.ids_from:
    other = {plan["id"]: plan["success"] for plan in map(json.loads, open(args.ids_from))}
    solved = [p for p in solved if not other[p["id"]]]
  solved = solved[:args.limit]
  capacity = scene_lib.common_capacity([problems[p["id"]].scene for p in solved])  # one referee for all
  rows = []
  for plan in tqdm(solved, desc="referee", unit="plan", file=sys.stderr):
    output = planner_lib.PlanOutput(plan["id"], plan["method"], True, plan["plan_time_ms"],
                                    states=np.asarray(plan["states"]))
    rows.append({"id": plan["id"], "passed": benchmarking.strict_success(problems[plan["id"]], output, capacity)})
  rejected = [r["id"] for r in rows if not r["passed"]]
  with open(args.out, "w") as f:
    json.dump({"plans": args.plans, "checked": len(rows), "rejected": rejected, "rows": rows}, f, indent=1)
  print(f"{len(rows)} plans checked, {len(rejected)} rejected: {rejected}")


if __name__ == "__main__":
  main()
