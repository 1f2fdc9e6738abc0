"""The planner's confirmation of a plan: path_clearances (16 nearest boxes per chunk of 64 states) against the
minima of every state's exact clearances, values and median times, on the PTDM plans of 10 held-out cuboid problems.
Usage: PYTHONPATH=. python results/tp_breakdown_cpu_s16/confirm_culled.py"""
import time, numpy as np, jax, jax.numpy as jnp
from envgen import heldout
from ptdm_jax import planner as planner_lib, scene as scene_lib, trajectory as traj_lib, clearance
p = planner_lib.Planner(planner_lib.LearnedMethod("ptdm", checkpoint="assets/checkpoints/cuboids"))
full = jax.jit(lambda sc, s: jax.tree.map(jnp.min, jax.vmap(clearance.state_clearances, (None, 0))(sc, s)))
def med(f, n=7):
  ts = []
  for _ in range(n):
    t = time.perf_counter(); jax.block_until_ready(f()); ts.append(time.perf_counter() - t)
  return np.median(ts) * 1e3
for i, pr in enumerate(heldout.heldout_problems("cuboids", 10)):
  batch = scene_lib.pad_and_stack([pr.scene])
  prepared = jax.block_until_ready(p._prepare(batch, np.asarray(pr.start, np.float32)[None], np.asarray(pr.goal, np.float32)[None]))
  r, c = jax.block_until_ready(p.method.solve(prepared))
  tr = jax.tree.map(lambda x: x[0], jax.device_get(p._best(r, c, prepared)))
  scene = scene_lib.index_scene(batch, 0)
  padded = jnp.asarray(traj_lib.pad_to_power_of_two(traj_lib.states_every(tr, 0.01)), jnp.float32)
  a, b = full(scene, padded), p._clearances(scene, padded)
  print(i, len(padded), "full", [f"{float(v):.4f}" for v in a], "culled", [f"{float(v):.4f}" for v in b],
        f"{med(lambda: full(scene, padded)):.1f} ms -> {med(lambda: p._clearances(scene, padded)):.1f} ms", flush=True)
