"""Rebuilds a GPU session's tables from its benchmark JSON files (DIR/*/benchmark_<device>.json: rows of calls on
one machine, same code; DIR is this folder unless given): S.R., T.P., T.D., P.R. against the classical row of the
same problems, who solves what, and T.P. against iterations (the fixed part of a query). Prints them and writes
DIR/table.json.

  PYTHONPATH=. python results/gpu_h200_s47/table.py [DIR]
"""

from __future__ import annotations

import glob
import json
import os
import sys

import numpy as np

from ptdm_jax import metrics

MIN_PROBLEMS = 15  # an iteration count's median T.P. enters the fit when at least this many problems share it
MAX_ITERATIONS = 400  # past it, second-round problems (PTDM's 1,200)


def rows(folder: str) -> dict:
  out = {}
  for path in sorted(glob.glob(os.path.join(folder, "*", "benchmark_*.json"))):
    for family, methods in json.load(open(path))["families"].items():
      for method, row in methods.items():
        if (family, method) in out:
          raise ValueError(f"{family} {method}: a row in {out[family, method]['file']} and in {path}")
        out[(family, method)] = row | {"file": os.path.relpath(path, folder)}
  return out


def fixed_part(row) -> dict:
  """Slope (ms an iteration) and intercept (ms at zero) of median T.P. against iterations, weighted by sqrt(count)."""
  times = np.array(row["plan_times_ms"])
  iterations = np.array([-1 if i is None else i for i in row["iterations"]])
  counts = [k for k in np.unique(iterations) if 0 < k <= MAX_ITERATIONS and np.sum(iterations == k) >= MIN_PROBLEMS]
  medians = [np.median(times[iterations == k]) for k in counts]
  weights = [np.sqrt(np.sum(iterations == k)) for k in counts]
  slope, intercept = np.polyfit(counts, medians, 1, w=weights)
  return {"ms_per_iteration": float(slope), "ms_at_zero": float(intercept), "iterations": [int(counts[0]),
          int(counts[-1])], "problems": int(sum(np.sum(iterations == k) for k in counts))}


def main() -> None:
  folder = sys.argv[1] if len(sys.argv) > 1 else os.path.dirname(os.path.abspath(__file__))
  table = {}
  all_rows = rows(folder)
  for (family, method), row in all_rows.items():
    durations = np.array(row["durations"], dtype=float)
    entry = {"file": row["file"], "problems": row["problems"], "success_rate": row["success_rate"],
             "plan_time_ms_median": row["plan_time_ms_median"], "plan_time_ms_p95": row["plan_time_ms_p95"],
             "duration_s_mean": row["duration_s_mean"],
             "iterations_median": float(np.median([i for i in row["iterations"] if i is not None])),
             "referee_s": row["referee_s"], "wall_s": row["wall_s"]}
    classical = all_rows.get((family, "classical"))
    if classical and method != "classical":
      base = np.array(classical["durations"], dtype=float)
      both = np.isfinite(durations) & np.isfinite(base)
      solved, base_solved = np.isfinite(durations), np.isfinite(base)
      entry |= {"planning_ratio": metrics.planning_ratio(durations, base), "both_solved": int(both.sum()),
                "solved_only_by_it": int(np.sum(solved & ~base_solved)),
                "solved_only_by_classical": int(np.sum(base_solved & ~solved))}
    if method != "classical":
      entry["fixed_part"] = fixed_part(row)
    table[f"{family} {method}"] = entry
    print(f"{family:8} {method:12} " + "  ".join(f"{k}={v:.4g}" if isinstance(v, float) else f"{k}={v}"
                                                  for k, v in entry.items() if k != "file"))
  with open(os.path.join(folder, "table.json"), "w") as f:
    json.dump(table, f, indent=1)


if __name__ == "__main__":
  main()
