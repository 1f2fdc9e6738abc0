"""The expert engine's classical planner with fewer optimiser iterations: success, plan duration and planning time
per chunk against the default cap of 300 (Cuboids, seed 0, chunks 0..N-1 at batch 32, this CPU; every problem the
sampler accepted counts).

  python results/fk_fusion_s29/iteration_cap.py --chunks 4 --caps 300,200,140 --out results/fk_fusion_s29/iteration_cap.json
"""

import argparse
import dataclasses
import json
import sys
import time

import jax
import numpy as np

from envgen import families, generate, problems as problems_lib
from ptdm_jax import benchmarking, classical, planner as planner_lib, trajopt


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--chunks", type=int, default=4)
  parser.add_argument("--batch", type=int, default=32)
  parser.add_argument("--caps", default="300,200,140")
  parser.add_argument("--out", required=True)
  args = parser.parse_args()
  family = families.family_config("cuboids")
  rows = []
  for cap in [int(c) for c in args.caps.split(",")]:
    config = classical.ClassicalConfig(trajopt=dataclasses.replace(trajopt.TrajOptConfig(), max_iterations=cap))

    @jax.jit
    def chunk(scene_keys, problem_keys):
      scenes = jax.vmap(families.generate, (0, None))(scene_keys, family)
      starts, goals, ok = jax.vmap(problems_lib.sample_problem)(problem_keys, scenes)
      problems = jax.vmap(planner_lib.prepare)(scenes, starts, goals)
      out = jax.vmap(classical.plan, (0, None))(problems, config)
      duration = jax.vmap(trajopt.best_trajectory)(out.result, out.candidates, problems).duration
      return ok, out.result.success, duration

    seconds, oks, successes, durations = [], [], [], []
    for index in range(args.chunks + 1):  # chunk 0 compiles and is timed apart
      keys = generate.chunk_keys(0, index % args.chunks, args.batch)
      begin = time.perf_counter()
      ok, success, duration = jax.device_get(jax.block_until_ready(chunk(*keys)))
      if index == 0:
        continue
      seconds.append(time.perf_counter() - begin)
      oks.append(ok), successes.append(success), durations.append(duration)
    ok, success, duration = (np.concatenate(a) for a in (oks, successes, durations))
    row = {"cap": cap, "problems": int(ok.sum()), "success_rate": float(success[ok].mean()),
           "duration_s": [float(d) if s else None for d, s, o in zip(duration, success, ok) if o],
           "chunk_seconds_median": float(np.median(seconds))}
    rows.append(row)
    print({k: v for k, v in row.items() if k != "duration_s"}, file=sys.stderr, flush=True)
  base = {i: d for i, d in enumerate(rows[0]["duration_s"])}
  for row in rows[1:]:
    both = [(d, base[i]) for i, d in enumerate(row["duration_s"]) if d is not None and base[i] is not None]
    row["duration_ratio_to_first_median"] = float(np.median([d / b for d, b in both]))
    row["duration_ratio_to_first_mean"] = float(np.mean([d / b for d, b in both]))
  json.dump({"device": benchmarking.device_name(), "commit": benchmarking.SOURCE_COMMIT, "seed": 0,
             "batch": args.batch, "chunks": args.chunks, "rows": rows}, open(args.out, "w"), indent=1)


if __name__ == "__main__":
  main()
