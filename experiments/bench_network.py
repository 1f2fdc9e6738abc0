"""Network speed: PTDM inference (encoder + 2 DDIM steps, 5 samples) and training samples/s.

  python -m experiments.bench_network [--config cuboids] [--batch 256] [--samples 5] [--train-batch 64]

Weights do not change the cost, so the network is freshly initialised; inputs are held-out problems of
the family. Inference latency is at batch 1 (one query), throughput at --batch queries per call; training
is the full step (batch assembly with fresh point clouds, all primitive branches, geometric losses).
Writes results/network_<device>.json.
"""

from __future__ import annotations

import argparse
import sys

import jax
import jax.numpy as jnp
import numpy as np

from envgen import heldout
from experiments import configs
from ptdm_jax import benchmarking, features, learned, primitives, train
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib


def _problems(family: str, num: int):
  problems = heldout.heldout_problems(family, num)
  scenes = scene_lib.pad_and_stack([p.scene for p in problems])
  return scenes, jnp.asarray(np.stack([p.start for p in problems]), jnp.float32), \
      jnp.asarray(np.stack([p.goal for p in problems]), jnp.float32)


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--config", default="cuboids")
  parser.add_argument("--batch", type=int, default=256)
  parser.add_argument("--samples", type=int, default=5)
  parser.add_argument("--train-batch", type=int, default=64)
  parser.add_argument("--repeats", type=int, default=5)
  args = parser.parse_args(argv)
  config = configs.get(args.config)
  config.train.batch_size = args.train_batch
  print(f"device: {benchmarking.device_name()}", file=sys.stderr)
  scenes, starts, goals = _problems(config.family, args.batch)
  network = train.make_network(config).clone(dropout=0.0)
  optimizer, mesh = train.make_optimizer(config), train.make_mesh()
  state = train.init_state(network, optimizer, config, mesh)
  # A library and normaliser of the right shapes (straight-line primitives): the cost does not depend on them.
  shot = jax.vmap(primitives.shoot)(jnp.linspace(starts, goals, robot_lib.PATH_WAYPOINTS, axis=1), starts, goals)
  normaliser = primitives.fit_normaliser(shot)
  library = primitives.PrimitiveLibrary(jnp.broadcast_to(shot[:1], (config.primitives.num,) + shot.shape[1:]))
  model = train.make_model(network, state.params, library, normaliser, config)

  def plan_samples(model, scene, start, goal, key):
    k_points, k_sample = jax.random.split(key)
    inputs = features.task_inputs(scene, k_points, start, goal, config.num_points)
    return learned.sample_ptdm(model, inputs, start, goal, k_sample, args.samples, config.diffusion.sample_steps)

  sample = jax.jit(jax.vmap(plan_samples, (None, 0, 0, 0, 0)))
  keys = jax.random.split(jax.random.key(0), args.batch)
  one = jax.tree.map(lambda x: x[:1], (scenes, starts, goals, keys))
  latency = benchmarking.median_seconds(lambda: sample(model, *one), repeats=args.repeats)
  throughput = args.batch / benchmarking.median_seconds(lambda: sample(model, scenes, starts, goals, keys),
                                                         repeats=args.repeats)
  print(f"inference: {1e3 * latency:.2f} ms per query at batch 1, {throughput:,.0f} queries/s at batch {args.batch}"
        f" ({args.samples} samples each)", file=sys.stderr)
  result = {"config": args.config, "d_model": config.model.d_model, "num_points": config.num_points,
            "samples": args.samples, "latency_ms_batch1": 1e3 * latency, "batch": args.batch,
            "queries_per_s": throughput, "samples_per_s": throughput * args.samples,
            "train_batch": args.train_batch, "train_samples_per_s": None, "seed": 0}
  # Written now and again after training: a time limit during the training part (its cold compile took
  # over two minutes on a GPU in session 9) then still leaves the inference figures.
  benchmarking.write_result("network", result)

  # Training: a split of the same problems with straight expert paths (shapes are what matter).
  split = train.Split(scenes=scenes, start=starts, goal=goals, target=primitives.standardise(normaliser, shot),
                      label=jnp.zeros(args.batch, jnp.int32))
  batch_fn = train.make_batch_fn(config, mesh)
  step = train.make_train_step(network, optimizer, train.make_schedule(config), config, mesh)

  def train_steps(state, n=5):
    for i in range(n):
      batch_key, loss_key = train.step_keys(jax.random.key(1), i)
      state, metrics = step(state, batch_fn(split, batch_key), library, normaliser, loss_key)
    return state, metrics

  state, _ = jax.block_until_ready(train_steps(state, 1))
  holder = [state]

  def run():
    holder[0], metrics = train_steps(holder[0])
    return metrics

  train_rate = 5 * args.train_batch / benchmarking.median_seconds(run, repeats=max(2, args.repeats // 2), warmup=0)
  print(f"training: {train_rate:,.0f} samples/s at batch {args.train_batch}", file=sys.stderr)
  result["train_samples_per_s"] = train_rate
  print(f"wrote {benchmarking.write_result('network', result)}", file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
