"""A batch's later work run apart (session 43) against the batch running it all, same process, same problems.

  PYTHONPATH=. python results/batch_stages_s43/ab.py --family mixed --batch 16 --chunks 2 --out DIR

`staged` is the planner as it is: in a batch, a round's later survivor groups run only for the problems its first
group left without a plan, and the rounds after the first only for the problems still failing, each in a batch of
an eighth of the rows where they fit. `fused` is the planner as it was (up to session 42): every round of the whole
batch runs every group its slowest problem needs (`method.stages = 1`) at the batch's full shape. For each, after a
warm-up that compiles (`benchmarking.warm_up` on the first chunk), every chunk of `--batch` held-out problems is
planned `--repeats` times; it records the chunks' median wall times, plans/s, the planner's confirmed verdicts and,
per problem, the plan's duration and iterations. The JSON is rewritten after each variant.
"""
import argparse
import json
import sys
import time

import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking
from ptdm_jax import planner as planner_lib


def make_planner(variant: str, family: str, attempts: int) -> planner_lib.Planner:
  planner = planner_lib.Planner("ptdm", family=family, attempts=attempts)
  if variant == "fused":
    planner.method.stages = 1
    planner._call_rows = lambda count, size, devices: size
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
  parser.add_argument("--variants", default="fused,staged")
  parser.add_argument("--out", required=True)
  args = parser.parse_args(argv)
  problems = heldout.heldout_problems(args.family, args.batch * args.chunks)
  chunks = [problems[i:i + args.batch] for i in range(0, len(problems), args.batch)]
  result = {"family": args.family, "batch": args.batch, "attempts": args.attempts, "seed": heldout.HELDOUT_SEED,
            "variants": {}}
  for variant in args.variants.split(","):
    planner = make_planner(variant, args.family, args.attempts)
    begin = time.perf_counter()
    benchmarking.warm_up(planner, chunks[:1])
    warm_s = time.perf_counter() - begin
    walls, outputs = [], []
    for chunk in chunks:
      times = []
      for _ in range(args.repeats):
        begin = time.perf_counter()
        out = planner.plan([p.scene for p in chunk], [p.start for p in chunk], [p.goal for p in chunk])
        times.append(time.perf_counter() - begin)
      walls.append(float(np.median(times)))
      outputs += out
    row = {"warm_up_s": warm_s, "chunk_wall_s": walls, "plans_per_s": len(problems) / sum(walls),
           "success": int(sum(o.success for o in outputs)),
           "second_round": int(sum(o.info.get("attempt", 0) > 0 for o in outputs)),
           "duration_s": [o.duration_s if o.success else None for o in outputs],
           "iterations": [o.info["iterations"] for o in outputs]}
    result["variants"][variant] = row
    print(variant, json.dumps({k: v for k, v in row.items() if k not in ("duration_s", "iterations")}),
          file=sys.stderr)
    path = benchmarking.write_result(f"batch_stages_{args.family}_{args.batch}", result, args.out)
  print(f"wrote {path}", file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
