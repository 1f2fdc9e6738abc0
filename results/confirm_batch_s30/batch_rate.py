"""Session 30: plans/s of one PTDM planner in batches (the confirmation of a batch's plans at once, or one plan at a
time before), and T.P. at batch 1, on the held-out Cuboids problems; prints JSON. Run from the checkout to measure.

  PYTHONPATH=$PWD python results/confirm_batch_s30/batch_rate.py --num 32 --batch 16 --single 12
"""
import argparse
import json
import time

import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, planner as planner_lib, scene as scene_lib


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--num", type=int, default=32)
  parser.add_argument("--batch", type=int, default=16)
  parser.add_argument("--single", type=int, default=12, help="problems planned one at a time for T.P.")
  parser.add_argument("--repeats", type=int, default=3)
  args = parser.parse_args()
  problems = heldout.heldout_problems("cuboids", args.num)
  capacity = scene_lib.common_capacity([p.scene for p in problems])
  planner = planner_lib.Planner("ptdm", family="cuboids", min_capacity=capacity, attempts=2)
  chunks = [problems[i:i + args.batch] for i in range(0, args.num, args.batch)]
  benchmarking.warm_up(planner, chunks)
  plan = lambda c: planner.plan([p.scene for p in c], [p.start for p in c], [p.goal for p in c])
  walls, verdicts = [], None
  for _ in range(args.repeats):
    begin = time.perf_counter()
    outputs = [o for c in chunks for o in plan(c)]
    walls.append(time.perf_counter() - begin)
    verdicts = [bool(o.success) for o in outputs]
  singles = benchmarking.warm_up(planner, [[p] for p in problems[:args.single]])
  times = [plan([p])[0].plan_time_ms for p in problems[:args.single] for _ in range(2)]
  print(json.dumps({"device": benchmarking.device_name(), "commit": benchmarking.SOURCE_COMMIT, "num": args.num,
                    "batch": args.batch, "plans_per_s": args.num / float(np.median(walls)),
                    "batch_walls_s": walls, "solved": int(sum(verdicts)), "verdicts": verdicts,
                    "single_tp_ms_median": float(np.median(times)), "single_buckets": singles}))


if __name__ == "__main__":
  main()
