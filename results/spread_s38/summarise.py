"""Compact per-problem summaries of `experiments.plan` outputs (the plan files hold every state; too large to keep).

  python results/spread_s38/summarise.py PLANS.jsonl OUT.json --label L
"""
import argparse
import json

import numpy as np


def main() -> None:
  parser = argparse.ArgumentParser()
  parser.add_argument("plans")
  parser.add_argument("out")
  parser.add_argument("--label", required=True)
  args = parser.parse_args()
  rows = []
  with open(args.plans) as f:
    for line in f:
      plan = json.loads(line)
      rows.append({"id": plan["id"], "success": bool(plan["success"]), "duration_s": plan.get("duration_s"),
                   "plan_ms": plan["plan_time_ms"], "expert": plan.get("expert")})
  times = [r["plan_ms"] for r in rows[1:]]  # the first query compiles
  summary = {"label": args.label, "problems": len(rows), "solved": sum(r["success"] for r in rows),
             "failed": [r["id"] for r in rows if not r["success"]],
             "plan_ms_median_after_first": float(np.median(times)), "plan_ms_p95_after_first": float(np.percentile(times, 95)),
             "rows": rows}
  with open(args.out, "w") as f:
    json.dump(summary, f, indent=1)
  print(f"{args.label}: {summary['solved']}/{summary['problems']} solved, median {summary['plan_ms_median_after_first']:.0f} ms")


if __name__ == "__main__":
  main()
