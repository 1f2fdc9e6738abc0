"""Why PTDM fails the held-out problems it failed on session 48's H100 (`../gpu_h100_s48/`), and whether more
rounds solve them: each failed problem planned again here, with 2 rounds (the benchmark's) and with `--attempts`
rounds, strict (the referee on every state of an accepted plan).

  PYTHONPATH=. python results/ptdm_failures_s48/failures.py --family cuboids --out results/ptdm_failures_s48

Writes failures_<family>_<device>.json: per problem, the classical planner's H100 verdict, and each setting's
verdict, reason, rounds used and T.P.
"""

from __future__ import annotations

import argparse
import collections
import json
import os
import sys

import numpy as np
from tqdm import tqdm

from envgen import heldout
from experiments.benchmark import REFEREE_REFUSAL
from ptdm_jax import benchmarking
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib

HERE = os.path.dirname(os.path.abspath(__file__))
ROWS = {"cuboids": ("cuboids1000b", "cuboids1000"), "indoor": ("indoor1000b", "indoor1000")}


def h100_row(folder: str, family: str, method: str) -> dict:
  path = os.path.join(HERE, "..", "gpu_h100_s48", folder, "benchmark_h100.json")
  with open(path) as f:
    return json.load(f)["families"][family][method]


def main() -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--family", default="cuboids", choices=sorted(ROWS))
  parser.add_argument("--attempts", type=int, default=6)
  parser.add_argument("--out", required=True)
  args = parser.parse_args()
  learned_folder, classical_folder = ROWS[args.family]
  ptdm = h100_row(learned_folder, args.family, "ptdm")
  classical = h100_row(classical_folder, args.family, "classical")
  solved = lambda duration: duration is not None and bool(np.isfinite(duration))  # a failure's is NaN
  failed = [i for i, d in enumerate(ptdm["durations"]) if not solved(d)]
  problems = heldout.heldout_problems(args.family, len(ptdm["durations"]))
  chosen = [problems[i] for i in failed]
  capacity = scene_lib.common_capacity([p.scene for p in problems])
  out = {"family": args.family, "planner_seed": 0, "failed_on_h100": len(failed),
         "problems": {p.id: {"classical_h100": solved(classical["durations"][i])} for i, p in zip(failed, chosen)}}
  for attempts in (2, args.attempts):
    planner = planner_lib.Planner("ptdm", family=args.family, attempts=attempts, min_capacity=capacity)
    benchmarking.warm_up(planner, [[p] for p in chosen])
    outputs = [planner.plan([p.scene], [p.start], [p.goal], ids=[p.id])[0]
               for p in tqdm(chosen, desc=f"{attempts} rounds", unit="plan", file=sys.stderr)]
    strict = benchmarking.strict_successes(chosen, outputs, capacity, desc="referee")
    for p, o, s in zip(chosen, outputs, strict):
      out["problems"][p.id][f"{attempts}_rounds"] = {
          "strict": bool(s), "planner": bool(o.success), "reason": o.info.get("failure"),
          "rounds": o.info.get("attempt", 0) + 1, "plan_time_ms": round(o.plan_time_ms, 1)}
    out[f"solved_{attempts}_rounds"] = int(np.sum(strict))
    out[f"reasons_{attempts}_rounds"] = dict(collections.Counter(  # the least bad candidate's checks
        (o.info.get("failure") or REFEREE_REFUSAL).split("; ")[-1] for o, s in zip(outputs, strict) if not s))
    print(attempts, "rounds:", out[f"solved_{attempts}_rounds"], "of", len(chosen), out[f"reasons_{attempts}_rounds"])
  print("wrote", benchmarking.write_result(f"failures_{args.family}", out, args.out))
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
