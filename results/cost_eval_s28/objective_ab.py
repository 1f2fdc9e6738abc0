import time, jax, jax.numpy as jnp, numpy as np
from envgen import heldout
from ptdm_jax import planner as planner_lib, scene as scene_lib, trajopt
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
vg = jax.vmap(lambda x, c: jax.value_and_grad(lambda v: trajopt.objective(unravel(v), jnp.zeros(2), jnp.asarray(1e3), c, one, cfg))(x))
f = jax.jit(lambda x: jax.lax.fori_loop(0, 200, lambda i, x: x - 1e-9 * vg(x, cs)[1], x))
f(x0).block_until_ready(); ts = []
for _ in range(15):
  t = time.perf_counter(); f(x0).block_until_ready(); ts.append(time.perf_counter() - t)
v, g = vg(x0, cs)
print("objective", round(1e6 * np.median(ts) / 200, 1), "us per evaluation of 2", float(v[0]), float(jnp.abs(g).sum()))
opt = lambda: jax.block_until_ready(planner_lib._optimize_candidates(problems, params, cands, cfg))
r = opt(); ts = []
for _ in range(7):
  t = time.perf_counter(); opt(); ts.append(time.perf_counter() - t)
print("optimize", round(1e3 * np.median(ts), 1), "ms", int(r.iterations[0]), float(r.assessment.duration[0, r.best[0]]))
