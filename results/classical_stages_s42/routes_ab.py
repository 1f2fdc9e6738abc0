"""The routes before and after session 42's changes (the descent's steps all at once, 8 relaxation sweeps of a
geodesic field per convergence test): the same seeds, and the time of `route_candidates`.

  PYTHONPATH=. python results/classical_stages_s42/routes_ab.py OLD_CLASSICAL_PY OLD_GEODESIC_PY --num 20 --out DIR

OLD_*_PY are `ptdm_jax/classical.py` and `ptdm_jax/geodesic.py` before the change (`git show
1f993d6:ptdm_jax/classical.py > /tmp/classical_old.py`, the same for geodesic.py). Both are
jitted at batch 1 and compiled on the first problem; on each of the first `num` held-out problems of each family
both are timed in turn (5 calls each, back to back; the median).
"""
import argparse
import importlib.util
import json
import os
import sys

import jax
import numpy as np

from envgen import heldout
from ptdm_jax import classical, planner as planner_lib, scene as scene_lib
from stages import timed  # this folder's


def load(name: str, path: str):
  spec = importlib.util.spec_from_file_location(name, path)
  module = sys.modules[name] = importlib.util.module_from_spec(spec)
  spec.loader.exec_module(module)
  return module


def main():
  parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
  parser.add_argument("old")
  parser.add_argument("old_geodesic")
  parser.add_argument("--num", type=int, default=20)
  parser.add_argument("--families", default="cuboids,mixed,indoor")
  parser.add_argument("--out", default=".")
  args = parser.parse_args()
  old = load("classical_old", args.old)
  old.geodesic = load("geodesic_old", args.old_geodesic)
  variants = {"before": (jax.jit(old.route_candidates, static_argnums=1), old.ClassicalConfig()),
              "after": (jax.jit(classical.route_candidates, static_argnums=1), classical.ClassicalConfig())}
  result = {"device": jax.devices()[0].device_kind, "jax": jax.__version__, "seed": 90210, "families": {}}
  for family in args.families.split(","):
    times, identical = {name: [] for name in variants}, []
    for p in heldout.heldout_problems(family, args.num, 90210):
      problems = planner_lib.prepare_batch(scene_lib.pad_and_stack([p.scene]), np.asarray(p.start, np.float32)[None],
                                           np.asarray(p.goal, np.float32)[None])
      problem = jax.tree.map(lambda x: x[0], problems)
      outs = {name: jax.block_until_ready(f(problem, config)) for name, (f, config) in variants.items()}
      a, b = (outs[name] for name in variants)
      identical.append(bool(np.array_equal(a[2], b[2]) and np.array_equal(a[3].paths, b[3].paths)
                            and np.array_equal(a[3].valid, b[3].valid)))
      for name, (f, config) in variants.items():
        times[name].append(timed(f, problem, config, repeats=5))
    row = {"identical_seeds": int(sum(identical)), "problems": len(identical),
           "route_candidates_ms_median": {name: float(np.median(t)) for name, t in times.items()}}
    result["families"][family] = row
    print(family, row, flush=True)
  os.makedirs(args.out, exist_ok=True)
  with open(os.path.join(args.out, f"routes_ab_{jax.devices()[0].platform}.json"), "w") as f:
    json.dump(result, f, indent=1)


if __name__ == "__main__":
  main()
