"""Session 50's rows on the first 1,000 held-out Mixed problems (H200, the optimiser with the gradient barrier and
the Gram-matrix L-BFGS direction) beside the same problems' rows as committed: the classical planner of the same
call (as committed, on the same warm machine) and session 47's H200 PTDM row. Per problem: which each solves, the
durations' ratio, the iterations. Prints it and writes compare.json here.

  PYTHONPATH=. python results/gpu_h200_s50/compare.py
"""

from __future__ import annotations

import json
import os

import numpy as np

from ptdm_jax import metrics

HERE = os.path.dirname(os.path.abspath(__file__))
PAIRS = {"classical": ("mixed_classical/benchmark_h200.json", "mixed_classical_base/benchmark_h200.json"),
         "ptdm": ("mixed_ptdm/benchmark_h200.json", "../gpu_h200_s47/mixed1000_ptdm/benchmark_h200.json")}


def row(path: str, method: str) -> dict:
  return json.load(open(os.path.join(HERE, path)))["families"]["mixed"][method]


def main() -> None:
  out = {}
  classical_base = np.array(row(PAIRS["classical"][1], "classical")["durations"], dtype=float)
  for method, (patched_path, base_path) in PAIRS.items():
    patched, base = row(patched_path, method), row(base_path, method)
    d_new, d_old = (np.array(r["durations"], dtype=float) for r in (patched, base))
    both = np.isfinite(d_new) & np.isfinite(d_old)
    entry = {"success_rate": {"patched": patched["success_rate"], "base": base["success_rate"]},
             "solved_by_patched_only": int(np.sum(np.isfinite(d_new) & ~np.isfinite(d_old))),
             "solved_by_base_only": int(np.sum(np.isfinite(d_old) & ~np.isfinite(d_new))),
             "duration_ratio_mean": float(np.mean(d_new[both] / d_old[both])),
             "duration_ratio_median": float(np.median(d_new[both] / d_old[both])),
             "tp_median_ms": {"patched": patched["plan_time_ms_median"], "base": base["plan_time_ms_median"]},
             "tp_p95_ms": {"patched": patched["plan_time_ms_p95"], "base": base["plan_time_ms_p95"]},
             "iterations_median": {"patched": float(np.median(patched["iterations"])),
                                   "base": float(np.median(base["iterations"]))},
             "planning_ratio_vs_base_classical": {
               "patched": metrics.planning_ratio(d_new, classical_base),
               "base": metrics.planning_ratio(d_old, classical_base)},
             "files": {"patched": patched_path, "base": base_path}}
    out[method] = entry
    print(method, json.dumps(entry))
  with open(os.path.join(HERE, "compare.json"), "w") as f:
    json.dump(out, f, indent=1)


if __name__ == "__main__":
  main()
