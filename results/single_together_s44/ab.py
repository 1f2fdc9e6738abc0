"""One query at a time (batch 1, as T.P. is timed): a round's later survivor groups in turn (the planner as it is)
against all candidates together (session 43's batch finding), same process, interleaved problem by problem.

  PYTHONPATH=. python results/single_together_s44/ab.py --family mixed --num 200 --out DIR

It runs against the planner as it was before the change (commit 73dd9c3: its `solve(problems, attempt, stage=0)`
ran the first survivor group alone); at later commits `in_turn` no longer exists.

`in_turn`: `Planner.plan` as it is: one call per round that screens 10 candidates, runs the best 2 on, and while
none passes the next 2, up to all 5 groups, then polishes the accepted one. `together`: per round, the first group
alone (stage 0); where it accepts nothing, a second call in which every candidate runs on together from its seed
(`survivors=0`), then the polish. Both 2 rounds, the shipped model, the planner's confirmed verdict. Records per
problem the verdict, T.P. (`plan_time_ms`), the plan's duration, iterations and the round that solved it.
"""
import argparse
import dataclasses
import json
import sys

import numpy as np
from tqdm import tqdm

from envgen import heldout
from ptdm_jax import benchmarking
from ptdm_jax import planner as planner_lib


def make_planner(variant: str, family: str, method: str) -> planner_lib.Planner:
  planner = planner_lib.Planner(method, family=family, attempts=2)
  planner.compiling = False  # while True, `together` makes its second call even where the first passes
  method = planner.method
  if variant == "together":
    solve, own = method.solve, method.config

    def first_then_together(problems, attempt=0, stage=None):
      first = solve(problems, attempt, 0)
      if bool(np.all(first[0].success)) and not planner.compiling:
        return first
      method.config = dataclasses.replace(own, survivors=0)
      try:
        result, candidates = solve(problems, attempt, None)
      finally:
        method.config = own
      return result._replace(iterations=result.iterations + first[0].iterations), candidates

    method.solve = first_then_together
  elif variant != "in_turn":
    raise ValueError(f"variant: {variant!r}")
  return planner


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--method", default="ptdm", help="a learned method: ptdm, ptdm-hybrid, atdm, ...")
  parser.add_argument("--num", type=int, default=200)
  parser.add_argument("--variants", default="in_turn,together")
  parser.add_argument("--out", required=True)
  args = parser.parse_args(argv)
  problems = heldout.heldout_problems(args.family, args.num)
  variants = args.variants.split(",")
  planners = {v: make_planner(v, args.family, args.method) for v in variants}
  for planner in planners.values():  # every capacity bucket's programs, the second call's included
    planner.compiling = True
    benchmarking.warm_up(planner, [[p] for p in problems])
    planner.compiling = False
  result = {"family": args.family, "method": args.method, "num": args.num, "seed": heldout.HELDOUT_SEED, "attempts": 2,
            "device": benchmarking.device_name(), "variants": {v: [] for v in variants}}
  for i, p in enumerate(tqdm(problems, file=sys.stderr)):
    for variant in variants:
      out = planners[variant].plan([p.scene], [p.start], [p.goal])[0]
      result["variants"][variant].append({
          "id": i, "success": bool(out.success), "plan_time_ms": out.plan_time_ms,
          "duration_s": out.duration_s if out.success else None, "iterations": out.info["iterations"],
          "attempt": out.info.get("attempt", 0)})
    if i % 10 == 9 or i == len(problems) - 1:
      summary = {v: {"solved": sum(r["success"] for r in rows),
                     "plan_time_ms_median": float(np.median([r["plan_time_ms"] for r in rows]))}
                 for v, rows in result["variants"].items()}
      result["summary"] = summary
      name = f"single_together_{args.family}_{args.num}" + ("" if args.method == "ptdm" else f"_{args.method}")
      path = benchmarking.write_result(name, result, args.out)
      print(i + 1, json.dumps(summary), file=sys.stderr)
  print(f"wrote {path}", file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
