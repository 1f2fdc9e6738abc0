"""The plan confirmation's exact clearances, old against new, on the same plans' 0.01 s states (this CPU).

old: every state padded to the next power of two, measured at once (one program per bucket).
new: `clearance.path_clearances` in blocks of 256 up to the count, in a buffer of 4,096 (one program).
Plans: the classical planner's on the first NUM held-out problems of a family (seed 90210). Each timing is the
median of REPEATS calls after a compiling one; old and new alternate plan by plan.

  PYTHONPATH=. python results/confirm_blocks_s26/ab_confirm.py mixed 12 > results/confirm_blocks_s26/mixed.json
"""

import json
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, clearance, planner as planner_lib, scene as scene_lib, trajectory as traj_lib

REPEATS = 7
old = jax.jit(lambda scene, states: jax.tree.map(jnp.min, clearance.path_state_clearances(scene, states)))
new = jax.jit(clearance.path_clearances)


def median_ms(fn):
  jax.block_until_ready(fn())
  times = []
  for _ in range(REPEATS):
    t = time.perf_counter()
    jax.block_until_ready(fn())
    times.append(time.perf_counter() - t)
  return 1e3 * float(np.median(times))


def main(family, num):
  planner, rows = planner_lib.Planner("classical"), []
  for p in heldout.heldout_problems(family, num):
    (out,) = planner.plan([p.scene], [p.start], [p.goal])
    if not out.success:
      continue
    scene = scene_lib.index_scene(scene_lib.pad_and_stack([p.scene]), 0)
    states = np.asarray(out.states, np.float32)
    padded_old = jnp.asarray(traj_lib.pad_to_power_of_two(states))
    padded_new = jnp.asarray(traj_lib.repeat_last(states, 4096 * -(-len(states) // 4096)))
    a, b = old(scene, padded_old), new(scene, padded_new, len(states))
    rows.append({"id": p.id, "states": len(states), "old_ms": median_ms(lambda: old(scene, padded_old)),
                 "new_ms": median_ms(lambda: new(scene, padded_new, len(states))),
                 "max_abs_difference_m": float(np.max(np.abs(np.array(a) - np.array(b))))})
    print(rows[-1], file=sys.stderr)
  ratio = [r["new_ms"] / r["old_ms"] for r in rows]
  print(json.dumps({"device": benchmarking.device_name(), "family": family, "seed": 90210, "rows": rows,
                    "median_old_ms": float(np.median([r["old_ms"] for r in rows])),
                    "median_new_ms": float(np.median([r["new_ms"] for r in rows])),
                    "median_ratio": float(np.median(ratio))}, indent=1))


if __name__ == "__main__":
  main(sys.argv[1], int(sys.argv[2]))
