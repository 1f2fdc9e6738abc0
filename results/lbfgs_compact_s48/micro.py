"""The L-BFGS direction alone, inside a loop as the optimiser runs it (session 48): the compact form of Byrd,
Nocedal and Schnabel (1994), a few matrix products and two 10 x 10 triangular solves, against the two-loop
recursion (`trajopt._two_loop_direction` since session 50; 20 dependent dot products, each a GPU kernel of its
own). The compact form was tried in trajopt.py and reverted (README.md has why); `--baseline` takes another
trajopt.py for the two-loop side (the GPU call's: commit 8c6681a's, the one before the trial).

  PYTHONPATH=. python results/lbfgs_compact_s48/micro.py --out DIR

Each form runs `--iterations` directions in one `fori_loop` (each fed back into the next gradient, so they run one
after another, as an optimiser's do), vmapped over `--candidates` candidates of the optimiser's size (119
variables, memory 10, all pairs stored). Median of 7 timed calls after a compiling one, per iteration; and the
largest relative difference between the two forms' directions. Writes micro_<device>.json in DIR.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import sys

import jax
import jax.numpy as jnp
import numpy as np

from ptdm_jax import benchmarking, geometry, trajopt


def compact_direction(grad: jax.Array, s: jax.Array, y: jax.Array, rho: jax.Array) -> jax.Array:
  """-H grad with the same H as `trajopt._lbfgs_direction` (slot 0 the newest pair, unused slots zero)."""
  used = rho > 0.0
  sy = geometry.matmul(s, y.T)  # sy[i, j] = s_i . y_j
  # R of the compact form: s_i . y_j where pair i is no newer than pair j; unused slots get a unit diagonal.
  r = jnp.tril(sy) * (used[:, None] & used[None, :]) + jnp.diag(jnp.where(used, 0.0, 1.0))
  memory = rho.shape[0]
  projected = geometry.matmul(jnp.concatenate([s, y]), grad)
  yy = geometry.matmul(y, y.T)
  first = jnp.minimum(1.0, 1.0 / jnp.maximum(jnp.linalg.norm(grad), 1e-12))
  gamma = jnp.where(used[0], sy[0, 0] / (yy[0, 0] + 1e-30), first)
  q = jax.scipy.linalg.solve_triangular(r, projected[:memory], lower=True)
  p = jax.scipy.linalg.solve_triangular(
      r.T, jnp.where(used, jnp.diag(sy), 0.0) * q + gamma * (geometry.matmul(yy, q) - projected[memory:]), lower=False)
  return -(gamma * grad + geometry.matmul(p, s) - gamma * geometry.matmul(q, y))


def load(path: str):
  spec = importlib.util.spec_from_file_location("baseline_trajopt", path)
  module = importlib.util.module_from_spec(spec)
  sys.modules[spec.name] = module  # its dataclasses look their module up
  spec.loader.exec_module(module)
  return module


def memory_of_a_quadratic(rng, dim: int, pairs: int):
  """Curvature pairs (slot 0 newest) of a random convex quadratic, as the optimiser stores them."""
  a = rng.normal(size=(dim, dim))
  hessian = a @ a.T / dim + np.eye(dim)
  s = rng.normal(size=(pairs, dim))
  y = s @ hessian
  return s, y, 1.0 / np.sum(s * y, axis=1)


def time_direction(direction, grad, memory, iterations: int) -> tuple[np.ndarray, float]:
  """The direction of each candidate (vmapped), and the median us an iteration of `iterations` of them chained in
  one fori_loop (each fed into the next gradient, so they run one after another), after a compiling call."""
  step = jax.vmap(direction)
  loop = jax.jit(lambda g: jax.lax.fori_loop(0, iterations, lambda _, g: g + 1e-3 * step(g, *memory), g))
  g = jnp.asarray(grad, jnp.float32)
  jax.block_until_ready(loop(g))
  return np.asarray(step(g, *memory)), round(1e6 * benchmarking.median_seconds(lambda: loop(g), 7) / iterations, 2)


def main() -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--baseline",
                      help="an older trajopt.py whose _lbfgs_direction is the two-loop form (default: ours)")
  parser.add_argument("--iterations", type=int, default=200)
  parser.add_argument("--candidates", type=int, default=10)
  parser.add_argument("--out", required=True)
  args = parser.parse_args()
  rng = np.random.default_rng(0)
  s, y, rho = memory_of_a_quadratic(rng, 119, 10)
  grad = rng.normal(size=(args.candidates, 119))
  tile = lambda v: jnp.asarray(np.broadcast_to(v, (args.candidates,) + v.shape), jnp.float32)
  memory = tuple(tile(v) for v in (s, y, rho))
  two_loop = load(args.baseline)._lbfgs_direction if args.baseline else trajopt._two_loop_direction
  forms = {"two-loop": two_loop, "compact": compact_direction}
  out = {"device": benchmarking.device_name(), "iterations": args.iterations, "candidates": args.candidates}
  directions = {}
  for name, direction in forms.items():
    directions[name], out[name + "_us_per_iteration"] = time_direction(direction, grad, memory, args.iterations)
  d = directions
  difference = np.max(np.abs(d["compact"] - d["two-loop"])) / np.max(np.abs(d["two-loop"]))
  out["largest_relative_difference"] = float(difference)
  out["ratio_two_loop_over_compact"] = round(out["two-loop_us_per_iteration"] / out["compact_us_per_iteration"], 3)
  print(out)
  os.makedirs(args.out, exist_ok=True)
  with open(os.path.join(args.out, f"micro_{benchmarking.device_tag()}.json"), "w") as f:
    json.dump(out, f, indent=1)
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
