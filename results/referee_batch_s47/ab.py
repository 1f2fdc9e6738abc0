"""The benchmark's strict check, one plan a referee call (as until session 47) against 64 plans a call.

  PYTHONPATH=. python results/referee_batch_s47/ab.py --family mixed --num 100 --method ptdm-fast

Plans the first `num` held-out problems once, then times each way of refereeing the same plans (after a warm-up
pass of each, so no compile is timed) and checks that they give the same verdicts. Writes ab_<device>.json here.
"""

from __future__ import annotations

import argparse
import os
import sys
import time

import numpy as np
from tqdm import tqdm

from envgen import heldout
from ptdm_jax import benchmarking
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib


def main() -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--num", type=int, default=100)
  parser.add_argument("--method", default="ptdm-fast")
  parser.add_argument("--out", default=os.path.dirname(os.path.abspath(__file__)))
  args = parser.parse_args()
  problems = heldout.heldout_problems(args.family, args.num)
  capacity = scene_lib.common_capacity([p.scene for p in problems])
  learned = {"family": args.family} if args.method in planner_lib.LEARNED_METHODS else {}
  planner = planner_lib.Planner(args.method, min_capacity=capacity, **learned)
  outputs = [planner.plan([p.scene], [p.start], [p.goal], ids=[p.id])[0]
             for p in tqdm(problems, desc="plan", unit="plan", file=sys.stderr)]
  ways = {"one plan a call": lambda: np.array([benchmarking.strict_success(p, o, capacity)
                                               for p, o in zip(problems, outputs)]),
          "64 plans a call": lambda: benchmarking.strict_successes(problems, outputs, capacity)}
  seconds, verdicts = {}, {}
  for name, way in ways.items():
    way()  # compiles
    began = time.perf_counter()
    verdicts[name] = way()
    seconds[name] = time.perf_counter() - began
    print(f"{name}: {seconds[name]:.2f} s for {len(outputs)} plans", file=sys.stderr)
  same = bool(np.array_equal(*verdicts.values()))
  result = {"family": args.family, "method": args.method, "num": args.num, "seed": heldout.HELDOUT_SEED,
            "seconds": seconds, "planner_verdicts": int(sum(o.success for o in outputs)),
            "strict": int(verdicts["64 plans a call"].sum()), "same_verdicts": same,
            "states": int(sum(len(o.states) for o in outputs if o.success))}
  print(result, file=sys.stderr)
  print("wrote", benchmarking.write_result("ab", result, args.out), file=sys.stderr)
  return 0 if same else 1


if __name__ == "__main__":
  sys.exit(main())
