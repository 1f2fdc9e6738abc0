"""Damped Newton steps (the cost's exact Hessian, `TrajOptConfig.newton_damping`) against L-BFGS in PTDM's optimiser:
iterations, solved and durations on the first N held-out problems, one problem at a time, each variant's plans
side by side. On a CPU a Hessian costs ~a hundred gradients, so this measures iterations and plans, not time.

  PYTHONPATH=. python results/newton_s51/iterations.py --num 8 --variants lbfgs,newton:1e-3,newton:1e-3:5 --out DIR

A variant is `lbfgs` or `newton:DAMPING[:CHECK_EVERY]`. Writes DIR/iterations_<family>_<num>.json.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import sys

from tqdm import tqdm

from envgen import heldout
from ptdm_jax import benchmarking
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib


def config_of(variant: str):
  kind, *rest = variant.split(":")
  if kind == "lbfgs":
    return planner_lib.LEARNED_TRAJOPT
  damping = float(rest[0])
  check_every = int(rest[1]) if len(rest) > 1 else planner_lib.LEARNED_TRAJOPT.check_every
  return dataclasses.replace(planner_lib.LEARNED_TRAJOPT, newton_damping=damping, check_every=check_every,
                             screen_iterations=check_every)


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--num", type=int, default=8)
  parser.add_argument("--variants", default="lbfgs,newton:1e-3")
  parser.add_argument("--out", default=os.path.dirname(os.path.abspath(__file__)))
  args = parser.parse_args(argv)
  problems = heldout.heldout_problems(args.family, args.num)
  capacity = scene_lib.common_capacity([p.scene for p in problems])
  rows = {}
  for variant in args.variants.split(","):
    method = planner_lib.LearnedMethod("ptdm", family=args.family, trajopt_config=config_of(variant))
    planner = planner_lib.Planner(method, min_capacity=capacity)
    rows[variant] = []
    for p in tqdm(problems, desc=variant, unit="problem", file=sys.stderr):
      o = planner.plan([p.scene], [p.start], [p.goal])[0]
      rows[variant].append({"success": bool(o.success), "iterations": o.info["iterations"],
                            "duration_s": o.duration_s, "plan_ms": o.plan_time_ms})
    r = rows[variant]
    print(variant, "solved", sum(x["success"] for x in r), "iterations", [x["iterations"] for x in r],
          "durations", [None if x["duration_s"] is None else round(x["duration_s"], 2) for x in r],
          file=sys.stderr, flush=True)
  result = {"family": args.family, "num": args.num, "seed": heldout.HELDOUT_SEED, "rows": rows}
  print("wrote", benchmarking.write_result(f"iterations_{args.family}_{args.num}", result, args.out), file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
