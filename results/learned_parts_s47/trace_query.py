"""A whole learned query traced on a GPU (session 47: on an H200, ~17-32 ms of a query's T.P. is not its optimiser
iterations, `../gpu_h200_s47/`): every device kernel of `Planner.plan` at batch 1, their busy time against the
query's wall time, and the longest gaps between kernels, each with the kernels either side, where the device waits
for the host (a transfer, a sync, a launch).

  python results/learned_parts_s47/trace_query.py --methods ptdm,ptdm-fast --out DIR

Each method plans the first held-out Mixed problem to compile, then `--problem` `--repeats` times untraced (their
T.P.) and once traced. DIR/trace_<method>.json has the summary; on a CPU there are no device kernels to count.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import jax
import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib
from results.optimizer_trace_s28.trace_optimize import kernel_summary, trace_events


def gaps(trace_dir: str, top: int = 15) -> dict:
  """Idle time between the device kernels of the trace, in all and the `top` longest gaps."""
  device = sorted(trace_events(trace_dir)[0], key=lambda e: e["ts"])
  if not device:
    return {}
  found, end, previous = [], device[0]["ts"] + device[0]["dur"], device[0]["name"]
  for e in device[1:]:
    if e["ts"] > end:
      found.append((e["ts"] - end, previous, e["name"]))
    if e["ts"] + e["dur"] >= end:
      end, previous = e["ts"] + e["dur"], e["name"]
  found.sort(reverse=True)
  return {"idle_us": round(sum(g for g, _, _ in found), 1), "gaps": len(found),
          "gaps_over_50us": sum(g > 50 for g, _, _ in found),
          "longest": [{"us": round(g, 1), "after": a[:80], "before": b[:80]} for g, a, b in found[:top]]}


def main() -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--methods", default="ptdm,ptdm-fast")
  parser.add_argument("--problem", type=int, default=2)
  parser.add_argument("--repeats", type=int, default=3)
  parser.add_argument("--out", required=True)
  args = parser.parse_args()
  problems = heldout.heldout_problems("mixed", args.problem + 1)
  capacity = scene_lib.common_capacity([p.scene for p in problems])
  p = problems[args.problem]
  plan = lambda planner: planner.plan([p.scene], [p.start], [p.goal])[0]
  for method in args.methods.split(","):
    planner = planner_lib.Planner(method, family="mixed", min_capacity=capacity)
    plan(planner), plan(planner)  # compiles (the second: anything compiled on first use after the first)
    untraced = [plan(planner) for _ in range(args.repeats)]
    trace_dir = os.path.join(args.out, f"trace_{method}")
    with jax.profiler.trace(trace_dir, create_perfetto_trace=True):
      traced = plan(planner)
    summary = {"method": method, "problem": p.id, "device": benchmarking.device_name(), "seed": heldout.HELDOUT_SEED,
               "plan_time_ms": float(np.median([o.plan_time_ms for o in untraced])),
               "traced_plan_time_ms": traced.plan_time_ms, "iterations": traced.info.get("iterations"),
               "kernels": kernel_summary(trace_dir), "gaps": gaps(trace_dir)}
    with open(os.path.join(args.out, f"trace_{method}.json"), "w") as f:
      json.dump(summary, f, indent=1)
    k = summary["kernels"]
    print(method, {"plan_time_ms": round(summary["plan_time_ms"], 1), "iterations": summary["iterations"],
                   "device_events": k.get("device_events"), "device_busy_us": k.get("device_busy_us"),
                   "device_span_us": k.get("device_span_us"), "idle_us": summary["gaps"].get("idle_us")},
          file=sys.stderr, flush=True)
  return 0


if __name__ == "__main__":
  sys.exit(main())
