"""Same-process A/B of XLA:CPU's fusion emitters (A, XLA's default) against its legacy loop emitters (B,
`xla_cpu_use_fusion_emitters=False`, what the MJX referee compiles with: `validate.xla_options`) for a PTDM query's
two jitted parts at batch 1: the network with the seeds (`seed`) and the optimiser (`optimize`). Each problem runs
A, B, A, B, ... `repeats` times each after both compiled; medians per problem, and the plans compared.

  PYTHONPATH=. python results/cpu_emitters_s41/ab.py --family mixed --num 12 > results/cpu_emitters_s41/mixed.json
"""

import argparse
import json
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, planner as planner_lib, scene as scene_lib, trajopt, validate

LEGACY = {"xla_cpu_use_fusion_emitters": False}


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--method", default="ptdm")
  parser.add_argument("--num", type=int, default=12)
  parser.add_argument("--repeats", type=int, default=3)
  args = parser.parse_args()
  assert validate._has_compile_option(*next(iter(LEGACY.items()))), "this XLA lacks the legacy emitters"
  method = planner_lib.Planner(args.method, family=args.family, num_samples=5).method
  variants = {}
  for name, options in (("fusion", None), ("legacy", LEGACY)):
    seed = jax.jit(planner_lib.vmap_unless_single(method._seed_one, (None, 0, None, None)), compiler_options=options)
    optimize = jax.jit(planner_lib.vmap_unless_single(trajopt.optimize, (0, 0, 0, None)), static_argnums=3,
                       compiler_options=options)
    variants[name] = (seed, optimize)
  problems_list = heldout.heldout_problems(args.family, args.num)
  capacity = tuple(np.max([scene_lib.capacity_bucket(p.scene.counts()) for p in problems_list], axis=0))
  rows = []
  for p in problems_list:
    batch = scene_lib.pad_and_stack([p.scene], capacity)
    problems = jax.block_until_ready(planner_lib.prepare_batch(batch, p.start[None].astype(np.float32),
                                                               p.goal[None].astype(np.float32)))
    times = {name: [] for name in variants}
    outcome = {}
    for r in range(args.repeats + 1):  # the first of each compiles (per capacity bucket) and is dropped
      for name, (seed, optimize) in variants.items():
        t0 = time.perf_counter()
        params, candidates = jax.block_until_ready(seed(method.model, problems, method.key, jnp.int32(0)))
        t1 = time.perf_counter()
        result = jax.block_until_ready(optimize(problems, params, candidates, method.config))
        t2 = time.perf_counter()
        if r:
          times[name].append((t1 - t0, t2 - t1))
        best = int(result.best[0])
        outcome[name] = (bool(result.success[0]), int(result.iterations[0]),
                         float(result.assessment.duration[0, best]))
    row = {"id": p.id}
    for name in variants:
      seed_s, opt_s = np.median(np.array(times[name]), axis=0)
      row[name] = {"seed_ms": 1e3 * seed_s, "optimize_ms": 1e3 * opt_s, "success": outcome[name][0],
                   "iterations": outcome[name][1], "duration_s": outcome[name][2]}
    rows.append(row)
    print({k: ({kk: round(vv, 3) if isinstance(vv, float) else vv for kk, vv in v.items()} if isinstance(v, dict)
               else v) for k, v in row.items()}, file=sys.stderr)
  summary = {}
  for name in variants:
    summary[name] = {k: float(np.median([r[name][k] for r in rows])) for k in ("seed_ms", "optimize_ms", "iterations")}
    summary[name]["solved"] = sum(r[name]["success"] for r in rows)
  total = lambda row: row["seed_ms"] + row["optimize_ms"]
  ratios = [total(r["fusion"]) / total(r["legacy"]) for r in rows]
  summary["speedup_median"] = float(np.median(ratios))
  summary["same_plans"] = sum(r["fusion"]["iterations"] == r["legacy"]["iterations"] and
                              abs(r["fusion"]["duration_s"] - r["legacy"]["duration_s"]) < 1e-3 for r in rows)
  print(summary, file=sys.stderr)
  json.dump({"device": benchmarking.device_name(), "commit": benchmarking._source_commit(),
             "seed": heldout.HELDOUT_SEED,
             "family": args.family, "method": args.method, "summary": summary, "problems": rows}, sys.stdout, indent=1)


if __name__ == "__main__":
  main()
