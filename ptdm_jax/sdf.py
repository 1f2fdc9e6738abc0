"""Signed-distance grids: the 3-D field the arm reads and the 2-D field the base reads.

A grid stores distances at cell centres; `origin` is the centre of cell (0, 0, 0). Lookups are
trilinear (bilinear in 2-D) with clamping at the border, and differentiable in the query point.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib

DEFAULT_SHAPE = (100, 100, 16)
DEFAULT_RESOLUTION = 0.1
GRID_SLICE = 10_000  # points evaluated together while building a 3-D grid
_CORNERS = {d: np.array([[(c >> k) & 1 for k in range(d)] for c in range(2**d)]) for d in (2, 3)}


@struct.dataclass
class SdfGrid:
  """Distances (m) sampled at cell centres. `values` is (nx, ny, nz) or (nx, ny) for the planar field."""

  values: jax.Array
  origin: jax.Array  # (3,) or (2,): the centre of cell 0
  resolution: jax.Array  # scalar cell edge (m)


def cell_centres(bounds_min: jax.Array, shape: tuple[int, ...], resolution: float) -> jax.Array:
  """(*shape, d) coordinates of the cell centres of a grid whose corner is `bounds_min`."""
  axes = [bounds_min[i] + (jnp.arange(n) + 0.5) * resolution for i, n in enumerate(shape)]
  return jnp.stack(jnp.meshgrid(*axes, indexing="ij"), axis=-1)


def build_sdf_grid(scene: scene_lib.Scene, shape: tuple[int, int, int] = DEFAULT_SHAPE,
                   resolution: float = DEFAULT_RESOLUTION) -> SdfGrid:
  """Samples the scene's exact 3-D SDF at the cell centres of a grid starting at the room's lower corner."""
  points = cell_centres(scene.bounds_min, shape, resolution).reshape(-1, 3)
  # In slices of points: all at once held ~230 MB per scene of per-primitive temporaries (1 GiB-scale
  # per batch of a few scenes), which capped the data engine's batch on the GPU.
  values = jax.lax.map(lambda p: scene_lib.scene_sdf(scene, p), points, batch_size=GRID_SLICE).reshape(shape)
  return SdfGrid(values, scene.bounds_min + 0.5 * resolution, jnp.asarray(resolution, values.dtype))


def build_base_grid(scene: scene_lib.Scene, shape: tuple[int, int] = DEFAULT_SHAPE[:2],
                    resolution: float = DEFAULT_RESOLUTION,
                    robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> SdfGrid:
  """Samples the planar base clearance field (`scene.base_sdf` over the base's height) on a 2-D grid."""
  points = cell_centres(scene.bounds_min[:2], shape, resolution).reshape(-1, 2)
  values = jax.vmap(scene_lib.base_sdf, (None, 0, None))(scene, points, robot.base_height).reshape(shape)
  return SdfGrid(values, scene.bounds_min[:2] + 0.5 * resolution, jnp.asarray(resolution, values.dtype))


def lookup(grid: SdfGrid, point: jax.Array) -> jax.Array:
  """Multilinear interpolation of the grid at one point (3-D or 2-D, matching the grid); clamped at the border."""
  dims = grid.values.ndim
  shape = jnp.asarray(grid.values.shape)
  index = jnp.clip((point - grid.origin) / grid.resolution, 0.0, shape - 1.0)
  lower = jnp.clip(jnp.floor(index), 0, shape - 2).astype(jnp.int32)
  frac = index - lower
  corners = jnp.asarray(_CORNERS[dims])  # (2^d, d) of 0/1
  weights = jnp.prod(jnp.where(corners == 1, frac, 1.0 - frac), axis=-1)
  # One gather of all corners through flat indices.
  strides = jnp.asarray(np.cumprod((1,) + grid.values.shape[:0:-1])[::-1].copy(), jnp.int32)
  flat = jnp.sum((lower + corners) * strides, axis=-1)
  return jnp.dot(weights, grid.values.reshape(-1)[flat])


def lookup_many(grid: SdfGrid, points: jax.Array) -> jax.Array:
  """`lookup` over a (..., d) array of points."""
  flat = points.reshape(-1, points.shape[-1])
  return jax.vmap(lookup, (None, 0))(grid, flat).reshape(points.shape[:-1])
