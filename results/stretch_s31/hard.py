"""The three held-out Cuboids problems PTDM fails in both rounds (151, 168, 197): what the candidates lack."""
import sys, json
import numpy as np
import jax
from envgen import heldout
from ptdm_jax import planner as planner_lib, scene as scene_lib, trajopt

ids = [151, 168, 197]
ckpt = sys.argv[1]
problems = heldout.heldout_problems("cuboids", 256)
cap = scene_lib.common_capacity([p.scene for p in problems], (1, 1, 1))
for attempts in (2,):
  planner = planner_lib.Planner("ptdm", min_capacity=cap, checkpoint=ckpt, family="cuboids", num_samples=5, attempts=attempts)
  for i in ids:
    p = problems[i]
    batch = scene_lib.pad_and_stack([p.scene], cap)
    probs = planner_lib.prepare_batch(batch, p.start[None].astype(np.float32), p.goal[None].astype(np.float32))
    for attempt in range(attempts):
      result, cands = planner.method.solve(probs, attempt)
      a = jax.device_get(result.assessment)
      print(i, attempt, "iters", int(result.iterations[0]), "success", bool(result.success[0]), file=sys.stderr)
      for name, v in a._asdict().items():
        print("   ", name, np.round(np.asarray(v[0], float), 4).tolist(), file=sys.stderr)
