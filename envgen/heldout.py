"""Built-in held-out problem sets: fixed seeds that the data engine never uses.

The data engine draws chunk c of a run with seed s from `fold_in(key(s), c)`; held-out problems come
from `fold_in(key(HELDOUT_SEED), i)` with a seed far from any training seed, so they are never in a
training set generated with the default seeds (0, 1, 2, ...).
"""

from __future__ import annotations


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


def heldout_problems(family: str, num: int, seed: int = HELDOUT_SEED, batch: int = 64) -> list[scene_io.Problem]:
  """The first `num` valid held-out problems of a family (one per scene), deterministic in (family, seed)."""
  config = families.family_config(family)
  out, index = [], 0
  while len(out) < num:
    keys = jax.vmap(lambda i: jax.random.fold_in(jax.random.key(seed), i))(np.arange(index, index + batch))
    scenes, starts, goals, ok = jax.device_get(_draw(keys, config))
    for i in np.nonzero(ok)[0]:
      if len(out) < num:
        scene = scene_lib.index_scene(scenes, int(i))
        out.append(scene_io.Problem(f"{family}-heldout-{index + int(i)}", scene, np.asarray(starts[i], np.float64),
                                    np.asarray(goals[i], np.float64), extra={"family": family}))
    index += batch
  return out
