"""Optimiser variants for PTDM's candidates (the polish, the screening): the shipped model on the 50 held-out
cuboid problems of the session-22 benchmark (seed 90210, 5 samples, 2 rounds), variants run problem by problem in one
process (interleaved, each compiled first), P.R. against that benchmark's classical durations (same problems; the
classical code is unchanged since, though another VM's CPU rounds differently). S.R. is the planner's verdict (exact
confirmation of every 0.01 s state).
Usage: PYTHONPATH=. python results/polish_cpu_s23/ab_polish.py NUM OUT_NAME VARIANT...
where a VARIANT is `field=value,...` of `TrajOptConfig` over `planner.LEARNED_TRAJOPT`, or a bare integer for
`polish_iterations=` that integer. Writes results/polish_cpu_s23/OUT_NAME.json."""
import dataclasses, json, sys
import numpy as np
from envgen import heldout
from ptdm_jax import benchmarking, metrics, planner as planner_lib

num, out_name, variants = int(sys.argv[1]), sys.argv[2], sys.argv[3:]


def fields(variant: str) -> dict:
  if variant.isdigit():
    return {"polish_iterations": int(variant)}
  return {k: type(getattr(planner_lib.LEARNED_TRAJOPT, k))(v) for k, v in (kv.split("=") for kv in variant.split(","))}


bench = json.load(open("results/base_column_s22/benchmark_50/benchmark_cpu.json"))
classical = np.array(bench["families"]["cuboids"]["classical"]["durations"][:num], float)
problems = heldout.heldout_problems("cuboids", num, bench["seed"])
print(f"device: {benchmarking.device_name()}  seed: {bench['seed']}  problems: {num}", flush=True)
planners = {v: planner_lib.Planner("ptdm", num_samples=5, attempts=2, trajopt_config=dataclasses.replace(
    planner_lib.LEARNED_TRAJOPT, **fields(v))) for v in variants}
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
  print(f"{v:28s}  S.R. {summary[v]['success_rate']:.2f}  T.P. median {summary[v]['plan_time_ms_median']:.0f} ms"
        f"  p95 {summary[v]['plan_time_ms_p95']:.0f}  iterations median {summary[v]['iterations_median']:.0f}"
        f"  P.R. {summary[v]['planning_ratio']:.3f}  T.D. mean (all solved) {summary[v]['duration_s_mean']:.2f} s")
json.dump({"device": benchmarking.device_name(), "seed": bench["seed"], "variants": summary,
           "rows": rows}, open(f"results/polish_cpu_s23/{out_name}.json", "w"), indent=1)
