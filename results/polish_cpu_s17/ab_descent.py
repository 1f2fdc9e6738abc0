"""How far PTDM's early acceptance lengthens its plans: the shipped model on the 50 held-out cuboid problems of the
session-16 benchmark, with optimiser variants run problem by problem in one process (interleaved, each compiled
first), against that benchmark's classical durations (P.R.). S.R. is the planner's verdict (exact confirmation).
Usage: PYTHONPATH=. python results/polish_cpu_s17/ab_descent.py NUM VARIANT..."""
import dataclasses, json, sys
import numpy as np
from envgen import heldout
from ptdm_jax import metrics, planner as planner_lib

VARIANTS = {  # name -> TrajOptConfig fields (polish_block: a knob tried and dropped; set check_every in the polish)
    "learned": {"polish_iterations": 0}, "cf0.01": {"converged_fraction": 0.01, "polish_iterations": 0},
    "cf0.001": {"converged_fraction": 1e-3, "polish_iterations": 0},
    "polish": {"polish_iterations": 100}, "polish200": {"polish_iterations": 200},
    "polish200b50": {"polish_iterations": 200, "polish_block": 50},
    "polish200b100": {"polish_iterations": 200, "polish_block": 100},
}
num, names = int(sys.argv[1]), sys.argv[2:]
bench = json.load(open("results/tp_breakdown_cpu_s16/benchmark_50_problems/benchmark_cpu.json"))
classical = np.array(bench["families"]["cuboids"]["classical"]["durations"][:num], float)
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
  print(i, {n: (round(r["tp"][-1]), r["dur"][-1] and round(r["dur"][-1], 2)) for n, r in rows.items()}, flush=True)
both = np.all([np.isfinite(r["dur"]) for r in rows.values()], axis=0)
for n, r in rows.items():
  d = np.array(r["dur"])
  print(f"{n:10s} S.R. {np.mean(np.isfinite(d)):.2f}  T.P. median {np.median(r['tp']):.0f} ms  p95 "
        f"{np.percentile(r['tp'], 95):.0f}  iterations median {np.median(r['it']):.0f}  P.R. "
        f"{metrics.planning_ratio(d, classical):.3f}  duration mean (all solved) {np.mean(d[both]):.2f} s")
