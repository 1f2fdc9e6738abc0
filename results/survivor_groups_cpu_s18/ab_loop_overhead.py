"""Does the survivor-group loop cost anything when the first group passes? The optimiser of b61e49b (before the
groups, straight-line code) against this one with one group and with every group, on the shipped model's seeds
for the held-out cuboid problems, interleaved problem by problem in one process, each compiled first.
Usage: PYTHONPATH=. python results/survivor_groups_cpu_s18/ab_loop_overhead.py OLD_TRAJOPT_PY NUM"""
import dataclasses, importlib.util, sys, time
import jax
import numpy as np
from envgen import heldout
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib

spec = importlib.util.spec_from_file_location("trajopt_old", sys.argv[1])
old = sys.modules["trajopt_old"] = importlib.util.module_from_spec(spec)
spec.loader.exec_module(old)
num = int(sys.argv[2])
planner = planner_lib.Planner("ptdm")
new_config = planner_lib.LEARNED_TRAJOPT
variants = {
    "old": (jax.jit(planner_lib.vmap_unless_single(old.optimize, (0, 0, 0, None)), static_argnums=3),
            old.TrajOptConfig(converged_fraction=0.05, survivors=2, polish_iterations=100)),
    "g1": (planner_lib._optimize_candidates, dataclasses.replace(new_config, survivor_groups=1)),
    "all": (planner_lib._optimize_candidates, new_config)}
times = {n: [] for n in variants}
for i, pr in enumerate(heldout.heldout_problems("cuboids", num, 90210)):
  problems = planner._prepare(scene_lib.pad_and_stack([pr.scene]), np.asarray(pr.start, np.float32)[None],
                              np.asarray(pr.goal, np.float32)[None])
  params, candidates = jax.block_until_ready(planner.method._seed(planner.method.model, problems, planner.method.key))
  out = {}
  for n, (optimize, config) in variants.items():
    result = jax.block_until_ready(optimize(problems, params, candidates, config))  # compiles on the first problem
    best = []
    for _ in range(3):
      begin = time.perf_counter()
      jax.block_until_ready(optimize(problems, params, candidates, config))
      best.append(time.perf_counter() - begin)
    times[n].append(np.median(best))
    out[n] = (bool(np.asarray(result.success).ravel()[0]), round(float(np.asarray(result.assessment.duration).ravel()[
        int(np.asarray(result.best).ravel()[0])]), 3), int(np.asarray(result.iterations).ravel()[0]))
  print(i, {n: (round(1e3 * times[n][-1]),) + out[n] for n in variants}, flush=True)
t = {n: np.array(v) for n, v in times.items()}
for n in variants:
  print(f"{n:4s} median {1e3 * np.median(t[n]):.0f} ms  median ratio to old {np.median(t[n] / t['old']):.3f}")
