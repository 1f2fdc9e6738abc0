"""How many optimiser iterations the classical planner needs: stop rules against S.R., T.D. and iterations.

  PYTHONPATH=. python results/classical_stop_s42/sweep.py --family mixed --num 40 --out results/classical_stop_s42

On a GPU at batch 1 an iteration costs about the same whatever the number of candidates (~0.3-0.5 ms on an H100 or
H200), so the classical planner's T.P. there is its iteration count: 30 ms needs ~60-100 of them, against ~180-285
with the default stop rule. Each variant is a Planner of its own, compiled on a warm-up problem; the problems are then
planned interleaved (one problem, every variant), batch 1, one round, the planner's verdict (exact confirmation).
"""
import argparse
import dataclasses
import json
import os
import time

import jax
import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, classical, planner as planner_lib, trajopt

DEFAULT = trajopt.TrajOptConfig()
VARIANTS = {
    "default": DEFAULT,
    "converged 3e-3": dataclasses.replace(DEFAULT, converged_fraction=3e-3),
    "converged 1e-2": dataclasses.replace(DEFAULT, converged_fraction=1e-2),
    "converged 5e-2 + polish 100": dataclasses.replace(DEFAULT, converged_fraction=5e-2, polish_iterations=100),
    "learned (5e-2, 2 survivors, polish 200)": planner_lib.LEARNED_TRAJOPT,
}


def main():
  parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--num", type=int, default=40)
  parser.add_argument("--seed", type=int, default=90210)
  parser.add_argument("--out", default="results/classical_stop_s42")
  parser.add_argument("--variants", default=";".join(VARIANTS), help="names of VARIANTS separated by ; (the first is "
                      "the T.D. ratio's reference; fewer planners a process: Indoor's five ran out of JIT memory)")
  args = parser.parse_args()
  names = args.variants.split(";")
  unknown = sorted(set(names) - set(VARIANTS))
  if unknown:
    parser.error(f"--variants: unknown {unknown}; valid: {list(VARIANTS)}")
  problems = heldout.heldout_problems(args.family, args.num + 1, args.seed)
  planners = {name: planner_lib.Planner("classical", config=classical.ClassicalConfig(trajopt=config))
              for name, config in VARIANTS.items() if name in names}
  warm = problems[-1]
  for name, planner in planners.items():  # compile on a problem outside the measured ones
    planner.compile_confirmation([warm.scene])
    planner.plan([warm.scene], [warm.start], [warm.goal])
  rows = {name: [] for name in planners}
  for i, problem in enumerate(problems[:-1]):
    for name, planner in planners.items():
      begin = time.perf_counter()
      out = planner.plan([problem.scene], [problem.start], [problem.goal])[0]
      wall = time.perf_counter() - begin
      rows[name].append({"success": out.success, "duration_s": out.duration_s if out.success else None,
                         "iterations": out.info["iterations"], "plan_time_ms": out.plan_time_ms, "wall_s": wall})
    print(i, {name: (r[-1]["success"], r[-1]["iterations"], r[-1]["duration_s"] and round(r[-1]["duration_s"], 2))
              for name, r in rows.items()}, flush=True)
  base = np.array([np.nan if r["duration_s"] is None else r["duration_s"] for r in rows[names[0]]])
  summary = {}
  for name, r in rows.items():
    d = np.array([np.nan if x["duration_s"] is None else x["duration_s"] for x in r])
    both = np.isfinite(d) & np.isfinite(base)
    summary[name] = {"success_rate": float(np.mean(np.isfinite(d))),
                     "iterations_median": float(np.median([x["iterations"] for x in r])),
                     "plan_time_ms_median": float(np.median([x["plan_time_ms"] for x in r])),
                     "duration_ratio_to_default_mean": float(np.mean(d[both] / base[both]))}
    row = summary[name]
    print(f"{name:42s} S.R. {row['success_rate']:.3f}  iterations {row['iterations_median']:.0f}  "
          f"T.P. {row['plan_time_ms_median']:.0f} ms  T.D./default {row['duration_ratio_to_default_mean']:.3f}")
  os.makedirs(args.out, exist_ok=True)
  with open(os.path.join(args.out, f"sweep_{args.family}_{benchmarking.device_tag()}.json"), "w") as f:
    json.dump({"device": jax.devices()[0].device_kind, "seed": args.seed, "family": args.family, "num": args.num,
               "summary": summary, "rows": rows}, f, indent=1)


if __name__ == "__main__":
  main()
