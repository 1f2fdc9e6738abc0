"""Longer polishing of PTDM's accepted plan: the shipped model on the 50 held-out cuboid problems of the session-22
benchmark (seed 90210, 5 samples, 2 rounds), polish variants run problem by problem in one process (interleaved, each
compiled first), P.R. against that benchmark's classical durations (same problems, same classical code).
S.R. is the planner's verdict (exact confirmation of every 0.01 s state).
Usage: PYTHONPATH=. python results/polish_cpu_s23/ab_polish.py NUM POLISH_ITERATIONS..."""
import dataclasses, json, sys
import numpy as np
from envgen import heldout
from ptdm_jax import benchmarking, metrics, planner as planner_lib

num, variants = int(sys.argv[1]), [int(v) for v in sys.argv[2:]]
bench = json.load(open("results/base_column_s22/benchmark_50/benchmark_cpu.json"))
classical = np.array(bench["families"]["cuboids"]["classical"]["durations"][:num], float)
problems = heldout.heldout_problems("cuboids", num, bench["seed"])
print(f"device: {benchmarking.device_name()}  seed: {bench['seed']}  problems: {num}", flush=True)
planners = {v: planner_lib.Planner("ptdm", num_samples=5, attempts=2, trajopt_config=dataclasses.replace(
    planner_lib.LEARNED_TRAJOPT, polish_iterations=v)) for v in variants}
for p in planners.values():  # compile
  p.plan([problems[0].scene], [problems[0].start], [problems[0].goal])
rows = {v: {"tp": [], "dur": [], "it": []} for v in variants}
for i, pr in enumerate(problems):
  for v, p in planners.items():
    o = p.plan([pr.scene], [pr.start], [pr.goal])[0]
    rows[v]["tp"].append(o.plan_time_ms); rows[v]["it"].append(o.info["iterations"])
    rows[v]["dur"].append(o.duration_s if o.success else float("nan"))
  print(i, {v: (round(r["tp"][-1]), r["dur"][-1] and round(r["dur"][-1], 2)) for v, r in rows.items()}, flush=True)
both = np.all([np.isfinite(r["dur"]) for r in rows.values()], axis=0)
summary = {}
for v, r in rows.items():
  d = np.array(r["dur"])
  summary[v] = dict(success_rate=float(np.mean(np.isfinite(d))), plan_time_ms_median=float(np.median(r["tp"])),
                    plan_time_ms_p95=float(np.percentile(r["tp"], 95)), iterations_median=float(np.median(r["it"])),
                    planning_ratio=float(metrics.planning_ratio(d, classical)), duration_s_mean=float(np.mean(d[both])))
  print(f"polish {v:4d}  S.R. {summary[v]['success_rate']:.2f}  T.P. median {summary[v]['plan_time_ms_median']:.0f} ms"
        f"  p95 {summary[v]['plan_time_ms_p95']:.0f}  iterations median {summary[v]['iterations_median']:.0f}"
        f"  P.R. {summary[v]['planning_ratio']:.3f}  T.D. mean (all solved) {summary[v]['duration_s_mean']:.2f} s")
json.dump({"device": benchmarking.device_name(), "seed": bench["seed"], "variants": summary,
           "rows": {str(v): r for v, r in rows.items()}}, open("results/polish_cpu_s23/ab_polish.json", "w"), indent=1)
