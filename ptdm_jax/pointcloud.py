"""Obstacle-surface point clouds, area-weighted, and the task frame the network sees them in."""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ptdm_jax import geometry
from ptdm_jax import scene as scene_lib

NUM_POINTS = 4096
# Candidates drawn per kept point: surface outside the room (outer wall faces, cylinder ends past the
# ceiling) and faces on the floor are discarded, so more are drawn than kept.
_OVERSAMPLE = 2


def sample_surface_points(scene: scene_lib.Scene, key: jax.Array, num_points: int = NUM_POINTS) -> jax.Array:
  """(num_points, 3) world-frame points uniform over the visible obstacle surface inside the room.

  Each point picks a primitive with probability proportional to its surface area, then a uniform point
  on it. Points outside the room bounds or lying on the floor (z ~ 0) are replaced by kept ones, so the
  shape is fixed; an empty scene gives all points at the room's lower corner. The same scene padded to any
  capacity gives the same points: a primitive is picked by inverse CDF over the slots' areas, to which empty
  slots add nothing (a categorical draw's Gumbel noise per slot would change with their number).
  """
  nb, ns, nc = scene.capacity
  areas = jnp.concatenate([
      jnp.where(scene.box_mask, jax.vmap(geometry.box_area)(scene.box_size), 0.0),
      jnp.where(scene.sphere_mask, jax.vmap(geometry.sphere_area)(scene.sphere_radius), 0.0),
      jnp.where(scene.cylinder_mask,
                jax.vmap(geometry.cylinder_area)(scene.cylinder_radius, scene.cylinder_height), 0.0),
  ])
  num_candidates = _OVERSAMPLE * num_points
  k_pick, k_surface = jax.random.split(key)
  cumulative = jnp.cumsum(areas)
  target = jax.random.uniform(k_pick, (num_candidates,)) * cumulative[-1]
  slot = jnp.minimum(jnp.searchsorted(cumulative, target, side="right"), areas.shape[0] - 1)
  keys = jax.random.split(k_surface, num_candidates)

  def one(slot_index, k):
    b = jnp.clip(slot_index, 0, nb - 1)
    s = jnp.clip(slot_index - nb, 0, ns - 1)
    c = jnp.clip(slot_index - nb - ns, 0, nc - 1)
    on_box = geometry.sample_box_surface(k, scene.box_center[b], scene.box_size[b], scene.box_yaw[b])
    on_sphere = geometry.sample_sphere_surface(k, scene.sphere_center[s], scene.sphere_radius[s])
    on_cyl = geometry.sample_cylinder_surface(k, scene.cylinder_center[c], scene.cylinder_axis[c],
                                              scene.cylinder_radius[c], scene.cylinder_height[c])
    return jnp.where(slot_index < nb, on_box, jnp.where(slot_index < nb + ns, on_sphere, on_cyl))

  candidates = jax.vmap(one)(slot, keys)
  keep = (jnp.all(candidates >= scene.bounds_min, axis=-1) & jnp.all(candidates <= scene.bounds_max, axis=-1)
          & (candidates[:, 2] > 1e-4) & (jnp.sum(areas) > 0.0))
  # Kept candidates first (stable), then cycle through them to fill the fixed shape.
  order = jnp.argsort(~keep, stable=True)
  num_kept = jnp.maximum(jnp.sum(keep), 1)
  picked = order[jnp.arange(num_points) % num_kept]
  return jnp.where(jnp.any(keep), candidates[picked], jnp.broadcast_to(scene.bounds_min, (num_points, 3)))


def task_frame_transform(start: jax.Array, goal: jax.Array) -> tuple[jax.Array, jax.Array]:
  """(rotation (3, 3), translation (3,)) mapping world points to the task frame.

  The task frame has its origin at the start base position on the floor and +x pointing from the
  start towards the goal: `p_task = rotation @ (p_world - translation)`.
  """
  direction = goal[:2] - start[:2]
  alpha = jnp.arctan2(direction[1], direction[0])
  return geometry.yaw_matrix(-alpha), jnp.array([start[0], start[1], 0.0])


def to_task_frame(points_world: jax.Array, start: jax.Array, goal: jax.Array) -> jax.Array:
  """(N, 3) world points expressed in the task frame of (start, goal)."""
  rotation, translation = task_frame_transform(start, goal)
  return (points_world - translation) @ rotation.T


def task_point_cloud(scene: scene_lib.Scene, key: jax.Array, start: jax.Array, goal: jax.Array,
                     num_points: int = NUM_POINTS) -> jax.Array:
  """The network's obstacle input: (num_points, 3) surface points in the task frame."""
  return to_task_frame(sample_surface_points(scene, key, num_points), start, goal)
