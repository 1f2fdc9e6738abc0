"""Wall time and plan durations of PTDM (shipped cuboid model, 5 samples, 2 rounds) planning the held-out cuboid
problems of the session-22 benchmark (seed 90210) in batches of BATCH, after compiling on the first batch.
Run once per code version (PYTHONPATH picks it): the polish's checked points measured all at once (old) or
searched backwards (new). Usage: PYTHONPATH=<tree> python results/polish_batch_s24/ab_batch.py BATCH NUM OUT_NAME
Writes results/polish_batch_s24/OUT_NAME.json."""
import json, sys, time
import numpy as np
from envgen import heldout
from ptdm_jax import benchmarking, metrics, planner as planner_lib

batch, num, out_name = int(sys.argv[1]), int(sys.argv[2]), sys.argv[3]
bench = json.load(open("/work/main/results/base_column_s22/benchmark_50/benchmark_cpu.json"))
classical = np.array(bench["families"]["cuboids"]["classical"]["durations"][:num], float)
problems = heldout.heldout_problems("cuboids", num, bench["seed"])
planner = planner_lib.Planner("ptdm", num_samples=5, attempts=2)
plan = lambda ps: planner.plan([p.scene for p in ps], [p.start for p in ps], [p.goal for p in ps])
begin = time.perf_counter()
plan(problems[:batch])
print(f"device: {benchmarking.device_name()}  planner module: {planner_lib.__file__}  compile+first batch "
      f"{time.perf_counter() - begin:.1f} s", flush=True)
walls, durations, times = [], [], []
for b in range(0, num, batch):
  begin = time.perf_counter()
  outs = plan(problems[b:b + batch])
  walls.append(time.perf_counter() - begin)
  durations += [o.duration_s if o.success else float("nan") for o in outs]
  times += [o.plan_time_ms for o in outs]
  print(f"batch {b // batch}: {walls[-1]:.2f} s", flush=True)
d = np.array(durations)
summary = dict(batch=batch, problems=num, wall_s_per_batch_median=float(np.median(walls)),
               wall_s_total=float(np.sum(walls)), success_rate=float(np.mean(np.isfinite(d))),
               plan_time_ms_median=float(np.median(times)), planning_ratio=float(metrics.planning_ratio(d, classical)))
print(summary, flush=True)
json.dump({"device": benchmarking.device_name(), "seed": bench["seed"], "module": planner_lib.__file__,
           "summary": summary, "walls": walls, "durations": durations, "plan_time_ms": times},
          open(f"/work/main/results/polish_batch_s24/{out_name}.json", "w"), indent=1)
