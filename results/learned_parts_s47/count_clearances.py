"""How many exact clearance evaluations (`trajopt.exact_clearances`, the costly part of an acceptance test) one
learned query runs, counted with a debug callback inside the evaluation (so only the ones that run count).

  PYTHONPATH=. python results/learned_parts_s47/count_clearances.py --methods ptdm,ptdm-fast --num 6

The first held-out Mixed problem compiles; each later one is planned once and reported. The planner's own
confirmation of the accepted plan is not counted (it uses `clearance`, not this function).
"""

from __future__ import annotations

import argparse
import collections

import jax

from envgen import heldout
from ptdm_jax import benchmarking
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib
from ptdm_jax import trajopt

CALLS = collections.Counter()
_EXACT = trajopt.exact_clearances


def _counted(states, centres, problem, config):
  jax.debug.callback(lambda: CALLS.update(["exact"]))
  return _EXACT(states, centres, problem, config)


def main() -> None:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--methods", default="ptdm,ptdm-fast")
  parser.add_argument("--num", type=int, default=6)
  args = parser.parse_args()
  trajopt.exact_clearances = _counted  # read by `assess_all` when it is traced, so before any planner compiles
  problems = heldout.heldout_problems("mixed", args.num)
  print(f"device: {benchmarking.device_name()}, held-out seed {heldout.HELDOUT_SEED}", flush=True)
  capacity = scene_lib.common_capacity([p.scene for p in problems])
  for method in args.methods.split(","):
    planner = planner_lib.Planner(method, family="mixed", min_capacity=capacity)
    planner.plan([problems[0].scene], [problems[0].start], [problems[0].goal])
    for p in problems[1:]:
      CALLS.clear()
      out = planner.plan([p.scene], [p.start], [p.goal])[0]
      print(f"{method} {p.id}: {out.info['iterations']} iterations, {CALLS['exact']} exact clearance evaluations, "
            f"solved {out.success}", flush=True)


if __name__ == "__main__":
  main()
