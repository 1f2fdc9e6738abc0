"""Where a CPU PTDM query spends its time: sampling vs the whole solve, and the optimiser's iterations.
Usage: PYTHONPATH=. python breakdown.py MODEL_DIR 12"""
import time, sys, numpy as np, jax
from envgen import heldout
from ptdm_jax import planner as planner_lib, scene as scene_lib
ckpt = sys.argv[1]; n = int(sys.argv[2])
p = planner_lib.Planner(planner_lib.LearnedMethod("ptdm", checkpoint=ckpt))
m = p.method
probs = heldout.heldout_problems("cuboids", n)
rows = []
for i, pr in enumerate(probs):
  batch = scene_lib.pad_and_stack([pr.scene])
  problems = jax.block_until_ready(p._prepare(batch, np.asarray(pr.start, np.float32)[None], np.asarray(pr.goal, np.float32)[None]))
  for rep in range(2 if i == 0 else 1):
    t = time.perf_counter(); jax.block_until_ready(m.sample_paths(problems, m.num_samples)); ts = time.perf_counter() - t
    t = time.perf_counter(); result, _ = jax.block_until_ready(m.solve(problems)); tt = time.perf_counter() - t
  rows.append((ts, tt, int(np.asarray(result.iterations).ravel()[0]), bool(np.asarray(result.success).ravel()[0])))
  print(f"{i}: sample {ts*1e3:.0f} ms  solve {tt*1e3:.0f} ms  iterations {rows[-1][2]}  ok {rows[-1][3]}", flush=True)
a = np.array(rows, float)
print("median sample ms", np.median(a[:, 0]) * 1e3, "median solve ms", np.median(a[:, 1]) * 1e3, "median iters", np.median(a[:, 2]))
