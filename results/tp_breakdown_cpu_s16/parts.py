"""Where the screened CPU solve spends its time (session 16): the parts of one optimiser iteration and of one
check (goal projection + acceptance test), timed alone at 10 and 2 candidates, against whole solves.
Usage: PYTHONPATH=. python results/tp_breakdown_cpu_s16/parts.py MODEL_DIR NUM_PROBLEMS"""
import sys, time
import jax, jax.numpy as jnp, numpy as np
from envgen import heldout
from ptdm_jax import classical, learned, planner as planner_lib, scene as scene_lib, trajectory, trajopt

ckpt, n = sys.argv[1], int(sys.argv[2])
p = planner_lib.Planner(planner_lib.LearnedMethod("ptdm", checkpoint=ckpt))
m, cfg = p.method, p.method.config


def timeit(f, *a, reps=30):
  f = jax.jit(f); jax.block_until_ready(f(*a)); ts = []
  for _ in range(reps):
    t = time.perf_counter(); jax.block_until_ready(f(*a)); ts.append(time.perf_counter() - t)
  return float(np.median(ts))


rows = []
for i, pr in enumerate(heldout.heldout_problems("cuboids", n)):
  problems = p._prepare(scene_lib.pad_and_stack([pr.scene]), np.asarray(pr.start, np.float32)[None],
                        np.asarray(pr.goal, np.float32)[None])
  problem = jax.tree.map(lambda x: x[0], problems)
  paths = m.sample_paths(problems, m.num_samples)[0]
  seeds = jnp.concatenate([jax.vmap(learned.prune, (0, None))(paths, s) for s in m.spacings])
  seeds = seeds.at[:, 0].set(problem.start).at[:, -1].set(problem.goal)
  yaw, rev = jax.vmap(classical.headings, (0, None, None))(seeds[..., :2], problem.start[2], problem.goal[2])
  params, cands = jax.vmap(trajopt.initial_guess, (0, None, None, 0))(seeds.at[..., 2].set(yaw), problem, cfg, rev)
  x = jax.vmap(lambda q: jax.flatten_util.ravel_pytree(q)[0])(params)
  _, unravel = jax.flatten_util.ravel_pytree(jax.tree.map(lambda a: a[0], params))
  unravel_all = jax.vmap(unravel)
  row = {}
  for c in (10, 2):
    xc, cc = x[:c], jax.tree.map(lambda a: a[:c], cands)
    mult, pen = jnp.zeros((c, 2)), jnp.full((c,), 1e3)
    vg = lambda x, cc: jax.vmap(lambda v, mu, pe, k: jax.value_and_grad(
        lambda w: trajopt.objective(unravel(w), mu, pe, k, problem, cfg))(v))(x, mult, pen, cc)
    row[f"value_grad_{c}"] = timeit(vg, xc, cc)
    samples = cfg.num_pieces * cfg.check_samples_per_piece
    resid = lambda v, k: trajopt.build_trajectory(unravel(v), k, problem)
    def project(x, cc):
      def one(v, k):
        r = lambda w: trajectory.final_xy(resid(w, k), samples) - problem.goal[:2]
        for _ in range(cfg.goal_projection_steps):
          rv, jac = r(v), jax.jacrev(r)(v)
          v = v - jac.T @ jnp.linalg.solve(jac @ jac.T + 1e-9 * jnp.eye(2), rv)
        return v
      return jax.vmap(one)(x, cc)
    row[f"project_{c}"] = timeit(project, xc, cc)
    row[f"assess_no_scene_{c}"] = timeit(lambda x, cc: jax.vmap(trajopt.assess_without_scene, (0, 0, None, None))(
        unravel_all(x), cc, problem, cfg)[0], xc, cc)
    def full_assess(x, cc):
      partial, states, centres = jax.vmap(trajopt.assess_without_scene, (0, 0, None, None))(unravel_all(x), cc,
                                                                                             problem, cfg)
      return jax.vmap(trajopt.exact_clearances, (0, 0, None, None))(states, centres, problem, cfg)
    row[f"assess_with_scene_{c}"] = timeit(full_assess, xc, cc)
  t = []
  for _ in range(3):
    b = time.perf_counter(); result, _ = jax.block_until_ready(m.solve(problems)); t.append(time.perf_counter() - b)
  row["solve"] = float(np.median(t)); row["iterations"] = int(np.asarray(result.iterations).ravel()[0])
  rows.append(row)
  print(i, {k: (f"{v * 1e3:.2f} ms" if k != "iterations" else v) for k, v in row.items()}, flush=True)
print("median", {k: float(np.median([r[k] for r in rows])) * (1e3 if k != "iterations" else 1) for k in rows[0]})
