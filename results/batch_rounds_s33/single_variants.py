"""The batch profile's PTDM variants one query at a time, on the same problems: what each costs in S.R. and T.P.

  python results/batch_rounds_s33/single_variants.py --family mixed --num 30 --out DIR

The variants plan problem by problem in turn (this VM's speed drifts within minutes), each compiled for every
capacity bucket among the problems before the timing; S.R. is the planner's confirmed verdict (every 0.01 s state),
T.P. its own planning time, durations those of the problems every variant solved.
"""
import argparse
import json
import os
import sys

import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from batch_profile import make_planner  # noqa: E402


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--num", type=int, default=30)
  parser.add_argument("--planners", default="ptdm:2,ptdm:2:survivor_groups=1,ptdm:2:survivors=0")
  parser.add_argument("--out", required=True)
  args = parser.parse_args(argv)
  problems = heldout.heldout_problems(args.family, args.num)
  specs = args.planners.split(",")
  planners = {spec: make_planner(spec, args.family) for spec in specs}
  for planner in planners.values():
    benchmarking.warm_up(planner, [[p] for p in problems])
  rows = {spec: [] for spec in specs}
  for i, p in enumerate(problems):
    for spec, planner in planners.items():
      o = planner.plan([p.scene], [p.start], [p.goal], ids=[p.id])[0]
      rows[spec].append({"success": bool(o.success), "ms": o.plan_time_ms, "duration": o.duration_s})
    print(i, {spec: (r[-1]["success"], round(r[-1]["ms"])) for spec, r in rows.items()}, file=sys.stderr)
  solved_by_all = [all(rows[s][i]["success"] for s in specs) for i in range(len(problems))]
  result = {"family": args.family, "seed": heldout.HELDOUT_SEED, "problems": len(problems), "planners": {}}
  for spec, r in rows.items():
    result["planners"][spec] = {
        "success_rate": float(np.mean([x["success"] for x in r])),
        "failed": [i for i, x in enumerate(r) if not x["success"]],
        "plan_time_ms_median": float(np.median([x["ms"] for x in r])),
        "plan_time_ms_p95": float(np.percentile([x["ms"] for x in r], 95)),
        "duration_s_mean_solved_by_all": float(np.mean([x["duration"] for x, ok in zip(r, solved_by_all) if ok])),
        "per_problem": r}
    summary = {k: v for k, v in result["planners"][spec].items() if k != "per_problem"}
    print(spec, json.dumps(summary), file=sys.stderr)
  print(f"wrote {benchmarking.write_result(f'single_{args.family}', result, args.out)}", file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
