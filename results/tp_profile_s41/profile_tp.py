"""Where a PTDM query's time goes today (batch 1, one round): the network alone (point cloud, encoder, 2 DDIM
steps: `sample_ms`), the network with pruning and the optimiser's initial guess (`seed_ms`), the optimiser
(`optimize_ms`, with its iterations), the best trajectory's extraction (`best_ms`) and the exact confirmation
(`confirm_ms`). Each problem is planned `repeats + 1` times and the first (compiling) dropped; medians kept.

  PYTHONPATH=. python results/tp_profile_s41/profile_tp.py --family mixed --num 20 > results/tp_profile_s41/mixed.json
"""

import argparse
import json
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, planner as planner_lib, scene as scene_lib


def profile(family: str, num: int, repeats: int, method_name: str) -> dict:
  planner = planner_lib.Planner(method_name, family=family, num_samples=5)
  method, rows = planner.method, []
  problems_list = heldout.heldout_problems(family, num)
  capacity = tuple(np.max([scene_lib.capacity_bucket(p.scene.counts()) for p in problems_list], axis=0))
  for p in problems_list:
    batch = scene_lib.pad_and_stack([p.scene], capacity)
    problems = jax.block_until_ready(planner_lib.prepare_batch(batch, p.start[None].astype(np.float32),
                                                               p.goal[None].astype(np.float32)))
    parts = []
    for _ in range(repeats + 1):
      t0 = time.perf_counter()
      jax.block_until_ready(method.sample_paths(problems, method.num_samples))
      t1 = time.perf_counter()
      params, candidates = jax.block_until_ready(method._seed(method.model, problems, method.key, jnp.int32(0)))
      t2 = time.perf_counter()
      result = jax.block_until_ready(planner_lib._optimize_candidates(problems, params, candidates, method.config))
      t3 = time.perf_counter()
      trajs = jax.device_get(planner._best(result, candidates, problems))
      t4 = time.perf_counter()
      _, verdict, _ = planner._confirm(batch, trajs, np.asarray(result.success))[0]
      t5 = time.perf_counter()
      parts.append((t1 - t0, t2 - t1, t3 - t2, t4 - t3, t5 - t4))
    sample, seed, optimize, best, confirm = (1e3 * float(np.median(c)) for c in zip(*parts[1:]))
    rows.append({"id": p.id, "iterations": int(result.iterations[0]), "success": bool(verdict),
                 "candidates": int(np.sum(np.asarray(candidates.active))), "sample_ms": sample, "seed_ms": seed,
                 "optimize_ms": optimize, "us_per_iteration": 1e3 * optimize / max(int(result.iterations[0]), 1),
                 "best_ms": best, "confirm_ms": confirm, "total_ms": seed + optimize + best + confirm})
    print(family, {k: round(v, 1) if isinstance(v, float) else v for k, v in rows[-1].items()}, file=sys.stderr)
  ok = [r for r in rows if r["success"]]
  keys = ("sample_ms", "seed_ms", "optimize_ms", "us_per_iteration", "best_ms", "confirm_ms", "total_ms", "iterations")
  return {"problems": rows, "solved": len(ok),
          "median_of_solved": {k: float(np.median([r[k] for r in ok])) for k in keys}}


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--method", default="ptdm")
  parser.add_argument("--num", type=int, default=20)
  parser.add_argument("--repeats", type=int, default=3)
  args = parser.parse_args()
  result = profile(args.family, args.num, args.repeats, args.method)
  print(result["solved"], result["median_of_solved"], file=sys.stderr)
  json.dump({"device": benchmarking.device_name(), "commit": benchmarking._source_commit(),
             "seed": heldout.HELDOUT_SEED,
             "family": args.family, "method": args.method} | result, sys.stdout, indent=1)


if __name__ == "__main__":
  main()
