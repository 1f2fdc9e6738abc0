"""PTDM with the classical planner's route seeds as extra candidates in its one optimiser call (an experiment, not a
method of the planner): the network's 10 pruned samples plus the classical planner's routes x arm profiles, all
screened together. FAMILY's shipped model, 5 samples, ROUNDS rounds, batch 1, held-out problems IDS (`all`: 0-99).

  python results/hybrid_seeds_s37/hybrid.py ROUNDS 10,12,18 [FAMILY, default mixed] > OUT.json
"""
import json
import sys

import jax
import jax.numpy as jnp
import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, classical, planner as planner_lib, scene as scene_lib, sdf as sdf_lib, trajopt

rounds, family = int(sys.argv[1]), sys.argv[3] if len(sys.argv) > 3 else "mixed"
ids = range(100) if sys.argv[2] == "all" else [int(i) for i in sys.argv[2].split(",")]
problems = heldout.heldout_problems(family, 100)
cap = scene_lib.common_capacity([p.scene for p in problems], (1, 1, 1))
planner = planner_lib.Planner("ptdm", min_capacity=cap, family=family, num_samples=5, attempts=rounds,
                              checkpoint=planner_lib.shipped_checkpoint("ptdm", family))
method, routing = planner.method, classical.ClassicalConfig()


def route_candidates(problem: trajopt.PlanningProblem):
  """The classical planner's seeds (every route with every arm profile), as the optimiser's variables."""
  robot = method.config.robot
  routes = classical.base_paths(sdf_lib.passage_grid(problem.base_grid, problem.scene, robot), problem.start[:2],
                                problem.goal[:2], routing, robot)
  arms = jnp.stack([classical.arm_profile(a, problem.start[3:], problem.goal[3:], routing.path_points, robot)
                    for a in routing.arm_seeds])
  yaw, reverse = jax.vmap(classical.headings, (0, None, None))(routes.paths, problem.start[2], problem.goal[2])
  n_routes, n_arms = routes.paths.shape[0], arms.shape[0]
  seeds = jnp.concatenate([jnp.repeat(routes.paths, n_arms, 0), jnp.repeat(yaw, n_arms, 0)[..., None],
                           jnp.tile(arms, (n_routes, 1, 1))], axis=-1)
  params, candidates = jax.vmap(trajopt.initial_guess, (0, None, None, 0))(seeds, problem, method.config,
                                                                          jnp.repeat(reverse, n_arms))
  return params, candidates.replace(active=jnp.repeat(routes.valid, n_arms))


def hybrid_seed(model, problem, key, first):
  network = method._seed_one(model, problem, key, first)
  return jax.tree.map(lambda a, b: jnp.concatenate([a, b]), network, route_candidates(problem))


method._seed = jax.jit(planner_lib.vmap_unless_single(hybrid_seed, (None, 0, None, None)))
rows = []
for i in ids:
  p = problems[i]
  out = planner.plan([p.scene], [p.start], [p.goal], ids=[p.id])[0]
  rows.append({"i": i, "success": bool(out.success), "round": out.info.get("attempt", 0) + 1 if out.success else None,
               "duration_s": out.duration_s if out.success else None, "plan_ms": out.plan_time_ms,
               "iterations": out.info["iterations"]})
  print(json.dumps(rows[-1]), file=sys.stderr, flush=True)
print(json.dumps({"device": benchmarking.device_name(), "commit": benchmarking._source_commit(),
                  "seed": heldout.HELDOUT_SEED, "family": family, "rounds": rounds, "solved": sum(r["success"] for r in rows),
                  "of": len(rows), "failed": [r["i"] for r in rows if not r["success"]],
                  "plan_ms_median": float(np.median([r["plan_ms"] for r in rows[1:]])), "rows": rows}))
