"""The trained network as a path sampler: PTDM (proposed), vanilla DDPM and anchor-based ATDM.

`LearnedModel` bundles what a checkpoint folder holds: the network definition, its parameters, the
primitive library and the normaliser, and the diffusion settings. The samplers take one task and
return `num_samples` world-frame paths (64, 10); vmap them over tasks.
"""

from __future__ import annotations

from typing import Any

import flax
import jax
import jax.numpy as jnp

from ptdm_jax import diffusion, features, losses, primitives
from ptdm_jax import scene as scene_lib
from ptdm_jax import trajectory as traj_lib
from ptdm_jax.models import PTDMNetwork

@flax.struct.dataclass
class LearnedModel:
  network: PTDMNetwork = flax.struct.field(pytree_node=False)
  params: Any
  library: primitives.PrimitiveLibrary
  normaliser: primitives.Normaliser
  schedule: diffusion.Schedule
  truncate_step: int = flax.struct.field(pytree_node=False, default=49)  # PTDM starts at t = 49
  eta: float = flax.struct.field(pytree_node=False, default=0.1)

  @property
  def primitives_standardised(self) -> jax.Array:
    """(K, 64, 11) the primitive library in the network's standardised space."""
    return primitives.standardise(self.normaliser, self.library.paths)


def encode(model: LearnedModel, inputs: features.TaskInputs) -> tuple[jax.Array, jax.Array]:
  """Condition tokens (M, d) and primitive logits (K,) of one task."""
  batched = jax.tree.map(lambda x: x[None], inputs)
  condition = model.network.apply(model.params, *batched, method=PTDMNetwork.encode)
  return condition[0], model.network.apply(model.params, condition, method=PTDMNetwork.classify)[0]


def _denoise_chain(model: LearnedModel, condition: jax.Array, x_start: jax.Array, timesteps: tuple[int, ...],
                   key: jax.Array) -> jax.Array:
  """Runs DDIM from each start (S, 64, 11) along `timesteps`; returns standardised x0 (S, 64, 11)."""

  def denoise_fn(x, t):
    return model.network.apply(model.params, x[None], t[None], condition[None], method=PTDMNetwork.denoise)[0]

  def one(x, k):
    return diffusion.sample(model.schedule, denoise_fn, x, timesteps, k, model.eta)

  return jax.vmap(one)(x_start, jax.random.split(key, x_start.shape[0]))


def _to_world(model: LearnedModel, paths_standardised: jax.Array, start: jax.Array, goal: jax.Array) -> jax.Array:
  shot = primitives.unstandardise(model.normaliser, paths_standardised)
  return jax.vmap(primitives.unshoot, (0, None, None))(shot, start, goal)


def spread_order(logits: jax.Array, base_paths: jax.Array, spread: float) -> jax.Array:
  """(K,) primitive indices, greedily: the most probable primitive whose (64, 2) base path `base_paths[k]`
  keeps a mean distance >= `spread` (m) from each one taken so far, or, when none does, the most probable left.
  With spread 0 it is the order of probability; every prefix is itself such a greedy choice."""
  num = logits.shape[0]
  distance = jnp.mean(jnp.linalg.norm(base_paths[:, None] - base_paths[None], axis=-1), axis=-1)  # (K, K)

  def take(carry, _):
    taken, nearest = carry  # (K,) taken so far; distance of each primitive to the nearest taken one
    free = ~taken
    far = free & (nearest >= spread)
    pick = jnp.argmax(jnp.where(jnp.where(jnp.any(far), far, free), logits, -jnp.inf))
    return (taken.at[pick].set(True), jnp.minimum(nearest, distance[pick])), pick

  _, order = jax.lax.scan(take, (jnp.zeros(num, bool), jnp.full(num, jnp.inf, base_paths.dtype)), None, length=num)
  return order


