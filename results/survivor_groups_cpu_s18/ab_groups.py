"""Survivor groups (TrajOptConfig.survivor_groups): the shipped cuboids model on the held-out cuboid problems of the
session-17 benchmark, variants run problem by problem in one process (interleaved, each compiled first), P.R. against
that benchmark's classical durations. S.R. is the planner's verdict (exact confirmation of every 0.01 s state).
Usage: PYTHONPATH=. python results/survivor_groups_cpu_s18/ab_groups.py NUM VARIANT..."""
import dataclasses, json, sys
import numpy as np
from envgen import heldout
from ptdm_jax import metrics, planner as planner_lib

VARIANTS = {"g1": {}, "g2": {"survivor_groups": 2}, "g3": {"survivor_groups": 3}, "g5": {"survivor_groups": 5},
            "s3": {"survivors": 3}, "s4": {"survivors": 4}}
num, names = int(sys.argv[1]), sys.argv[2:]
bench = json.load(open("results/polish_cpu_s17/benchmark_50_problems/benchmark_cpu.json"))
classical = np.full(num, np.nan)  # P.R. over the benchmark's problems only (the first 50)
known = bench["families"]["cuboids"]["classical"]["durations"][:num]
classical[:len(known)] = np.array(known, float)
problems = heldout.heldout_problems("cuboids", num, bench["seed"])
planners = {n: planner_lib.Planner("ptdm", trajopt_config=dataclasses.replace(planner_lib.LEARNED_TRAJOPT,
                                                                               **VARIANTS[n])) for n in names}
for p in planners.values():  # compile
  p.plan([problems[0].scene], [problems[0].start], [problems[0].goal])
rows = {n: {"tp": [], "dur": [], "it": []} for n in names}
for i, pr in enumerate(problems):
  for n, p in planners.items():
    o = p.plan([pr.scene], [pr.start], [pr.goal])[0]
    rows[n]["tp"].append(o.plan_time_ms); rows[n]["it"].append(o.info["iterations"])
    rows[n]["dur"].append(o.duration_s if o.success else float("nan"))
  print(i, {n: (round(r["tp"][-1]), round(r["dur"][-1], 2), r["it"][-1]) for n, r in rows.items()}, flush=True)
both = np.all([np.isfinite(r["dur"]) for r in rows.values()], axis=0)
for n, r in rows.items():
  d = np.array(r["dur"])
  print(f"{n:4s} S.R. {np.mean(np.isfinite(d)):.2f}  T.P. median {np.median(r['tp']):.0f} ms  p95 "
        f"{np.percentile(r['tp'], 95):.0f}  max {np.max(r['tp']):.0f}  iterations median {np.median(r['it']):.0f}  "
        f"P.R. {metrics.planning_ratio(d, classical):.3f}  duration mean (all solved) {np.mean(d[both]):.2f} s")
