"""PTDM post-processing with near-perfect seeds (expert path + smooth noise), CPU timing per problem."""
import sys, time, json, dataclasses
import numpy as np, jax, jax.numpy as jnp
from ptdm_jax import data as data_lib, planner as planner_lib, learned, classical, trajopt
shard = data_lib.load_dataset(sys.argv[1]); settings = json.loads(sys.argv[2]); num = int(sys.argv[3]); K = int(sys.argv[4])
rng = np.random.default_rng(0)
def plan_one(problem, paths, config):
  seeds = jnp.concatenate([jax.vmap(learned.prune, (0, None))(paths, s) for s in (0.5, 0.2)])
  seeds = seeds.at[:, 0].set(problem.start).at[:, -1].set(problem.goal)
  yaw, reverse = jax.vmap(classical.headings, (0, None, None))(seeds[..., :2], problem.start[2], problem.goal[2])
  params, cands = jax.vmap(trajopt.initial_guess, (0, None, None, 0))(seeds.at[..., 2].set(yaw), problem, config, reverse)
  r = trajopt.optimize(problem, params, cands, config)
  return r.success, r.iterations, r.assessment.duration[r.best]
prep = jax.jit(planner_lib.prepare)
for s in settings:
  config = dataclasses.replace(planner_lib.LEARNED_TRAJOPT, **s)
  f = jax.jit(plan_one, static_argnums=2)
  rows = []
  for i in range(num):
    scene = jax.tree.map(lambda x: jnp.asarray(x[i]), shard.scenes)
    problem = jax.block_until_ready(prep(scene, jnp.asarray(shard.start[i]), jnp.asarray(shard.goal[i])))
    base = shard.path[i]
    t = np.linspace(0, 1, 64)[:, None]
    noise = [np.zeros((64, 10))] + [0.15 * np.sin(np.pi * t * rng.integers(1, 4)) * rng.normal(size=(1, 10)) * (np.arange(10) < 2) for _ in range(K - 1)]
    paths = jnp.asarray(base[None] + np.stack(noise), jnp.float32)
    if i == 0: jax.block_until_ready(f(problem, paths, config))
    t0 = time.perf_counter(); out = jax.block_until_ready(f(problem, paths, config)); dt = time.perf_counter() - t0
    rows.append((bool(out[0]), int(out[1]), float(out[2]), dt * 1e3, float(shard.duration[i])))
  ok = [r for r in rows if r[0]]
  print(json.dumps({"setting": s, "S": len(ok) / len(rows), "ms_median": float(np.median([r[3] for r in rows])),
                    "iters_median": float(np.median([r[1] for r in rows])),
                    "dur_ratio": float(np.mean([r[2] / r[4] for r in ok])) if ok else None}), flush=True)
