"""The planar base grid before and after session 34's change, same process: `scene.base_sdf` vmapped over the cell
centres (how `sdf.build_base_grid` sampled it until then) against the column-split construction it uses now, and
the 3-D grid beside them for scale.

  python results/gpu_s34/base_grid_ab.py --batch 1024 --out DIR

Writes DIR/base_grid_ab_<device>.json: per family, the median seconds of each over --repeats calls on the same
batch of scenes (seed --seed) after a compiling call, and the largest difference between the two planar grids.
"""
import argparse
import sys

import jax
import jax.numpy as jnp

from envgen import families
from ptdm_jax import benchmarking, robot, sdf
from ptdm_jax import scene as scene_lib


def pointwise_base_grid(scene):
  """The planar field as sampled before session 34: `base_sdf` at every cell centre."""
  centres = sdf.cell_centres(scene.bounds_min[:2], sdf.DEFAULT_SHAPE[:2], sdf.DEFAULT_RESOLUTION).reshape(-1, 2)
  field = jax.vmap(scene_lib.base_sdf, (None, 0, None))(scene, centres, robot.DDMOMA.base_height)
  return field.reshape(sdf.DEFAULT_SHAPE[:2])


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
  parser.add_argument("--batch", type=int, default=1024)
  parser.add_argument("--repeats", type=int, default=5)
  parser.add_argument("--seed", type=int, default=0)
  parser.add_argument("--families", default=",".join(families.FAMILIES))
  parser.add_argument("--out", default="results")
  args = parser.parse_args(argv)
  result = {"seed": args.seed, "batch": args.batch, "repeats": args.repeats, "families": {}}
  programs = {"base_pointwise_s": jax.jit(jax.vmap(pointwise_base_grid)),
              "base_columns_s": jax.jit(lambda s: jax.vmap(sdf.build_base_grid)(s).values),
              "grid_3d_s": jax.jit(lambda s: jax.vmap(sdf.build_sdf_grid)(s).values)}
  for name in args.families.split(","):
    keys = jax.random.split(jax.random.key(args.seed), args.batch)
    scenes = jax.jit(jax.vmap(families.generate, (0, None)), static_argnums=1)(keys, families.family_config(name))
    row = {key: benchmarking.median_seconds(lambda: fn(scenes), repeats=args.repeats) for key, fn in programs.items()}
    row["max_abs_difference_m"] = float(jnp.max(jnp.abs(programs["base_pointwise_s"](scenes)
                                                        - programs["base_columns_s"](scenes))))
    row["base_speedup"] = row["base_pointwise_s"] / row["base_columns_s"]
    result["families"][name] = row
    print(name, {k: round(v, 5) for k, v in row.items()}, file=sys.stderr)
    benchmarking.write_result("base_grid_ab", result, args.out)  # after each family: a run cut short keeps it
  return 0


if __name__ == "__main__":
  sys.exit(main())
