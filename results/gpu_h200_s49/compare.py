"""PTDM with 6 rounds (this folder, H200, session 49) against the same 1,000 held-out problems' 2-round PTDM rows
and classical rows of earlier sessions (Cuboids: session 48's H100; Mixed: session 47's H200): S.R., which problems
each solves, and P.R. against the classical row (durations agree across these GPUs since session 41's full-float32
products: `../tf32_s41/`, `../gpu_h200_s42/`). Prints it and writes compare.json here.

  PYTHONPATH=. python results/gpu_h200_s49/compare.py
"""

from __future__ import annotations

import json
import os

import numpy as np

from ptdm_jax import metrics

HERE = os.path.dirname(os.path.abspath(__file__))
EARLIER = {"cuboids": ("../gpu_h100_s48/cuboids1000b/benchmark_h100.json",
                       "../gpu_h100_s48/cuboids1000/benchmark_h100.json"),
           "mixed": ("../gpu_h200_s47/mixed1000_ptdm/benchmark_h200.json",
                     "../gpu_h200_s47/mixed1000_classical/benchmark_h200.json")}


def row(path: str, family: str, method: str) -> dict:
  return json.load(open(os.path.join(HERE, path)))["families"][family][method]


def main() -> None:
  out = {}
  for family, (ptdm_path, classical_path) in EARLIER.items():
    six, two = row(f"{family}_att6/benchmark_h200.json", family, "ptdm"), row(ptdm_path, family, "ptdm")
    classical = row(classical_path, family, "classical")
    solved = {name: np.isfinite(np.array(r["durations"], dtype=float)) for name, r in
              (("six", six), ("two", two), ("classical", classical))}
    entry = {"ptdm_6_rounds": six["success_rate"], "ptdm_2_rounds": two["success_rate"],
             "classical": classical["success_rate"],
             "solved_by_6_only": int(np.sum(solved["six"] & ~solved["two"])),
             "solved_by_2_only": int(np.sum(solved["two"] & ~solved["six"])),
             "failed_by_6_solved_by_classical": int(np.sum(~solved["six"] & solved["classical"])),
             "tp_median_ms": {"six": six["plan_time_ms_median"], "two": two["plan_time_ms_median"]},
             "tp_p95_ms": {"six": six["plan_time_ms_p95"], "two": two["plan_time_ms_p95"]},
             "planning_ratio_6_rounds": metrics.planning_ratio(np.array(six["durations"], dtype=float),
                                                               np.array(classical["durations"], dtype=float)),
             "files": {"six": f"{family}_att6/benchmark_h200.json", "two": ptdm_path, "classical": classical_path}}
    out[family] = entry
    print(family, json.dumps(entry))
  with open(os.path.join(HERE, "compare.json"), "w") as f:
    json.dump(out, f, indent=1)


if __name__ == "__main__":
  main()
