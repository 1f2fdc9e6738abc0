"""Session 51's H100 rows (the variables scaled per channel) beside the same problems' rows before the scaling:
PTDM (2 rounds) on the first 1,000 held-out Mixed problems and the classical planner on the first 300, each against
session 50's H200 row with that session's two optimiser patches (c2d44ae with them, committed since: the code before
session 51's changes); and P.R. (PTDM's durations over the classical planner's) on the problems both solve, this session's
rows against each other and session 50's against each other. Since session 41's full-float32 products a GPU's plans
are as long as this CPU's, so durations compare across the two cards; T.P. only roughly. Writes compare.json here.

  PYTHONPATH=. python results/gpu_h100_s51/compare.py
"""

from __future__ import annotations

import json
import os

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
ROWS = {("ptdm", "s51"): "mixed_ptdm/benchmark_h100.json",
        ("ptdm", "s50"): "../gpu_h200_s50/mixed_ptdm/benchmark_h200.json",
        ("classical", "s51"): "mixed_classical300/benchmark_h100.json",
        ("classical", "s50"): "../gpu_h200_s50/mixed_classical/benchmark_h200.json"}


def row(method: str, session: str) -> dict:
  return json.load(open(os.path.join(HERE, ROWS[method, session])))["families"]["mixed"][method]


def durations(method: str, session: str, n: int) -> np.ndarray:
  return np.array(row(method, session)["durations"][:n], dtype=float)


def paired(new: np.ndarray, old: np.ndarray) -> dict:
  both = np.isfinite(new) & np.isfinite(old)
  ratio = new[both] / old[both]
  return {"problems": len(new), "both_solved": int(both.sum()), "only_new": int(np.sum(np.isfinite(new) & ~both)),
          "only_old": int(np.sum(np.isfinite(old) & ~both)), "ratio_mean": float(ratio.mean()),
          "ratio_median": float(np.median(ratio))}


def main() -> None:
  out = {"rows": {f"{m} {s}": {k: row(m, s)[k] for k in ("success_rate", "plan_time_ms_median", "plan_time_ms_p95",
                                                          "duration_s_mean")} for m, s in ROWS},
         "ptdm s51 / s50 (1,000)": paired(durations("ptdm", "s51", 1000), durations("ptdm", "s50", 1000)),
         "classical s51 / s50 (300)": paired(durations("classical", "s51", 300), durations("classical", "s50", 300)),
         "P.R. s51 (300)": paired(durations("ptdm", "s51", 300), durations("classical", "s51", 300)),
         "P.R. s50 (same 300)": paired(durations("ptdm", "s50", 300), durations("classical", "s50", 300)),
         "P.R. s50 (1,000)": paired(durations("ptdm", "s50", 1000), durations("classical", "s50", 1000))}
  print(json.dumps(out, indent=1))
  with open(os.path.join(HERE, "compare.json"), "w") as f:
    json.dump(out, f, indent=1)


if __name__ == "__main__":
  main()
