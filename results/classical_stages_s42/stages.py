"""Where a classical query's time goes at batch 1: the routes (two geodesic fields, six descents), the optimiser,
and the planner's confirmation and host work around them. Runs on any device.

  PYTHONPATH=. python results/classical_stages_s42/stages.py --family mixed --num 20 --out DIR

Each stage is its own jitted program, compiled on the first problem, then timed (median of 3) on each of the
first `num` held-out problems; the planner's T.P. is `Planner.plan`'s own `plan_time_ms`.
"""
import argparse
import json
import os
import time

import jax
import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, classical, geodesic, planner as planner_lib, scene as scene_lib, sdf as sdf_lib
from ptdm_jax import trajopt

CONFIG = classical.ClassicalConfig()


def fields(problem):
  """The routes' two geodesic fields alone, as `classical.base_paths` makes them."""
  grid = sdf_lib.passage_grid(problem.base_grid, problem.scene, CONFIG.trajopt.robot)
  start, goal = geodesic.cell_of(grid, problem.start[:2]), geodesic.cell_of(grid, problem.goal[:2])
  free = grid.values >= CONFIG.trajopt.robot.base_radius
  free = free.at[start[0], start[1]].set(True).at[goal[0], goal[1]].set(True)
  return geodesic.geodesic_distance(free, start), geodesic.geodesic_distance(free, goal)


def timed(f, *args, repeats: int = 3) -> float:
  """Median wall ms of f(*args) after one untimed call."""
  jax.block_until_ready(f(*args))
  times = []
  for _ in range(repeats):
    begin = time.perf_counter()
    jax.block_until_ready(f(*args))
    times.append(1e3 * (time.perf_counter() - begin))
  return float(np.median(times))


def main():
  parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--num", type=int, default=20)
  parser.add_argument("--out", default=".")
  args = parser.parse_args()
  stages = {
      "geodesic fields": jax.jit(fields),
      "routes and candidates": jax.jit(classical.route_candidates, static_argnums=1),
      "optimiser": jax.jit(trajopt.optimize, static_argnums=3),
      "classical.plan": jax.jit(classical.plan, static_argnums=1)}
  planner = planner_lib.Planner("classical")
  rows = {name: [] for name in [*stages, "Planner.plan (T.P.)", "iterations"]}
  for i, p in enumerate(heldout.heldout_problems(args.family, args.num, 90210)):
    problems = planner_lib.prepare_batch(scene_lib.pad_and_stack([p.scene]), np.asarray(p.start, np.float32)[None],
                                         np.asarray(p.goal, np.float32)[None])
    problem = jax.tree.map(lambda x: x[0], problems)
    params, candidates, _, _ = stages["routes and candidates"](problem, CONFIG)
    rows["geodesic fields"].append(timed(stages["geodesic fields"], problem))
    rows["routes and candidates"].append(timed(stages["routes and candidates"], problem, CONFIG))
    rows["optimiser"].append(timed(stages["optimiser"], problem, params, candidates, CONFIG.trajopt))
    rows["classical.plan"].append(timed(stages["classical.plan"], problem, CONFIG))
    outs = [planner.plan([p.scene], [p.start], [p.goal])[0] for _ in range(4)]  # the first may compile
    rows["Planner.plan (T.P.)"].append(float(np.median([o.plan_time_ms for o in outs[1:]])))
    rows["iterations"].append(outs[-1].info["iterations"])
    print(i, {name: round(r[-1], 1) for name, r in rows.items()}, flush=True)
  device = jax.devices()[0].device_kind
  summary = {name: float(np.median(r)) for name, r in rows.items()}
  for name, value in summary.items():
    print(f"{name:24s} median {value:8.1f}" + (" ms" if name != "iterations" else ""))
  os.makedirs(args.out, exist_ok=True)
  with open(os.path.join(args.out, f"stages_{args.family}_{benchmarking.device_tag()}.json"), "w") as f:
    json.dump({"device": device, "jax": jax.__version__, "seed": 90210, "family": args.family,
               "commit": os.environ.get("PTDM_JAX_COMMIT", "unknown"), "median_ms": summary, "rows": rows}, f, indent=1)


if __name__ == "__main__":
  main()
