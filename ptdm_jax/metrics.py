"""Benchmark metrics: the diversity score (D.S.) of a set of paths and the planning ratio (P.R.).

D.S. = 1 - mean_i IoU(V_i, union_j V_j), where V_i is the swept volume of path i: the voxels (0.1 m grid
over the room) whose centres lie inside one of the robot's collision spheres at one of the path's states.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np

from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib

VOXEL = 0.1


def swept_voxels(path: jax.Array, bounds_min: jax.Array, shape: tuple[int, int, int], resolution: float = VOXEL,
                 robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> jax.Array:
  """(X, Y, Z) bool occupancy of the collision spheres of every state of an (M, 10) path.

  Each sphere marks the voxels of a small stencil around it whose centres are within its radius, by
  scatter, so the cost is per sphere rather than per voxel.
  """
  radii = robot_lib.sphere_radii(robot)
  reach = int(np.ceil(float(np.max(np.asarray(robot.sphere_radius))) / resolution)) + 1
  offsets = jnp.stack(jnp.meshgrid(*[jnp.arange(-reach, reach + 1)] * 3, indexing="ij"), -1).reshape(-1, 3)
  centres = robot_lib.sphere_centres(path, robot).reshape(-1, 3)  # (M*12, 3)
  sphere_radius = jnp.tile(radii, path.shape[0])
  home = jnp.floor((centres - bounds_min) / resolution).astype(jnp.int32)
  cells = home[:, None] + offsets[None]  # (M*12, stencil, 3)
  cell_centres = bounds_min + (cells + 0.5) * resolution
  inside = jnp.linalg.norm(cell_centres - centres[:, None], axis=-1) <= sphere_radius[:, None]
  inside &= jnp.all((cells >= 0) & (cells < jnp.asarray(shape)), axis=-1)
  grid = jnp.zeros(shape, jnp.bool_)
  flat = cells.reshape(-1, 3)
  return grid.at[flat[:, 0], flat[:, 1], flat[:, 2]].max(inside.reshape(-1), mode="drop")


@functools.partial(jax.jit, static_argnums=(2, 3))
def _swept_volumes(paths: jax.Array, bounds_min: jax.Array, shape: tuple[int, int, int], resolution: float):
  return jax.vmap(swept_voxels, (0, None, None, None))(paths, bounds_min, shape, resolution)


def diversity_scores(paths: jax.Array, scene: scene_lib.Scene, counts, resolution: float = VOXEL) -> dict[int, float]:
  """{n: D.S. of the first n of (S, M, 10) paths} for each n in `counts`, from one pass over the swept volumes."""
  if not all(1 <= n <= len(paths) for n in counts):
    raise ValueError(f"counts: {list(counts)} must lie in 1..{len(paths)} (the paths given)")
  extent = np.asarray(scene.bounds_max) - np.asarray(scene.bounds_min)
  shape = tuple(int(n) for n in np.ceil(extent / resolution))
  volumes = np.asarray(_swept_volumes(jnp.asarray(paths), jnp.asarray(scene.bounds_min), shape, float(resolution)))
  scores = {}
  for n in counts:
    union = np.sum(np.any(volumes[:n], axis=0))
    iou = np.sum(volumes[:n], axis=(1, 2, 3)) / max(int(union), 1)  # V_i is inside the union
    scores[n] = float(1.0 - np.mean(iou))
  return scores


def diversity_score(paths: jax.Array, scene: scene_lib.Scene, resolution: float = VOXEL) -> float:
  """D.S. of (S, M, 10) paths in a scene's room (0: all identical, towards 1: disjoint)."""
  return diversity_scores(paths, scene, [len(paths)], resolution)[len(paths)]


def planning_ratio(durations: np.ndarray, classical_durations: np.ndarray) -> float | None:
  """Mean of T.D.(method) / T.D.(classical) over the problems both solved (NaN marks a failure)."""
  both = np.isfinite(durations) & np.isfinite(classical_durations)
  return float(np.mean(durations[both] / classical_durations[both])) if np.any(both) else None
