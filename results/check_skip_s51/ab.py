"""The working tree's optimiser against another revision's, interleaved problem by problem in one process (this
VM's speed drifts between processes), the order alternating: a learned method on the first N held-out problems,
the planner's verdict. The other revision's `ptdm_jax/trajopt.py` is loaded as a module of its own and swapped in
for the planner's optimiser call before each of its plans; everything else is the working tree's.

  PYTHONPATH=. python results/check_skip_s51/ab.py --base HEAD --num 50 --out DIR

Prints each side's solved count, median T.P. and iterations, the paired ratio of T.P. (working tree over base),
and how many plans differ; writes DIR/ab_<family>_<num>.json with every (success, T.P. ms, iterations, duration).
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import os
import subprocess
import sys
import tempfile

import jax
import numpy as np
from tqdm import tqdm

from envgen import heldout
from ptdm_jax import benchmarking
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib


def module_at(revision: str, path: str, name: str):
  """The file `path` as it is at git `revision`, imported as module `name`."""
  source = subprocess.run(["git", "show", f"{revision}:{path}"], check=True, capture_output=True, text=True).stdout
  folder = tempfile.mkdtemp()
  with open(os.path.join(folder, name + ".py"), "w") as f:
    f.write(source)
  spec = importlib.util.spec_from_file_location(name, os.path.join(folder, name + ".py"))
  module = sys.modules[name] = importlib.util.module_from_spec(spec)  # dataclasses look their module up there
  spec.loader.exec_module(module)
  return module


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--base", default="HEAD", help="git revision of the other optimiser")
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--method", default="ptdm")
  parser.add_argument("--num", type=int, default=50)
  parser.add_argument("--out", default=os.path.dirname(os.path.abspath(__file__)))
  args = parser.parse_args(argv)
  base = module_at(args.base, "ptdm_jax/trajopt.py", "trajopt_base")
  optimisers = {"base": jax.jit(planner_lib.vmap_unless_single(base.optimize, (0, 0, 0, None)), static_argnums=3),
                "tree": planner_lib._optimize_candidates}
  problems = heldout.heldout_problems(args.family, args.num)
  capacity = scene_lib.common_capacity([p.scene for p in problems])
  planner = planner_lib.Planner(args.method, family=args.family, min_capacity=capacity)

  def plan(side, p):
    planner_lib._optimize_candidates = optimisers[side]
    return planner.plan([p.scene], [p.start], [p.goal])[0]

  for side in optimisers:  # compiles
    plan(side, problems[0])
  rows = {side: [] for side in optimisers}
  for i, p in enumerate(tqdm(problems, unit="problem", file=sys.stderr)):
    for side in (list(optimisers) if i % 2 == 0 else list(optimisers)[::-1]):
      o = plan(side, p)
      rows[side].append((bool(o.success), o.plan_time_ms, o.info["iterations"], o.duration_s))
  planner_lib._optimize_candidates = optimisers["tree"]
  summary = {}
  for side, r in rows.items():
    ok, ms, its = (np.array([row[k] for row in r], float) for k in range(3))
    summary[side] = {"solved": int(ok.sum()), "tp_median_ms": float(np.median(ms)), "iterations_median": float(
        np.median(its))}
  ratio = np.array([t[1] for t in rows["tree"]]) / np.array([b[1] for b in rows["base"]])
  same = sum(t[0] == b[0] and t[2] == b[2] and t[3] == b[3] for t, b in zip(rows["tree"], rows["base"]))
  summary["paired_tp_ratio_median"], summary["paired_tp_ratio_mean"] = float(np.median(ratio)), float(ratio.mean())
  summary["same_plans"] = same
  print(json.dumps(summary, indent=1), file=sys.stderr)
  result = {"base": args.base, "family": args.family, "method": args.method, "num": args.num,
            "seed": heldout.HELDOUT_SEED, "summary": summary, "rows": rows}
  print("wrote", benchmarking.write_result(f"ab_{args.family}_{args.num}", result, args.out), file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
