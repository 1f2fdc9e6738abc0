"""Where a single query's planning time goes, per family: the network with the seeds made from its samples
(`seed_ms`), the optimiser (`optimize_ms`; their sum is `method.solve`), the best trajectory's extraction, and the
exact confirmation; with iterations and scene capacity. Batch 1.

  python results/tp_profile_s25/profile_tp.py --num 20 > results/tp_profile_s25/profile.json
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


def profile(family: str, num: int, repeats: int) -> dict:
  planner = planner_lib.Planner("ptdm", checkpoint=planner_lib.shipped_checkpoint("ptdm", "cuboids"), num_samples=5)
  method, rows = planner.method, []
  for p in heldout.heldout_problems(family, num):
    batch = scene_lib.pad_and_stack([p.scene])
    problems = jax.block_until_ready(planner_lib.prepare_batch(batch, p.start[None].astype(np.float32),
                                                      p.goal[None].astype(np.float32)))
    parts = []
    for _ in range(repeats + 1):  # the first compiles (per capacity bucket) and is dropped
      t0 = time.perf_counter()  # what method.solve(problems, 0) does, in its two parts
      params, candidates = jax.block_until_ready(method._seed(method.model, problems, method.key, jnp.int32(0)))
      t1 = time.perf_counter()
      result = jax.block_until_ready(planner_lib._optimize_candidates(problems, params, candidates, method.config))
      t2 = time.perf_counter()
      trajs = jax.device_get(planner._best(result, candidates, problems))
      t3 = time.perf_counter()
      _, verdict, _ = planner._confirm(batch, trajs, np.asarray(result.success))[0]  # (a batch of one row)
      t4 = time.perf_counter()
      parts.append((t1 - t0, t2 - t1, t3 - t2, t4 - t3))
    seed, optimize, best, confirm = (1e3 * float(np.median(c)) for c in zip(*parts[1:]))
    rows.append({"id": p.id, "capacity": list(scene_lib.capacity_bucket(p.scene.counts())),
                 "primitives": [int(c) for c in p.scene.counts()], "iterations": int(result.iterations[0]),
                 "success": bool(verdict), "seed_ms": seed, "optimize_ms": optimize,
                 "optimize_us_per_iteration": 1e3 * optimize / max(int(result.iterations[0]), 1),
                 "best_ms": best, "confirm_ms": confirm})
    print(family, rows[-1], file=sys.stderr)
  ok = [r for r in rows if r["success"]]
  med = lambda k, rs: float(np.median([r[k] for r in rs]))
  return {"problems": rows, "solved": len(ok),
          "median_of_solved": {k: med(k, ok) for k in ("seed_ms", "optimize_ms", "optimize_us_per_iteration", "best_ms",
                                                            "confirm_ms", "iterations")}}


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--families", default="cuboids,mixed,indoor")
  parser.add_argument("--num", type=int, default=20)
  parser.add_argument("--repeats", type=int, default=3)
  args = parser.parse_args()
  out = {"device": benchmarking.device_name(), "commit": benchmarking._source_commit(), "seed": heldout.HELDOUT_SEED,
         "families": {f: profile(f, args.num, args.repeats) for f in args.families.split(",")}}
  for f, r in out["families"].items():
    print(f, r["solved"], r["median_of_solved"], file=sys.stderr)
  json.dump(out, sys.stdout, indent=1)


if __name__ == "__main__":
  main()
