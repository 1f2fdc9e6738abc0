"""The eager gather of one padded Mixed scene's rows (14 leaves) at batch 1, against none (session 44, any device).

  PYTHONPATH=. python results/planner_parts_s44/gather.py
"""
import time

import jax
import numpy as np

from envgen import heldout
from ptdm_jax import scene as scene_lib

batch = scene_lib.pad_and_stack([heldout.heldout_problems("mixed", 1)[0].scene])
index = np.array([0])
print(len(jax.tree.leaves(batch)), "leaves")
for name, f in [("gather", lambda: jax.tree.map(lambda x: x[index], batch)), ("none", lambda: batch)]:
  f()
  times = []
  for _ in range(20):
    begin = time.perf_counter()
    jax.block_until_ready(f())
    times.append(1e3 * (time.perf_counter() - begin))
  print(name, f"{np.median(times):.4f} ms (median of 20, {jax.default_backend()})")
