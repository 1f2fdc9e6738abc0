"""PTDM's polish against its iterations: on a GPU at batch 1 an optimiser iteration costs ~0.18 ms whatever the
number of candidates (an H100, session 45), so T.P. there follows the iteration count, ~300 with the default's 200
polishing iterations (54.6 ms median on 100 held-out Mixed problems), where issue 5 asks for 15 ms.

  PYTHONPATH=. python results/polish_latency_s45/sweep.py --family mixed --num 40 --out results/polish_latency_s45

Each variant is a Planner of its own (PTDM, the family's shipped model, 2 rounds as the benchmark), compiled on a
warm-up problem; the problems are then planned interleaved (one problem, every variant), batch 1, the planner's
verdict (exact confirmation). T.D. ratio: the mean, over problems both solve, of the variant's plan duration over the
first variant's.
"""
import argparse
import dataclasses
import json
import os

import jax
import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, planner as planner_lib

LEARNED = dataclasses.replace(planner_lib.LEARNED_TRAJOPT, polish_fraction=1e-3)  # as in session 45 (1e-2 since 46)
VARIANTS = {  # name: the Planner's keyword arguments
    "polish 200 (default)": {"trajopt_config": LEARNED},
    "polish 100": {"trajopt_config": dataclasses.replace(LEARNED, polish_iterations=100)},
    "polish 40": {"trajopt_config": dataclasses.replace(LEARNED, polish_iterations=40)},
    "polish 0": {"trajopt_config": dataclasses.replace(LEARNED, polish_iterations=0)},
    "polish 200, fraction 1e-2": {"trajopt_config": dataclasses.replace(LEARNED, polish_fraction=1e-2)},
}


def main(variants: dict = VARIANTS, out: str = "results/polish_latency_s45", doc: str = __doc__):
  """`variants`: {name: the Planner's keyword arguments}; also the driver of later sweeps
  (results/check_every_s46/sweep.py)."""
  parser = argparse.ArgumentParser(description=doc.split("\n\n")[0])
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--method", default="ptdm")
  parser.add_argument("--num", type=int, default=40)
  parser.add_argument("--seed", type=int, default=heldout.HELDOUT_SEED)
  parser.add_argument("--out", default=out)
  parser.add_argument("--variants", default=";".join(variants), help="names of VARIANTS separated by ; (the first is "
                      "the T.D. ratio's reference)")
  args = parser.parse_args()
  names = args.variants.split(";")
  unknown = sorted(set(names) - set(variants))
  if unknown:
    parser.error(f"--variants: unknown {unknown}; valid: {list(variants)}")
  problems = heldout.heldout_problems(args.family, args.num + 1, args.seed)
  planners = {name: planner_lib.Planner(args.method, family=args.family, attempts=2, **variants[name])
              for name in names}
  warm = problems[-1]
  for planner in planners.values():  # compile on a problem outside the measured ones
    planner.compile_confirmation([warm.scene])
    planner.plan([warm.scene], [warm.start], [warm.goal])
  rows = {name: [] for name in planners}
  for i, problem in enumerate(problems[:-1]):
    for name, planner in planners.items():
      out = planner.plan([problem.scene], [problem.start], [problem.goal])[0]
      rows[name].append({"success": out.success, "duration_s": out.duration_s if out.success else None,
                         "iterations": out.info["iterations"], "plan_time_ms": out.plan_time_ms})
    print(i, {name: (r[-1]["success"], r[-1]["iterations"], r[-1]["duration_s"] and round(r[-1]["duration_s"], 2))
              for name, r in rows.items()}, flush=True)
  base = np.array([np.nan if r["duration_s"] is None else r["duration_s"] for r in rows[names[0]]])
  summary = {}
  for name, r in rows.items():
    d = np.array([np.nan if x["duration_s"] is None else x["duration_s"] for x in r])
    both = np.isfinite(d) & np.isfinite(base)
    iterations = [x["iterations"] for x in r]
    summary[name] = {"success_rate": float(np.mean(np.isfinite(d))),
                     "iterations_median": float(np.median(iterations)),
                     "iterations_p95": float(np.percentile(iterations, 95)),
                     "plan_time_ms_median": float(np.median([x["plan_time_ms"] for x in r])),
                     "duration_ratio_to_first_mean": float(np.mean(d[both] / base[both]))}
    row = summary[name]
    print(f"{name:28s} S.R. {row['success_rate']:.3f}  iterations {row['iterations_median']:.0f} "
          f"(p95 {row['iterations_p95']:.0f})  T.P. {row['plan_time_ms_median']:.0f} ms  "
          f"T.D./first {row['duration_ratio_to_first_mean']:.3f}")
  os.makedirs(args.out, exist_ok=True)
  path = os.path.join(args.out, f"sweep_{args.method}_{args.family}_{benchmarking.device_tag()}.json")
  with open(path, "w") as f:
    json.dump({"device": jax.devices()[0].device_kind, "seed": args.seed, "method": args.method,
               "family": args.family, "num": args.num, "summary": summary, "rows": rows}, f, indent=1)
  print("wrote", path)


if __name__ == "__main__":
  main()
