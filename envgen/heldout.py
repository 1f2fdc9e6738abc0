"""Built-in held-out problem sets: fixed seeds that the data engine never uses.

The data engine draws chunk c of a run with seed s from `fold_in(key(s), c)`; held-out problems come
from `fold_in(key(HELDOUT_SEED), i)` with a seed far from any training seed, so they are never in a
training set generated with the default seeds (0, 1, 2, ...).

The first SHIPPED problems of each family are also in `assets/heldout/<family>.jsonl` (the problem file format
of design.md, for `experiments.plan --problems`), read instead of drawn: drawing compiles the scene and problem
samplers once per family (~10 s each on a 2-core CPU), which a benchmark's first run would pay. They are rewritten
by `python -m envgen.heldout` and tested against a fresh draw.
"""

from __future__ import annotations

import argparse
import os
import sys

import jax
import numpy as np

from envgen import families
from envgen import problems as problems_lib
from envgen import scene_io
from ptdm_jax import scene as scene_lib

HELDOUT_SEED = 90_210


@jax.jit
def _draw(keys, family_config):
  k_scene, k_problem = jax.vmap(jax.random.split, out_axes=1)(keys)
  scenes = jax.vmap(families.generate, (0, None))(k_scene, family_config)
  starts, goals, ok = jax.vmap(problems_lib.sample_problem)(k_problem, scenes)
  return scenes, starts, goals, ok


SHIPPED = 100  # problems per family in assets/heldout (~0.6 MB a family)
SHIPPED_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "assets", "heldout")


def heldout_problems(family: str, num: int, seed: int = HELDOUT_SEED, batch: int = 64,
                     shipped: bool = True) -> list[scene_io.Problem]:
  """The first `num` valid held-out problems of a family (one per scene), deterministic in (family, seed); their
  scenes padded canonically to the family's capacity (`scene.pad_scene`). With `shipped`, read from
  assets/heldout where that file holds them (the same problems: `tests/test_heldout.py`)."""
  config = families.family_config(family)
  capacity = jax.eval_shape(families.generate, jax.random.key(0), config).capacity  # from shapes alone, no compile
  path = os.path.join(SHIPPED_DIR, f"{family}.jsonl")
  if shipped and seed == HELDOUT_SEED and num <= SHIPPED and os.path.isfile(path):
    problems = scene_io.read_problems(path, capacity=capacity, check=False)[:num]  # checked when drawn
    if len(problems) == num:
      return problems
  out, index = [], 0
  while len(out) < num:
    keys = jax.vmap(lambda i: jax.random.fold_in(jax.random.key(seed), i))(np.arange(index, index + batch))
    scenes, starts, goals, ok = jax.device_get(_draw(keys, config))
    for i in np.nonzero(ok)[0]:
      if len(out) < num:
        scene = scene_lib.pad_scene(scene_lib.index_scene(scenes, int(i)), capacity)
        out.append(scene_io.Problem(f"{family}-heldout-{index + int(i)}", scene, np.asarray(starts[i], np.float64),
                                    np.asarray(goals[i], np.float64), extra={"family": family}))
    index += batch
  return out


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description="Writes the first SHIPPED held-out problems of each family to "
                                   "assets/heldout/<family>.jsonl.")
  parser.add_argument("--families", default=",".join(families.FAMILIES))
  parser.add_argument("--out", default=SHIPPED_DIR)
  args = parser.parse_args(argv)
  os.makedirs(args.out, exist_ok=True)
  for family in args.families.split(","):
    path = os.path.join(args.out, f"{family}.jsonl")
    scene_io.write_problems(path, heldout_problems(family, SHIPPED, shipped=False))
    print(f"wrote {path}", file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
