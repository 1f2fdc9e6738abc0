"""Interleaved A/B of the optimiser's screening (`TrajOptConfig.survivors`) on PTDM's CPU solve, one process: the
variants alternate problem by problem (this VM's timings drift), each compiled on the problem before it is timed.
Usage: PYTHONPATH=. python results/survivors_cpu_s15/ab_survivors.py MODEL_DIR NUM_PROBLEMS VARIANT...
where a VARIANT is TrajOptConfig fields changed from the learned planner's, e.g. survivors=2,check_every=10 (or
"default"); MODEL_DIR "classical" runs the classical planner instead, its variants changing its own settings.
Prints per variant: the planner's verdict S.R. (no referee), median solve time, median iterations, median duration
of the chosen trajectory on the problems every variant solved, and the median per-problem time ratio to the first."""
import dataclasses, json, sys, time
import jax, numpy as np
from envgen import heldout
from ptdm_jax import classical, planner as planner_lib, scene as scene_lib

ckpt, n, variants = sys.argv[1], int(sys.argv[2]), sys.argv[3:]


BASE = classical.ClassicalConfig().trajopt if ckpt == "classical" else planner_lib.LEARNED_TRAJOPT


def changes(variant: str) -> dict:
  if variant == "default":
    return {}
  pairs = (item.split("=") for item in variant.split(","))
  return {name: type(getattr(BASE, name))(value) for name, value in pairs}


def method(variant: str) -> planner_lib.Method:
  config = dataclasses.replace(BASE, **changes(variant))
  if ckpt == "classical":
    return planner_lib.ClassicalMethod(classical.ClassicalConfig(trajopt=config))
  return planner_lib.LearnedMethod("ptdm", checkpoint=ckpt, trajopt_config=config)



problems = heldout.heldout_problems("cuboids", n)
planners = {k: planner_lib.Planner(method(k)) for k in variants}
rows = {k: [] for k in variants}
for i, pr in enumerate(problems):
  batch = scene_lib.pad_and_stack([pr.scene])
  for rep in range(2):  # the first round compiles where the scene's capacity bucket is new
    for k, p in planners.items():
      prepared = jax.block_until_ready(p._prepare(batch, np.asarray(pr.start, np.float32)[None],
                                                  np.asarray(pr.goal, np.float32)[None]))
      t = time.perf_counter(); result, _ = jax.block_until_ready(p.method.solve(prepared))
      if rep == 1:
        best = int(np.asarray(result.best).ravel()[0])
        rows[k].append(dict(time=time.perf_counter() - t, success=bool(np.asarray(result.success).ravel()[0]),
                            iterations=int(np.asarray(result.iterations).ravel()[0]),
                            duration=float(np.asarray(result.assessment.duration)[0, best])))
  print(i, {k: f"{r[-1]['time'] * 1e3:.0f} ms {r[-1]['success']} {r[-1]['duration']:.1f} s" for k, r in rows.items()},
        flush=True)
solved_by_all = np.all([[r["success"] for r in rows[k]] for k in variants], axis=0)
summary = {"device": str(jax.devices()[0].device_kind), "checkpoint": ckpt, "problems": n, "seed": 0, "variants": {}}
for k in variants:
  t = np.array([r["time"] for r in rows[k]])
  summary["variants"][k] = dict(
      verdict_success=float(np.mean([r["success"] for r in rows[k]])), median_solve_ms=float(np.median(t) * 1e3),
      median_iterations=float(np.median([r["iterations"] for r in rows[k]])),
      median_duration_solved_by_all=float(np.median([r["duration"] for r, ok in zip(rows[k], solved_by_all) if ok])),
      median_time_ratio_to_first=float(np.median(t / np.array([r["time"] for r in rows[variants[0]]]))))
  print(k, summary["variants"][k], flush=True)
print(json.dumps(summary))