def sample_ptdm(model: LearnedModel, inputs: features.TaskInputs, start, goal, key, num_samples: int,
                num_steps: int = 2, first: jax.Array | int = 0, spread: float = 0.0) -> jax.Array:
  """(num_samples, 64, 10) paths: the primitives of ranks first, first + 1, ... (a retry takes the next ones;
  `first` may be traced), each noised to the truncation step and denoised in `num_steps` DDIM steps. The rank
  is by probability, or with `spread` > 0 (m) by `spread_order` on the primitives' world-frame base paths."""
  condition, logits = encode(model, inputs)
  if spread > 0:
    world = jax.vmap(primitives.unshoot, (0, None, None))(model.library.paths, start, goal)
    ranked = spread_order(logits, world[..., :2], spread)
  else:
    ranked = jax.lax.top_k(logits, logits.shape[-1])[1]
  top = jax.lax.dynamic_slice_in_dim(ranked, first, num_samples)
  k_noise, k_chain = jax.random.split(key)
  noise = jax.random.normal(k_noise, (num_samples,) + model.library.paths.shape[1:])
  x_start = jax.vmap(diffusion.ptdm_start, (None, 0, None, 0))(
      model.schedule, model.primitives_standardised[top], model.truncate_step, noise)
  timesteps = diffusion.truncated_timesteps(model.truncate_step, num_steps)
  return _to_world(model, _denoise_chain(model, condition, x_start, timesteps, k_chain), start, goal)


def sample_ddpm(model: LearnedModel, inputs: features.TaskInputs, start, goal, key, num_samples: int,
                num_steps: int = 50) -> jax.Array:
  """(num_samples, 64, 10) paths from Gaussian noise over the full schedule, DDIM with `num_steps` steps."""
  condition, _ = encode(model, inputs)
  k_noise, k_chain = jax.random.split(key)
  x_start = diffusion.gaussian_start((num_samples,) + model.library.paths.shape[1:], k_noise)
  timesteps = diffusion.ddpm_timesteps(model.schedule.num_steps, num_steps)
  return _to_world(model, _denoise_chain(model, condition, x_start, timesteps, k_chain), start, goal)


def sample_atdm(model: LearnedModel, inputs: features.TaskInputs, start, goal, key, num_samples: int,
                num_steps: int = 2, scene: scene_lib.Scene | None = None, first: jax.Array | int = 0) -> jax.Array:
  """(num_samples, 64, 10) paths, anchor-based (DiffusionDrive-style): every primitive is noised and
  denoised, each result is scored, and those of score ranks first, first + 1, ... are kept. The score is
  the safe loss on the scene plus the path's base length in the shot frame (lower is better); with no
  scene, the classifier's probability of the anchor."""
  condition, logits = encode(model, inputs)
  anchors = model.primitives_standardised
  k_noise, k_chain = jax.random.split(key)
  x_start = jax.vmap(diffusion.ptdm_start, (None, 0, None, 0))(
      model.schedule, anchors, model.truncate_step, jax.random.normal(k_noise, anchors.shape))
  timesteps = diffusion.truncated_timesteps(model.truncate_step, num_steps)
  denoised = _denoise_chain(model, condition, x_start, timesteps, k_chain)
  paths = _to_world(model, denoised, start, goal)
  if scene is None:
    score = logits
  else:
    shot = primitives.unstandardise(model.normaliser, denoised)
    length = jnp.sum(jnp.linalg.norm(jnp.diff(shot[..., :2], axis=-2), axis=-1), axis=-1)
    score = -(jax.vmap(losses.safe_loss, (None, 0))(scene, paths) + length)
  return paths[jax.lax.dynamic_slice_in_dim(jax.lax.top_k(score, score.shape[-1])[1], first, num_samples)]


def prune(path: jax.Array, spacing: float) -> jax.Array:
  """(M, 10) path thinned to waypoints more than `spacing` (m, in xy) from the last kept one (the start
  and the goal always kept), then resampled back to M states uniform in arc length."""
  def step(last_xy, xy):
    keep = jnp.linalg.norm(xy - last_xy) > spacing
    return jnp.where(keep, xy, last_xy), keep

  _, keep = jax.lax.scan(step, path[0, :2], path[1:, :2])
  keep = jnp.concatenate([jnp.array([True]), keep]).at[-1].set(True)
  order = jnp.argsort(~keep, stable=True)  # kept indices first, in path order
  kept = jnp.where((jnp.arange(path.shape[0]) < jnp.sum(keep))[:, None], path[order], path[-1])
  return traj_lib.resample_by_arc_length(kept, path.shape[0])
