"""The working tree's optimiser against another revision's, interleaved problem by problem in one process (this
VM's speed drifts between processes), the order alternating: a learned method on the first N held-out problems,
the planner's verdict. The other revision's `ptdm_jax/trajopt.py` is loaded as a module of its own and swapped in
for the planner's optimiser call before each of its plans; everything else is the working tree's.

  PYTHONPATH=. python results/check_skip_s51/ab.py --base HEAD --num 50 --out DIR [--set NAME=VALUE ...]

`--set` replaces a field of the method's optimiser settings (a Python literal), for both sides: a field the other
revision lacks is ignored there. `--base settings` compares the working tree with its own settings against the
same with `--set` (any method, the classical planner included).

Prints each side's solved count, median T.P. and iterations, the paired ratio of T.P. (working tree over base),
and how many plans differ; writes DIR/ab_<method>_<family>_<num>[_<settings>].json with every (success, T.P. ms,
iterations, duration).
"""

from __future__ import annotations

import argparse
import ast
import dataclasses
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
from ptdm_jax import benchmarking, classical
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


def sides(args, settings: dict, capacity) -> dict:
  """{"base": plan, "tree": plan}, each planning one problem (`compile_all`: all its later work compiled first).
  `--base settings`: two planners of the working tree, with the method's own optimiser settings and with
  `settings`; else one planner with `settings` whose optimiser call is swapped for the other revision's before
  each of its plans."""
  if args.method == "classical":
    own = classical.ClassicalConfig()
    make = lambda config: planner_lib.Planner(planner_lib.ClassicalMethod(dataclasses.replace(own, trajopt=config)),
                                              min_capacity=capacity)
    own_config = own.trajopt
  else:
    make = lambda config: planner_lib.Planner(args.method, family=args.family, min_capacity=capacity,
                                              trajopt_config=config)
    own_config = planner_lib.LEARNED_TRAJOPT

  def one(planner):
    def plan(p, compile_all=False):
      if compile_all:  # every later stage and round and the confirmation, as the benchmark does
        planner.compile_confirmation([p.scene])
        planner.compile_later_work([p.scene], [p.start], [p.goal])
      return planner.plan([p.scene], [p.start], [p.goal])[0]
    return plan
  tree = make(dataclasses.replace(own_config, **settings))
  if args.base == "settings":
    return {"base": one(make(own_config)), "tree": one(tree)}
  if args.method == "classical":
    raise SystemExit("--method classical needs --base settings (its optimiser call is not the planner's to swap)")
  other = module_at(args.base, "ptdm_jax/trajopt.py", "trajopt_base")
  optimisers = {"base": jax.jit(planner_lib.vmap_unless_single(other.optimize, (0, 0, 0, None)), static_argnums=3),
                "tree": planner_lib._optimize_candidates}

  def swapped(side):
    def plan(p, compile_all=False):
      planner_lib._optimize_candidates = optimisers[side]
      return one(tree)(p, compile_all)
    return plan
  return {side: swapped(side) for side in optimisers}


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--base", default="HEAD", help="git revision of the other optimiser, or 'settings'")
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--method", default="ptdm")
  parser.add_argument("--num", type=int, default=50)
  parser.add_argument("--out", default=os.path.dirname(os.path.abspath(__file__)))
  parser.add_argument("--set", action="append", default=[], metavar="NAME=VALUE")
  args = parser.parse_args(argv)
  problems = heldout.heldout_problems(args.family, args.num)
  capacity = scene_lib.common_capacity([p.scene for p in problems])
  settings = {k: ast.literal_eval(v) for k, v in (item.split("=", 1) for item in args.set)}
  plans = sides(args, settings, capacity)
  for plan in plans.values():
    plan(problems[0], compile_all=True)
  rows = {side: [] for side in plans}
  for i, p in enumerate(tqdm(problems, unit="problem", file=sys.stderr)):
    for side in (list(plans) if i % 2 == 0 else list(plans)[::-1]):
      o = plans[side](p)
      rows[side].append((bool(o.success), o.plan_time_ms, o.info["iterations"], o.duration_s))
  summary = {}
  for side, r in rows.items():
    ok, ms, its = (np.array([row[k] for row in r], float) for k in range(3))
    summary[side] = {"solved": int(ok.sum()), "tp_median_ms": float(np.median(ms)), "iterations_median": float(
        np.median(its))}
  ratio = np.array([t[1] for t in rows["tree"]]) / np.array([b[1] for b in rows["base"]])
  same = sum(t[0] == b[0] and t[2] == b[2] and t[3] == b[3] for t, b in zip(rows["tree"], rows["base"]))
  summary["paired_tp_ratio_median"], summary["paired_tp_ratio_mean"] = float(np.median(ratio)), float(ratio.mean())
  summary["same_plans"] = same
  both = [(t[3], b[3]) for t, b in zip(rows["tree"], rows["base"]) if t[0] and b[0]]
  durations = np.array(both, float).reshape(-1, 2)
  summary["duration_ratio_both_solved"] = {"median": float(np.median(durations[:, 0] / durations[:, 1])),
                                           "mean": float(np.mean(durations[:, 0] / durations[:, 1])),
                                           "problems": len(both)}
  print(json.dumps(summary, indent=1), file=sys.stderr)
  result = {"base": args.base, "family": args.family, "method": args.method, "num": args.num, "settings": settings,
            "seed": heldout.HELDOUT_SEED, "summary": summary, "rows": rows}
  name = f"ab_{args.method}_{args.family}_{args.num}" + "".join(f"_{k}" for k in settings)
  print("wrote", benchmarking.write_result(name, result, args.out), file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
