"""Interleaved A/B of the grid lookup (weights' products vs nested lerps) on PTDM's solve, one process: this VM's
timings drift by tens of percent between runs, so the two alternate problem by problem.
Usage: PYTHONPATH=. python ab_lookup.py MODEL_DIR 20"""
import sys, time, numpy as np, jax, jax.numpy as jnp
from envgen import heldout
from ptdm_jax import planner as planner_lib, scene as scene_lib, sdf as sdf_lib

def lookup_products(grid, point):  # the lookup before commit b9fe2b3
  dims = grid.values.ndim
  shape = jnp.asarray(grid.values.shape)
  index = jnp.clip((point - grid.origin) / grid.resolution, 0.0, shape - 1.0)
  lower = jnp.clip(jnp.floor(index), 0, shape - 2).astype(jnp.int32)
  frac = index - lower
  corners = jnp.asarray(sdf_lib._CORNERS[dims])
  weights = jnp.prod(jnp.where(corners == 1, frac, 1.0 - frac), axis=-1)
  strides = jnp.asarray(np.cumprod((1,) + grid.values.shape[:0:-1])[::-1].copy(), jnp.int32)
  flat = jnp.sum((lower + corners) * strides, axis=-1)
  return jnp.dot(weights, grid.values.reshape(-1)[flat])

ckpt, n = sys.argv[1], int(sys.argv[2])
probs = heldout.heldout_problems("cuboids", n)
variants = {"lerps": sdf_lib.lookup, "products": lookup_products}
planners = {name: planner_lib.Planner(planner_lib.LearnedMethod("ptdm", checkpoint=ckpt)) for name in variants}
times = {name: [] for name in variants}
for i, pr in enumerate(probs):
  batch = scene_lib.pad_and_stack([pr.scene])
  problems = None
  for rep in range(2):  # the first round compiles (a new capacity bucket traces with the lookup set here)
    for name, p in planners.items():
      sdf_lib.lookup = variants[name]
      problems = jax.block_until_ready(p._prepare(batch, np.asarray(pr.start, np.float32)[None],
                                                  np.asarray(pr.goal, np.float32)[None]))
      t = time.perf_counter(); result, _ = jax.block_until_ready(p.method.solve(problems))
      if rep == 1:
        times[name].append((time.perf_counter() - t, bool(np.asarray(result.success).ravel()[0])))
  print(i, {k: f"{v[-1][0] * 1e3:.0f} ms {v[-1][1]}" for k, v in times.items()}, flush=True)
for name, v in times.items():
  a = np.array(v, float)
  print(f"{name}: median solve {np.median(a[:, 0]) * 1e3:.0f} ms, verdict S.R. {a[:, 1].mean():.2f}")
ratio = np.array([a[0] / b[0] for a, b in zip(times["products"], times["lerps"])])
print(f"per-problem ratio products/lerps: median {np.median(ratio):.2f}")
