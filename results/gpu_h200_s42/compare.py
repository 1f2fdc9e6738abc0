"""Problem-by-problem comparison of this H200 run (full-float32 products) with session 40's CPU run and session 41's
H200 run (TF32 products) of the same 200 held-out Mixed problems (seed 90210, same shipped models).

  PYTHONPATH=. python results/gpu_h200_s42/compare.py
"""
import json
import os

import numpy as np

HERE = os.path.dirname(__file__)
RUNS = {"cpu_s40": ["results/mixed200_s40/benchmark_cpu.json"],
        "h200_s41": ["results/gpu_h200_s41/mixed_route/benchmark_h200.json",
                     "results/gpu_h200_s41/mixed_plain/benchmark_h200.json"],
        "h200_s42": [os.path.join(HERE, "mixed_route/benchmark_h200.json"),
                     os.path.join(HERE, "mixed_plain/benchmark_h200.json")]}


def durations(run: str) -> dict[str, np.ndarray]:
  """method -> (200,) plan durations (s), NaN where the strict verdict failed."""
  out = {}
  for path in RUNS[run]:
    for method, row in json.load(open(path))["families"]["mixed"].items():
      out[method] = np.asarray([np.nan if d is None else d for d in row["durations"]], float)
  return out


def main():
  runs = {name: durations(name) for name in RUNS}
  print("| method | run | solved | only here (vs CPU) | only on CPU | T.D. / CPU's (both solved, mean; median) |")
  print("|---|---|---|---|---|---|")
  for method in ("classical", "ptdm-hybrid", "ptdm"):
    cpu = runs["cpu_s40"][method]
    for name in ("cpu_s40", "h200_s41", "h200_s42"):
      d = runs[name][method]
      both = np.isfinite(d) & np.isfinite(cpu)
      ratio = d[both] / cpu[both]
      print(f"| {method} | {name} | {np.isfinite(d).sum()} | {(np.isfinite(d) & ~np.isfinite(cpu)).sum()} | "
            f"{(~np.isfinite(d) & np.isfinite(cpu)).sum()} | {ratio.mean():.3f}; {np.median(ratio):.3f} |")


if __name__ == "__main__":
  main()
