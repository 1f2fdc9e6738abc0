"""The cost's value and gradient on this CPU, part by part (each row adds a part; XLA drops what a row does not
use, so differences are approximate): 2 candidates of held-out Cuboids problem 2, shipped model, 200 evaluations.

  python results/optimizer_trace_s28/cost_parts.py
"""
import time, jax, jax.numpy as jnp, numpy as np
from envgen import heldout
from ptdm_jax import planner as planner_lib, scene as scene_lib, trajopt, trajectory as traj_lib, robot as robot_lib, sdf as sdf_lib
planner = planner_lib.Planner("ptdm", checkpoint=planner_lib.shipped_checkpoint("ptdm", "cuboids"), num_samples=5)
m = planner.method; cfg = m.config
p = heldout.heldout_problems("cuboids", 3)[2]
batch = scene_lib.pad_and_stack([p.scene])
problems = planner_lib.prepare_batch(batch, p.start[None].astype(np.float32), p.goal[None].astype(np.float32))
params, cands = m._seed(m.model, problems, m.key, jnp.int32(0))
one = jax.tree.map(lambda a: a[0], problems)
pick = lambda t: jax.tree.map(lambda a: a[0, :2], t)
x0 = jax.vmap(lambda q: jax.flatten_util.ravel_pytree(q)[0])(pick(params))
_, unravel = jax.flatten_util.ravel_pytree(jax.tree.map(lambda a: a[0, 0], params))
cs = pick(cands)
K = cfg.num_pieces * cfg.samples_per_piece
def parts(v, c, which):
  traj = trajopt.build_trajectory(unravel(v), c, one)
  s = traj_lib.sample_uniform(traj, K)
  out = jnp.sum(s.states) * 1e-3 + jnp.sum(s.vel) * 1e-3
  if which >= 1:
    centres = jax.vmap(robot_lib.sphere_centres)(s.states); out += jnp.sum(centres) * 1e-3
  if which >= 2:
    g, ch = jax.vmap(robot_lib.self_clearances_of)(centres, s.states); out += jnp.sum(g) + jnp.sum(ch)
  if which >= 3:
    out += jnp.sum(sdf_lib.lookup_many(one.sdf_grid, centres)) + jnp.sum(sdf_lib.lookup_many(one.base_grid, s.states[:, :2]))
  if which >= 4:
    out = trajopt.objective(unravel(v), jnp.zeros(2), jnp.asarray(1e3), c, one, cfg)
  return out
for which, name in enumerate(["build+sample", "+fk", "+self", "+sdf", "objective"]):
  vg = jax.vmap(lambda x, c: jax.value_and_grad(lambda v: parts(v, c, which))(x))
  f = jax.jit(lambda x: jax.lax.fori_loop(0, 200, lambda i, x: x - 1e-9 * vg(x, cs)[1], x))
  f(x0).block_until_ready(); ts = []
  for _ in range(5):
    t = time.perf_counter(); f(x0).block_until_ready(); ts.append(time.perf_counter() - t)
  print(name, round(1e6 * np.median(ts) / 200, 1), "us per evaluation of 2")
