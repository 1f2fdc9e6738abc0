"""Foundation throughput: scenes + SDF grids per second, FK states per second, MJX-validated states per second.

  python -m experiments.bench_foundation [--scene-batch 1024] [--fk-batch 100000] [--referee-states 4096]

Writes results/foundation_<device>.json (device, seed, medians).
"""

from __future__ import annotations

import argparse
import sys

import jax

from envgen import families
from ptdm_jax import benchmarking, robot, sdf, validate


def scenes_only(keys, config):
  return jax.vmap(families.generate, (0, None))(keys, config)


def grids_only(scenes):
  return jax.vmap(sdf.build_sdf_grid)(scenes).values, jax.vmap(sdf.build_base_grid)(scenes).values


def scenes_with_grids(keys, config):
  """Scenes of one family with their 3-D and planar distance grids, for a batch of keys."""
  scenes = scenes_only(keys, config)
  return scenes, *grids_only(scenes)


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--scene-batch", type=int, default=1024)
  parser.add_argument("--fk-batch", type=int, default=100_000)
  parser.add_argument("--referee-states", type=int, default=4096)
  parser.add_argument("--repeats", type=int, default=5)
  parser.add_argument("--seed", type=int, default=0)
  parser.add_argument("--families", default=",".join(families.FAMILIES))
  args = parser.parse_args(argv)
  print(f"device: {benchmarking.device_name()}", file=sys.stderr)
  result = {"seed": args.seed, "scene_batch": args.scene_batch, "fk_batch": args.fk_batch,
            "referee_states": args.referee_states, "scenes_with_grids_per_s": {}}

  # The two stages apart as well, to say which one limits the figure.
  result["scenes_only_per_s"], result["grids_only_per_s"] = {}, {}
  both, generate, grids = jax.jit(scenes_with_grids), jax.jit(scenes_only), jax.jit(grids_only)
  for name in args.families.split(","):
    config = families.family_config(name)
    keys = jax.random.split(jax.random.key(args.seed), args.scene_batch)
    scenes = generate(keys, config)
    for key, fn in (("scenes_with_grids_per_s", lambda: both(keys, config)),
                    ("scenes_only_per_s", lambda: generate(keys, config)), ("grids_only_per_s", lambda: grids(scenes))):
      result[key][name] = args.scene_batch / benchmarking.median_seconds(fn, repeats=args.repeats)
    print(f"{name}: {result['scenes_with_grids_per_s'][name]:,.0f} scenes + SDF grids / s (scenes alone "
          f"{result['scenes_only_per_s'][name]:,.0f} / s, grids alone {result['grids_only_per_s'][name]:,.0f} / s)",
          file=sys.stderr)

  # Two output layouts of the same centres: (B, 12, 3) as the planner uses them, and batch-minor (12, 3, B), whose
  # every coordinate row is contiguous (wider stores). FK takes well under a millisecond, so more repeats.
  states = robot.random_states(jax.random.key(args.seed), args.fk_batch)
  result["fk_repeats"] = max(args.repeats, 20)
  variants = [("fk_states_per_s", 0, None), ("fk_states_per_s_batch_minor", 2, None)]
  if jax.default_backend() == "gpu":  # FK as the planner's optimiser runs it there, and without its barriers
    variants.append(("fk_states_per_s_no_barriers", 0, False))
  for key, out_axes, materialise in variants:
    centres = lambda s: robot.forward_kinematics(s, materialise_frames=materialise).sphere_centres
    fk = jax.jit(jax.vmap(centres, out_axes=out_axes))
    result[key] = args.fk_batch / benchmarking.median_seconds(lambda: fk(states), repeats=result["fk_repeats"])
  print("FK: " + ", ".join(f"{result[key]:,.0f} states / s ({key})" for key, _, _ in variants), file=sys.stderr)

  result["referee_states_per_s"] = validate.benchmark_referee(args.referee_states, seed=args.seed,
                                                              repeats=args.repeats)
  path = benchmarking.write_result("foundation", result)
  print(f"wrote {path}", file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
