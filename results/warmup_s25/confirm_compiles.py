"""Does a timed plan include a compile of the exact confirmation? The classical planner on held-out Mixed problems
after the benchmark's warm-up; per plan: T.P. and whether the confirmation's compiled programs grew.

  python results/warmup_s25/confirm_compiles.py --num 20 [--old]   # --old: the warm-up without compile_confirmation
"""

import argparse
import json
import sys

import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, planner as planner_lib


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--num", type=int, default=20)
  parser.add_argument("--old", action="store_true")
  args = parser.parse_args()
  if args.old:
    planner_lib.Planner.compile_confirmation = lambda self, scenes, longest_s=40.0: None
  planner = planner_lib.Planner("classical")
  problems = heldout.heldout_problems("mixed", args.num)
  benchmarking.warm_up(planner, [[p] for p in problems])
  rows = []
  for p in problems:
    before = planner._clearances._cache_size()
    out = planner.plan([p.scene], [p.start], [p.goal])[0]
    rows.append({"id": p.id, "plan_time_ms": out.plan_time_ms, "duration_s": out.duration_s,
                 "compiled": planner._clearances._cache_size() > before})
    print(rows[-1], file=sys.stderr)
  times = np.array([r["plan_time_ms"] for r in rows])
  json.dump({"device": benchmarking.device_name(), "commit": benchmarking._source_commit(), "old_warm_up": args.old,
             "plans_that_compiled": sum(r["compiled"] for r in rows), "plan_time_ms_median": float(np.median(times)),
             "plan_time_ms_max": float(times.max()), "plans": rows}, sys.stdout, indent=1)


if __name__ == "__main__":
  main()
