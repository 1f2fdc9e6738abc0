"""How the optimiser's cost curves along each kind of variable (session 51): the Hessian's diagonal at PTDM's seeds
(the first round's 10 candidates of the first N held-out problems; multipliers 0, the initial penalty), averaged
over each channel's interior control points, as sqrt(mean of the arc and yaw channels' / the channel's): the
factor that would equalise the curvature (Jacobi scaling). Order: arc, yaw, q1..q7, arc_end, log_duration.

  PYTHONPATH=. python results/variable_scale_s51/curvature.py mixed 10
"""

import sys

import jax
import jax.numpy as jnp
import numpy as np
from jax import flatten_util

from envgen import heldout
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib
from ptdm_jax import trajopt

family, num = sys.argv[1], int(sys.argv[2])
problems = heldout.heldout_problems(family, num)
capacity = scene_lib.common_capacity([p.scene for p in problems])
planner = planner_lib.Planner("ptdm", family=family, min_capacity=capacity)
method, config = planner.method, planner.method.config


def diagonal(params, candidate, problem):
  x, unravel = flatten_util.ravel_pytree(params)
  cost = lambda v: trajopt.objective(unravel(v), jnp.zeros(2), jnp.asarray(config.penalty_init), candidate, problem,
                                     config)
  return jnp.diag(jax.hessian(cost)(x))


diagonals = jax.jit(jax.vmap(diagonal, (0, 0, None)))
factors = []
for p in problems:
  batch, _, _ = planner._stack([p.scene], [p.start], [p.goal])
  params, candidates = method._seed(method.model, batch, method.key, np.int32(0))
  first = lambda tree: jax.tree.map(lambda a: a[0], tree)
  d = np.abs(np.asarray(diagonals(first(params), first(candidates), first(batch))))  # (C, D)
  rows = (d.shape[1] - 2) // 9
  per = np.concatenate([d[:, :rows * 9].reshape(len(d), rows, 9).mean(1), d[:, -2:]], 1)
  factors.append(np.sqrt(per[:, :2].mean(1, keepdims=True) / per))
f = np.concatenate(factors)
for name, q in (("median", 50), ("p10", 10), ("p90", 90)):
  print(family, name, np.round(np.percentile(f, q, 0), 2).tolist())
