"""Does forward kinematics fuse badly on a GPU? Session 29's H100 trace put 62 % of the optimiser's device time in
three loop fusions that each hold the whole elementwise FK chain (the sphere centres' stack, its tangent, and the
state gradient), run on only 28 blocks at ~120 us a launch. This script times one PTDM query's `optimize`, and the
cost's value-and-gradient alone, with FK variants that put `lax.optimization_barrier` on the chain's frames
(materialising them, so later fusions read them instead of recomputing the chain per output element):

  none     the shipped FK
  every-k  a barrier on (position, frame columns) after every k-th joint
  end      one barrier on all segment starts and axes, before the spheres are stacked

  python results/fk_fusion_s29/fk_variants.py --out DIR [--variants none,end,every-1,every-2] [--problems 2,5,7]
"""

import argparse
import json
import os
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, planner as planner_lib, robot as robot_lib, scene as scene_lib, trajopt

SHIPPED_FK = robot_lib.forward_kinematics


def fk_with_barriers(variant: str):
  """`robot.forward_kinematics` with the barriers `variant` names (its arithmetic unchanged)."""
  every = int(variant.split("-")[1]) if variant.startswith("every-") else 0

  def forward_kinematics(state, robot=robot_lib.DDMOMA):
    x, y, theta, q = state[..., 0], state[..., 1], state[..., 2], state[..., 3:]
    c, s = jnp.cos(theta), jnp.sin(theta)
    zero, one = jnp.zeros_like(x), jnp.ones_like(x)
    mx, my, mz = robot.mount_offset
    mount_position = (x + c * mx - s * my, y + s * mx + c * my, zero + (robot.chassis_size[2] + mz))
    cy, sy = jnp.cos(theta + robot.mount_yaw), jnp.sin(theta + robot.mount_yaw)
    columns = ((cy, sy, zero), (-sy, cy, zero), (zero, zero, one))
    position = mount_position
    segment_starts, segment_axes = [], []
    for i, length in enumerate(robot.segment_lengths):
      segment_starts.append(position)
      segment_axes.append(columns[2])
      position = robot_lib._axpy(position, columns[2], length)
      if i < robot_lib.NUM_JOINTS:
        columns = robot_lib._turn(columns, robot.joint_axes[i], q[..., i])
        if every and (i + 1) % every == 0:
          position, columns = jax.lax.optimization_barrier((position, columns))
    if variant == "end":
      segment_starts, segment_axes = jax.lax.optimization_barrier((segment_starts, segment_axes))
    stack = lambda vectors: jnp.stack([jnp.stack(v, -1) for v in vectors], -2)
    centres = stack([robot_lib._axpy(segment_starts[k], segment_axes[k], offset)
                     for k, offset in zip(robot.sphere_segment, robot.sphere_offset)])
    return robot_lib.ArmPoints(centres, stack(segment_starts[1:robot_lib.NUM_JOINTS + 1]),
                               jnp.stack(mount_position, -1))

  return SHIPPED_FK if variant == "none" else forward_kinematics


def median_seconds(fn, repeats):
  times = []
  for _ in range(repeats):
    t0 = time.perf_counter()
    jax.block_until_ready(fn())
    times.append(time.perf_counter() - t0)
  return float(np.median(times))


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--out", required=True)
  parser.add_argument("--variants", default="none,end,every-1,every-2,every-3")
  parser.add_argument("--problems", default="2,5,7")
  parser.add_argument("--repeats", type=int, default=7)
  args = parser.parse_args()
  planner = planner_lib.Planner("ptdm", checkpoint=planner_lib.shipped_checkpoint("ptdm", "cuboids"), num_samples=5)
  method, config = planner.method, planner.method.config
  indices = [int(i) for i in args.problems.split(",")]
  problems_all = heldout.heldout_problems("cuboids", max(indices) + 1)
  queries = []
  for i in indices:
    p = problems_all[i]
    problems = planner_lib.prepare_batch(scene_lib.pad_and_stack([p.scene]), p.start[None].astype(np.float32),
                                         p.goal[None].astype(np.float32))
    params, candidates = method._seed(method.model, problems, method.key, jnp.int32(0))
    queries.append((p.id, jax.block_until_ready((problems, params, candidates))))

  rows = []
  for variant in args.variants.split(","):
    robot_lib.forward_kinematics = fk_with_barriers(variant)
    jax.clear_caches()  # the jitted optimiser must retrace with this FK
    t0 = time.perf_counter()
    for _, (problems, params, candidates) in queries:
      result = jax.block_until_ready(planner_lib._optimize_candidates(problems, params, candidates, config))
    compile_s = time.perf_counter() - t0
    for pid, (problems, params, candidates) in queries:
      run = lambda: planner_lib._optimize_candidates(problems, params, candidates, config)
      result = run()
      seconds = median_seconds(run, args.repeats)
      iterations = int(result.iterations[0])
      rows.append({"variant": variant, "problem": pid, "iterations": iterations,
                   "success": bool(np.asarray(result.success).all()),
                   "duration_s": float(np.asarray(result.assessment.duration).reshape(-1)[
                       int(np.asarray(result.best).reshape(-1)[0])]),
                   "optimize_ms": 1e3 * seconds, "us_per_iteration": 1e6 * seconds / iterations,
                   "first_compile_and_run_s": compile_s})
      print(json.dumps(rows[-1]), file=sys.stderr, flush=True)

    # The cost's value and gradient alone for 2 candidates of the first query, in a loop of known length.
    problems, params, candidates = queries[0][1]
    one = jax.tree.map(lambda a: a[0], problems)
    pick = lambda tree: jax.tree.map(lambda a: a[0, :config.survivors], tree)
    x0 = jax.vmap(lambda q: jax.flatten_util.ravel_pytree(q)[0])(pick(params))
    _, unravel = jax.flatten_util.ravel_pytree(jax.tree.map(lambda a: a[0, 0], params))
    cands = pick(candidates)
    value_and_grad = jax.vmap(lambda x, c: jax.value_and_grad(lambda v: trajopt.objective(
        unravel(v), jnp.zeros(2), jnp.asarray(config.penalty_init), c, one, config))(x))
    loop_length = 200
    evaluations = jax.jit(lambda x: jax.lax.fori_loop(0, loop_length,
                                                      lambda i, x: x - 1e-9 * value_and_grad(x, cands)[1], x))
    jax.block_until_ready(evaluations(x0))
    rows.append({"variant": variant, "value_and_grad_us_of_2": 1e6 * median_seconds(lambda: evaluations(x0),
                                                                                   args.repeats) / loop_length})
    print(json.dumps(rows[-1]), file=sys.stderr, flush=True)

  summary = {"device": benchmarking.device_name(), "commit": benchmarking._source_commit(), "jax": jax.__version__,
             "seed": heldout.HELDOUT_SEED, "repeats": args.repeats, "rows": rows}
  os.makedirs(args.out, exist_ok=True)
  json.dump(summary, open(os.path.join(args.out, "fk_variants.json"), "w"), indent=1)


if __name__ == "__main__":
  main()
