"""Cost of one optimiser evaluation (value + gradient, 10 candidates x 96 samples) and of its parts, each part
replaced by a trivial stand-in in turn. Usage: PYTHONPATH=. python prof4.py MODEL_DIR"""
import time, sys, numpy as np, jax, jax.numpy as jnp
from envgen import heldout
from ptdm_jax import planner as planner_lib, scene as scene_lib, trajopt, learned, classical
ckpt = sys.argv[1]
p = planner_lib.Planner(planner_lib.LearnedMethod("ptdm", checkpoint=ckpt, spacings=(0.5, 0.2)))
m = p.method; cfg = m.config
pr = heldout.heldout_problems("cuboids", 2)[1]
problems = p._prepare(scene_lib.pad_and_stack([pr.scene]), np.asarray(pr.start, np.float32)[None], np.asarray(pr.goal, np.float32)[None])
problem = jax.tree.map(lambda x: x[0], problems)
paths = m.sample_paths(problems, 5)[0]
seeds = jnp.concatenate([jax.vmap(learned.prune, (0, None))(paths, s) for s in (0.5, 0.2)])
seeds = seeds.at[:, 0].set(problem.start).at[:, -1].set(problem.goal)
yaw, rev = jax.vmap(classical.headings, (0, None, None))(seeds[..., :2], problem.start[2], problem.goal[2])
params, cands = jax.vmap(trajopt.initial_guess, (0, None, None, 0))(seeds.at[..., 2].set(yaw), problem, cfg, rev)
x = jax.vmap(lambda q: jax.flatten_util.ravel_pytree(q)[0])(params)
_, unravel = jax.flatten_util.ravel_pytree(jax.tree.map(lambda a: a[0], params))
mult = jnp.zeros((10, 2)); pen = jnp.full((10,), 1e3)
def timeit(name, f, *a):
  f = jax.jit(f); jax.block_until_ready(f(*a)); ts = []
  for _ in range(50):
    t = time.perf_counter(); jax.block_until_ready(f(*a)); ts.append(time.perf_counter() - t)
  print(f"{name}: {np.median(ts)*1e3:.3f} ms")
from ptdm_jax import sdf as sdf_lib, robot as robot_lib
def vgk():
  return lambda x: jax.vmap(lambda v, mu, pe, c: jax.value_and_grad(lambda w: trajopt.objective(unravel(w), mu, pe, c, problem, cfg))(v))(x, mult, pen, cands)
timeit("baseline value+grad x10", vgk(), x)
orig_lookup = sdf_lib.lookup_many
sdf_lib.lookup_many = lambda grid, pts: jnp.sum(jnp.sin(pts), -1)
timeit("grids -> sin", vgk(), x)
sdf_lib.lookup_many = orig_lookup
orig_self = robot_lib.self_clearances_of
robot_lib.self_clearances_of = lambda c, s, r=robot_lib.DDMOMA: (jnp.zeros((55,)) + c[0, 0], jnp.zeros((9,)) + c[3, 2])
timeit("self -> zeros", vgk(), x)
sdf_lib.lookup_many = lambda grid, pts: jnp.sum(jnp.sin(pts), -1)
timeit("both", vgk(), x)
orig_fk = robot_lib.sphere_centres
robot_lib.sphere_centres = lambda s, r=robot_lib.DDMOMA: jnp.tile(s[None, :3], (12, 1)) * jnp.arange(12.0)[:, None]
timeit("both + FK -> trivial", vgk(), x)
