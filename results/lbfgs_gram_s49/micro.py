"""The L-BFGS direction from one Gram matrix (session 49), against the two-loop recursion of
`trajopt._lbfgs_direction`, alone in a loop as the optimiser runs it.

On a GPU each of the two-loop recursion's 2m + 1 dot products is a kernel of its own, since each depends on the
one before: 17 of the 55-60 kernels of an optimiser iteration (session 49's XLA dump, `../gpu_h200_s49/`). Every
dot product the recursion needs is an entry of [s_1..s_m, y_1..y_m, grad] [y_1..y_m, grad]^T, one reduction over
the variables; the recursion then runs on those scalars (m^2 multiply-adds, which fuse), and the direction is one
weighted sum of the vectors. The same arithmetic, reassociated. The compact form that sessions 37 and 48 tried
(`../lbfgs_compact_s48/`) used matrix products and triangular solves, library calls on a GPU, and was slower.

  PYTHONPATH=. python results/lbfgs_gram_s49/micro.py --out DIR

Each form runs `--iterations` directions in one `fori_loop` (each fed into the next gradient, so they run one after
another), vmapped over `--candidates` candidates of the optimiser's size (119 variables, memory 10, all pairs
stored). Median of 7 timed calls after a compiling one, per iteration; the largest relative difference between the
forms' directions; with `--kernels`, the kernels XLA made of one direction (on a GPU; a CPU reports its fusions).
Writes micro_<device>.json in DIR.
"""

from __future__ import annotations

import argparse
import json
import os
import re

import jax
import jax.numpy as jnp
import numpy as np

from ptdm_jax import benchmarking, trajopt
from results.lbfgs_compact_s48.micro import memory_of_a_quadratic


def gram_direction(grad: jax.Array, s: jax.Array, y: jax.Array, rho: jax.Array) -> jax.Array:
  """-H grad with the same H as `trajopt._lbfgs_direction` (slot 0 the newest pair, unused slots zero: rho 0)."""
  m = s.shape[0]
  vectors, right = jnp.concatenate([s, y, grad[None]]), jnp.concatenate([y, grad[None]])  # (2m + 1, D), (m + 1, D)
  # Every dot product the recursion needs at once, in float32 multiply-adds (no matrix unit, so no
  # reduced-precision products): gram[i, j] = vectors_i . right_j.
  gram = jnp.sum(vectors[:, None, :] * right[None, :, :], axis=-1)
  sy, yy, sg, yg = gram[:m, :m], gram[m:2 * m, :m], gram[:m, m], gram[m:2 * m, m]
  # First loop: alpha_k = rho_k s_k . q_k with q_k = grad - sum_{j<k} alpha_j y_j.
  alphas = []
  for k in range(m):
    alphas.append(rho[k] * (sg[k] - sum((alphas[j] * sy[k, j] for j in range(k)), 0.0)))
  first = jnp.minimum(1.0, 1.0 / jnp.maximum(jnp.sqrt(gram[-1, -1]), 1e-12))
  gamma = jnp.where(rho[0] > 0.0, 1.0 / (rho[0] * yy[0, 0] + 1e-30), first)
  # Second loop, newest last: beta_k = rho_k y_k . r_k with r_k = gamma q + sum_{j>k} (alpha_j - beta_j) s_j and
  # q = grad - sum_j alpha_j y_j.
  betas = [None] * m
  for k in reversed(range(m)):
    yq = yg[k] - sum(alphas[j] * yy[k, j] for j in range(m))
    betas[k] = rho[k] * (gamma * yq + sum(((alphas[j] - betas[j]) * sy[j, k] for j in range(k + 1, m)), 0.0))
  alpha, beta = jnp.stack(alphas), jnp.stack(betas)
  weights = jnp.concatenate([alpha - beta, -gamma * alpha, gamma[None]])  # r = weights . vectors
  return -jnp.sum(weights[:, None] * vectors, axis=0)


def kernels(fn, *args) -> int:
  """Kernels (fusions and library calls) of fn's optimised program."""
  text = jax.jit(fn).lower(*args).compile().as_text()
  entry = text[text.index("ENTRY"):]
  # (an instruction's shape may be a tuple, with spaces in it)
  return len(re.findall(r"^\s*(?:ROOT )?%\S+ = .*? (?:fusion|custom-call|copy)\(", entry[:entry.index("\n}")], re.M))


def main() -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--iterations", type=int, default=200)
  parser.add_argument("--candidates", type=int, default=10)
  parser.add_argument("--kernels", action="store_true")
  parser.add_argument("--out", required=True)
  args = parser.parse_args()
  rng = np.random.default_rng(0)
  s, y, rho = memory_of_a_quadratic(rng, 119, 10)
  grad = rng.normal(size=(args.candidates, 119))
  tile = lambda v: jnp.asarray(np.broadcast_to(v, (args.candidates,) + v.shape), jnp.float32)
  memory = tuple(tile(v) for v in (s, y, rho))
  forms = {"two-loop": trajopt._lbfgs_direction, "gram": gram_direction}
  out = {"device": benchmarking.device_name(), "jax": jax.__version__, "iterations": args.iterations,
         "candidates": args.candidates, "seed": 0}
  directions = {}
  g = jnp.asarray(grad, jnp.float32)
  for name, direction in forms.items():
    step = jax.vmap(direction)

    @jax.jit
    def loop(g, memory=memory, step=step):
      return jax.lax.fori_loop(0, args.iterations, lambda _, g: g + 1e-3 * step(g, *memory), g)

    directions[name] = np.asarray(step(g, *memory))
    jax.block_until_ready(loop(g))
    out[name + "_us_per_iteration"] = round(1e6 * benchmarking.median_seconds(lambda: loop(g), 7) / args.iterations, 2)
    if args.kernels:
      out[name + "_kernels"] = kernels(step, g, *memory)
  d = directions
  out["largest_relative_difference"] = float(np.max(np.abs(d["gram"] - d["two-loop"])) / np.max(np.abs(d["two-loop"])))
  out["ratio_two_loop_over_gram"] = round(out["two-loop_us_per_iteration"] / out["gram_us_per_iteration"], 3)
  print(out)
  os.makedirs(args.out, exist_ok=True)
  with open(os.path.join(args.out, f"micro_{benchmarking.device_tag()}.json"), "w") as f:
    json.dump(out, f, indent=1)
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
