"""Interleaved A/B of the optimiser at two commits in one process (this VM's timings drift): the module
`ptdm_jax.trajopt` of OLD (loaded from git) against the working tree's, problem by problem, each compiled before it
is timed. Usage: PYTHONPATH=. python results/tp_breakdown_cpu_s16/ab_lazy.py OLD_COMMIT MODEL_DIR|classical N
Prints per variant: the planner's verdict S.R. (no referee), median solve time, median iterations, the median
per-problem time ratio new/old, and on how many problems the two chose trajectories of different duration."""
import importlib.util, json, subprocess, sys, time
import jax, numpy as np
from envgen import heldout
from ptdm_jax import planner as planner_lib, scene as scene_lib, trajopt as new_trajopt

commit, ckpt, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
path = f"/tmp/trajopt_{commit}.py"
open(path, "w").write(subprocess.check_output(["git", "show", f"{commit}:ptdm_jax/trajopt.py"], text=True))
spec = importlib.util.spec_from_file_location("trajopt_old", path)
old_trajopt = sys.modules["trajopt_old"] = importlib.util.module_from_spec(spec)
spec.loader.exec_module(old_trajopt)
optimizers = {"old": old_trajopt.optimize, "new": new_trajopt.optimize}


def method():
  if ckpt == "classical":
    return planner_lib.ClassicalMethod()
  return planner_lib.LearnedMethod("ptdm", checkpoint=ckpt)


planners = {k: planner_lib.Planner(method()) for k in optimizers}
rows = {k: [] for k in optimizers}
for i, pr in enumerate(heldout.heldout_problems("cuboids", n)):
  batch = scene_lib.pad_and_stack([pr.scene])
  for rep in range(2):  # the first round compiles (under its variant's optimiser) where the capacity is new
    for k, p in planners.items():
      prepared = jax.block_until_ready(p._prepare(batch, np.asarray(pr.start, np.float32)[None],
                                                  np.asarray(pr.goal, np.float32)[None]))
      new_trajopt.optimize = optimizers[k]  # read when traced
      t = time.perf_counter(); result, _ = jax.block_until_ready(p.method.solve(prepared))
      elapsed = time.perf_counter() - t
      if rep == 1:
        best = int(np.asarray(result.best).ravel()[0])
        rows[k].append(dict(time=elapsed, success=bool(np.asarray(result.success).ravel()[0]),
                            iterations=int(np.asarray(result.iterations).ravel()[0]),
                            duration=float(np.asarray(result.assessment.duration)[0, best])))
  print(i, {k: f"{r[-1]['time'] * 1e3:.0f} ms {r[-1]['success']} {r[-1]['duration']:.2f} s" for k, r in rows.items()},
        flush=True)
t_old, t_new = (np.array([r["time"] for r in rows[k]]) for k in ("old", "new"))
summary = {"device": str(jax.devices()[0].device_kind), "old": commit, "method": ckpt, "problems": n, "seed": 0,
           "median_time_ratio_new_to_old": float(np.median(t_new / t_old)),
           "different_choices": int(sum(a["success"] != b["success"] or (a["success"] and abs(a["duration"] - b["duration"]) > 1e-3)
                                        for a, b in zip(rows["old"], rows["new"])))}
for k in optimizers:
  summary[k] = dict(verdict_success=float(np.mean([r["success"] for r in rows[k]])),
                    median_solve_ms=float(np.median([r["time"] for r in rows[k]]) * 1e3),
                    median_iterations=float(np.median([r["iterations"] for r in rows[k]])))
print(json.dumps(summary))
