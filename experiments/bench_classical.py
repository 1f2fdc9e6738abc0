"""Classical planner on the built-in held-out problems: S.R. (strict), T.P. median/p95, T.D.

  python -m experiments.bench_classical [--num 200] [--families cuboids,mixed,indoor] [--batch 64]

Success is strict: the planner's own verdict (acceptance test, exact check of every 0.01 s state), then
the MJX referee on every 0.01 s state (whole body against the scene and self-collision), untimed. T.P. is timed
one problem at a time (batch 1). With --batch > 1 the same problems are also planned in batches for a
throughput figure (plans/s).
Writes results/classical_<device>.json.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from tqdm import tqdm

from envgen import families, heldout
from ptdm_jax import benchmarking
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib


def run_family(problems, batch: int) -> dict:
  # Every scene padded to the largest one's slots: one compiled program (and referee) for the family.
  capacity = scene_lib.common_capacity([p.scene for p in problems])
  planner = planner_lib.Planner("classical", min_capacity=capacity)
  outputs = []
  buckets = benchmarking.warm_up(planner, [[p] for p in problems])  # compiles outside the timed loop
  for p in tqdm(problems, unit="plan", file=sys.stderr, leave=False):
    outputs.extend(planner.plan([p.scene], [p.start], [p.goal], ids=[p.id]))
  times = np.array([o.plan_time_ms for o in outputs])
  durations = np.array([o.duration_s for o in outputs if o.success])
  failures = {}
  for o in outputs:
    if not o.success:
      failures[o.info.get("failure", "?")] = failures.get(o.info.get("failure", "?"), 0) + 1
  strict = benchmarking.strict_successes(problems, outputs, capacity)
  row = {"problems": len(outputs), "capacity_buckets": buckets, "success_rate": float(np.mean(strict)),
         "planner_verdict_rate": float(np.mean([o.success for o in outputs])),
         "plan_time_ms_median": float(np.median(times)), "plan_time_ms_p95": float(np.percentile(times, 95)),
         "duration_s_mean": float(np.mean(durations)) if durations.size else None, "failures": failures}
  if batch > 1:
    row["batch"] = batch
    row["plans_per_s_batched"] = benchmarking.batched_rate(planner, problems, batch)
  return row


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--num", type=int, default=200)
  parser.add_argument("--families", default=",".join(families.FAMILIES))
  parser.add_argument("--batch", type=int, default=1)
  parser.add_argument("--seed", type=int, default=heldout.HELDOUT_SEED)
  args = parser.parse_args(argv)
  print(f"device: {benchmarking.device_name()}", file=sys.stderr)
  result = {"seed": args.seed, "num": args.num, "families": {}}
  for family in args.families.split(","):
    problems = heldout.heldout_problems(family, args.num, args.seed)
    row = run_family(problems, args.batch)
    result["families"][family] = row
    print(f"{family}: S.R. {100 * row['success_rate']:.1f}%  T.P. median {row['plan_time_ms_median']:.1f} ms "
          f"p95 {row['plan_time_ms_p95']:.1f} ms  T.D. {row['duration_s_mean']}  failures {row['failures']}",
          file=sys.stderr)
    benchmarking.write_result("classical", result)
  return 0


if __name__ == "__main__":
  sys.exit(main())
