"""The later groups in turn against all together, one query at a time (batch 1), on the problems whose first group
fails (session 43; the optimiser's verdict, before the planner's confirmation).

  PYTHONPATH=. python results/batch_stages_s43/single_together.py --ids 10,11,12 --out DIR

One round (attempt 0) of PTDM with the shipped Mixed model. `in_turn`: the planner's single query as it is, one
call running the first survivor group, then the next groups in turn while none passes. `together`: the first group
alone (stage 0); where it passes nothing, every candidate runs on together from its seed (`survivors=0`), then the
polish. Per problem: the optimiser's success, the chosen plan's duration, iterations and wall time (median of
--repeats, after a compiling warm-up on the first problem).
"""
import argparse
import dataclasses
import json
import sys
import time

import jax
import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking
from ptdm_jax import planner as planner_lib


def in_turn(method, problems):
  return [method.solve(problems, 0)[0]]


def together(method, problems):
  first = method.solve(problems, 0, stage=0)[0]
  if bool(first.success[0]):
    return [first]
  own = method.config
  method.config = dataclasses.replace(own, survivors=0)
  try:
    return [first, method.solve(problems, 0)[0]]
  finally:
    method.config = own


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
  parser.add_argument("--ids", required=True, help="held-out Mixed problem indices, comma-separated")
  parser.add_argument("--repeats", type=int, default=1)
  parser.add_argument("--out", required=True)
  args = parser.parse_args(argv)
  ids = [int(i) for i in args.ids.split(",")]
  problems = heldout.heldout_problems("mixed", max(ids) + 1)
  planner = planner_lib.Planner("ptdm", family="mixed")
  variants = {"in_turn": in_turn, "together": together}
  result = {"family": "mixed", "seed": heldout.HELDOUT_SEED, "ids": ids, "variants": {v: [] for v in variants}}

  def run(variant, i):
    p = problems[i]
    prepared, _, _ = planner._stack([p.scene], [p.start], [p.goal])
    walls = []
    for _ in range(args.repeats):
      begin = time.perf_counter()
      results = jax.block_until_ready(variants[variant](planner.method, prepared))
      walls.append(time.perf_counter() - begin)
    last = results[-1]
    best = int(last.best[0])
    return {"id": i, "success": bool(last.success[0]),
            "duration_s": float(last.assessment.duration[0, best]) if bool(last.success[0]) else None,
            "iterations": int(sum(int(r.iterations[0]) for r in results)), "wall_s": float(np.median(walls))}

  for variant in variants:
    run(variant, ids[0])  # compiles
  for i in ids:
    for variant in variants:
      row = run(variant, i)
      result["variants"][variant].append(row)
      print(variant, json.dumps(row), file=sys.stderr)
    path = benchmarking.write_result("single_together_mixed", result, args.out)
  print(f"wrote {path}", file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
