"""Where a batch of PTDM queries spends its time, against the classical planner on the same batch.

  python results/batch_rounds_s33/batch_profile.py --family mixed --batch 32 --out DIR \
    --planners "classical,ptdm:2,ptdm:2:survivor_groups=1,ptdm:2:survivors=0"

A planner is method[:attempts[:field=value+field=value...]], the fields (integers) overriding the learned planner's
optimiser settings (`planner.LEARNED_TRAJOPT`); `classical` takes neither. For each: the batch's median wall time of
`Planner.plan` over --repeats calls after a warm-up call that compiles, plans/s from it (the benchmark's
`plans_per_s_batched` sums the planner's own per-problem times instead, which leave out the stacking of the batch),
successes (the planner's confirmed verdict), how many problems needed a second round, and the median of the
problems' optimiser iterations. The JSON is rewritten after each planner, so a run cut short keeps what it measured.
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


def make_planner(spec: str, family: str) -> planner_lib.Planner:
  """The planner of a spec method[:attempts[:field=value+...]] (see the module's docstring)."""
  method, *rest = spec.split(":", 2)
  attempts, overrides = (int(rest[0]) if rest else 1), (rest[1] if len(rest) > 1 else "")
  if method == "classical":
    if rest:
      raise ValueError(f"{spec!r}: the classical planner takes no attempts or optimiser overrides")
    return planner_lib.Planner(method)
  fields = dict(item.split("=") for item in overrides.split("+") if item)
  trajopt_config = dataclasses.replace(planner_lib.LEARNED_TRAJOPT, **{k: int(v) for k, v in fields.items()})
  return planner_lib.Planner(method, family=family, attempts=attempts, trajopt_config=trajopt_config)


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--batch", type=int, default=32)
  parser.add_argument("--repeats", type=int, default=3)
  parser.add_argument("--planners", default="classical,ptdm:1,ptdm:2",
                      help="method[:attempts[:field=value+...]], comma-separated")
  parser.add_argument("--out", required=True)
  args = parser.parse_args(argv)
  problems = heldout.heldout_problems(args.family, args.batch)
  result = {"family": args.family, "batch": args.batch, "seed": heldout.HELDOUT_SEED, "planners": {}}
  for spec in args.planners.split(","):
    planner = make_planner(spec, args.family)
    benchmarking.warm_up(planner, [problems])
    walls, outputs = [], None
    for _ in range(args.repeats):
      begin = time.perf_counter()
      outputs = planner.plan([p.scene for p in problems], [p.start for p in problems], [p.goal for p in problems])
      walls.append(time.perf_counter() - begin)
    wall = float(np.median(walls))
    row = {"wall_s_median": wall, "wall_s": walls, "plans_per_s": args.batch / wall,
           "success": int(sum(o.success for o in outputs)),
           "second_round": int(sum(o.info.get("attempt", 0) > 0 for o in outputs)),
           "iterations_median": float(np.median([o.info["iterations"] for o in outputs]))}
    result["planners"][spec] = row
    print(spec, json.dumps(row), file=sys.stderr)
    path = benchmarking.write_result(f"batch_{args.family}", result, args.out)
  print(f"wrote {path}", file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
