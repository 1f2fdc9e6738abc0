"""The L-BFGS direction from one Gram matrix (session 49; since session 50 `trajopt._gram_direction`, a GPU's
form), against the two-loop recursion (`trajopt._two_loop_direction`, a CPU's), alone in a loop as the optimiser
runs it.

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
from results.lbfgs_compact_s48.micro import memory_of_a_quadratic, time_direction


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
  forms = {"two-loop": trajopt._two_loop_direction, "gram": trajopt._gram_direction}
  out = {"device": benchmarking.device_name(), "jax": jax.__version__, "iterations": args.iterations,
         "candidates": args.candidates, "seed": 0}
  directions = {}
  for name, direction in forms.items():
    directions[name], out[name + "_us_per_iteration"] = time_direction(direction, grad, memory, args.iterations)
    if args.kernels:
      out[name + "_kernels"] = kernels(jax.vmap(direction), jnp.asarray(grad, jnp.float32), *memory)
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
