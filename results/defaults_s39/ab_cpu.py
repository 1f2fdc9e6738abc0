"""PTDM with and without `--route-seeds --spread 0.5` (and, with --checkpoint, with another model as well), planned
in turn on the same held-out problems in one process (batch 1, 2 rounds, the planner's exact-geometry verdict), so
that their T.P. share the machine's state; the order rotates from problem to problem.

  PYTHONPATH=. python results/defaults_s39/ab_cpu.py --family mixed --num 100 --out results/defaults_s39/ab_mixed.json
  PYTHONPATH=. python results/defaults_s39/ab_cpu.py ... --checkpoint new=DIR     # shipped and DIR, each both ways
"""
import argparse
import json
import sys

import numpy as np
from tqdm import tqdm

from envgen import heldout
from ptdm_jax import benchmarking
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib

OPTIONS = {"": {}, " route+spread": {"route_seeds": True, "spread": 0.5}}


def main() -> None:
  parser = argparse.ArgumentParser()
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--num", type=int, default=100)
  parser.add_argument("--out", required=True)
  parser.add_argument("--checkpoint", action="append", default=[], help="NAME=DIR: a model besides the shipped one")
  args = parser.parse_args()
  checkpoints = {"ptdm": None} | {f"ptdm {name}": path for name, path in (c.split("=", 1) for c in args.checkpoint)}
  problems = heldout.heldout_problems(args.family, args.num)
  capacity = scene_lib.common_capacity([p.scene for p in problems])
  planners = {model + option: planner_lib.Planner("ptdm", family=args.family, checkpoint=path, attempts=2,
                                                  min_capacity=capacity, **kwargs)
              for model, path in checkpoints.items() for option, kwargs in OPTIONS.items()}
  for planner in planners.values():
    benchmarking.warm_up(planner, [problems[:1]])
  rows = []
  for i, p in enumerate(tqdm(problems, desc=f"{args.family} A/B", unit="problem", file=sys.stderr)):
    names = list(planners)[i % len(planners):] + list(planners)[:i % len(planners)]
    row = {"id": p.id}
    for name in names:
      out = planners[name].plan([p.scene], [p.start], [p.goal], ids=[p.id])[0]
      row[name] = {"success": bool(out.success), "time_ms": out.plan_time_ms,
                   "duration_s": out.duration_s}
    rows.append(row)
  summary = {}
  for name in planners:
    ms = np.array([r[name]["time_ms"] for r in rows])
    solved = [r[name]["success"] for r in rows]
    summary[name] = {"solved": int(sum(solved)), "median_ms": float(np.median(ms)),
                     "p95_ms": float(np.percentile(ms, 95)),
                     "median_ms_solved_by_all": float(np.median([r[name]["time_ms"] for r in rows
                                                                  if all(r[n]["success"] for n in planners)]))}
  both = [r for r in rows if all(r[n]["success"] for n in planners)]
  for name in planners:  # T.D. against the shipped model's plain PTDM on the problems every variant solved
    summary[name]["duration_ratio_on_all_solved"] = float(np.mean([r[name]["duration_s"] for r in both])
                                                          / np.mean([r["ptdm"]["duration_s"] for r in both]))
  payload = {"device": benchmarking.device_name(), "family": args.family, "num": args.num, "seed": "heldout default",
             "checkpoints": checkpoints,
             "attempts": 2, "summary": summary, "rows": rows}
  with open(args.out, "w") as f:
    json.dump(payload, f, indent=1)
  print(json.dumps(summary, indent=1))


if __name__ == "__main__":
  main()
