"""A batch's later work run apart (session 43) against the batch running it all, same process, same problems.

  PYTHONPATH=. python results/batch_stages_s43/ab.py --family mixed --batch 16 --chunks 2 --out DIR

`staged` is the planner as it is: in a batch, a round's later survivor groups run only for the problems its first
group left without a plan, and the rounds after the first only for the problems still failing, each in a smaller
batch where they fit (`Planner._smaller_rows`). `fused` is the planner as it was (up to session 42): every round of
the whole batch runs every group its slowest problem needs (`method.stages = 1`) at the batch's full shape.
`together` is `staged` with the later groups' work done by every candidate running on together from the start
(`survivors=0`: 300 loop trips instead of the 4 x 280 of groups in turn, then the polish). For each, after a
warm-up that compiles (`benchmarking.warm_up` on the first chunk), every chunk of `--batch` held-out problems is
planned `--repeats` times by each variant in turn; it records the chunks' median wall times, plans/s, the planner's
confirmed verdicts and, per problem, the plan's duration and iterations. The JSON is rewritten after each chunk.
"""
import argparse
import dataclasses
import json
import sys
import time

import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking
from ptdm_jax import planner as planner_lib


def make_planner(variant: str, family: str, attempts: int) -> planner_lib.Planner:
  planner = planner_lib.Planner("ptdm", family=family, attempts=attempts)
  method = planner.method
  if variant == "fused":
    method.stages = 1
    planner._call_rows = lambda count, size, devices: size
  elif variant == "together":
    solve, own = method.solve, method.config

    def later_together(problems, attempt=0, stage=None):
      """Stage 1 as every candidate running on together from the start (no screen, `survivors=0`), then the polish."""
      method.config = dataclasses.replace(own, survivors=0) if stage == 1 else own
      try:
        return solve(problems, attempt, None if stage == 1 else stage)
      finally:
        method.config = own

    method.solve = later_together
  elif variant != "staged":
    raise ValueError(f"variant: {variant!r}")
  return planner


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--batch", type=int, default=16)
  parser.add_argument("--chunks", type=int, default=2)
  parser.add_argument("--repeats", type=int, default=1)
  parser.add_argument("--attempts", type=int, default=2)
  parser.add_argument("--skip", type=int, default=0, help="start after this many held-out problems")
  parser.add_argument("--variants", default="fused,staged")
  parser.add_argument("--out", required=True)
  args = parser.parse_args(argv)
  problems = heldout.heldout_problems(args.family, args.skip + args.batch * args.chunks)[args.skip:]
  chunks = [problems[i:i + args.batch] for i in range(0, len(problems), args.batch)]
  result = {"family": args.family, "batch": args.batch, "attempts": args.attempts, "skip": args.skip,
            "seed": heldout.HELDOUT_SEED,
            "variants": {}}
  variants = args.variants.split(",")
  planners, warm_s = {}, {}
  for variant in variants:
    planners[variant] = make_planner(variant, args.family, args.attempts)
    begin = time.perf_counter()
    benchmarking.warm_up(planners[variant], chunks[:1])
    warm_s[variant] = time.perf_counter() - begin
  walls, outputs = {v: [] for v in variants}, {v: [] for v in variants}
  for c, chunk in enumerate(chunks):  # the variants in turn on each chunk, so that the VM's slow spells hit all
    for variant in variants:
      times = []
      for _ in range(args.repeats):
        begin = time.perf_counter()
        out = planners[variant].plan([p.scene for p in chunk], [p.start for p in chunk], [p.goal for p in chunk])
        times.append(time.perf_counter() - begin)
      walls[variant].append(float(np.median(times)))
      outputs[variant] += out
      row = {"warm_up_s": warm_s[variant], "chunk_wall_s": walls[variant],
             "plans_per_s": len(outputs[variant]) / sum(walls[variant]),
             "success": int(sum(o.success for o in outputs[variant])),
             "second_round": int(sum(o.info.get("attempt", 0) > 0 for o in outputs[variant])),
             "duration_s": [o.duration_s if o.success else None for o in outputs[variant]],
             "iterations": [o.info["iterations"] for o in outputs[variant]]}
      result["variants"][variant] = row
      print(f"chunk {c}", variant, json.dumps({k: v for k, v in row.items() if k not in ("duration_s", "iterations")}),
            file=sys.stderr)
      path = benchmarking.write_result(f"batch_stages_{args.family}_{args.batch}", result, args.out)
  print(f"wrote {path}", file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
