"""Signed-distance grids: the 3-D field the arm reads and the 2-D field the base reads.

A grid stores distances at cell centres; `origin` is the centre of cell (0, 0, 0). Lookups are
trilinear (bilinear in 2-D) with clamping at the border, and differentiable in the query point.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from ptdm_jax import geometry
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib

DEFAULT_RESOLUTION = 0.1
# Cells covering the default room; every planner builds grids of this shape (one compiled program).
DEFAULT_SHAPE = tuple(round((hi - lo) / DEFAULT_RESOLUTION) for lo, hi in zip(scene_lib.ROOM_MIN, scene_lib.ROOM_MAX))
_CORNERS = {d: np.array([[(c >> k) & 1 for k in range(d)] for c in range(2**d)]) for d in (2, 3)}


@struct.dataclass
class SdfGrid:
  """Distances (m) sampled at cell centres. `values` is (nx, ny, nz) or (nx, ny) for the planar field."""

  values: jax.Array
  origin: jax.Array  # (3,) or (2,): the centre of cell 0
  resolution: jax.Array  # scalar cell edge (m)


def check_room_fits(bounds_min, bounds_max, shape: tuple[int, ...] = DEFAULT_SHAPE,
                    resolution: float = DEFAULT_RESOLUTION) -> None:
  """Raises ValueError when a room is larger than the grids the planners build (they start at `bounds_min` and
  have a fixed shape, so a larger room would be cut off without a word)."""
  spans = [round(float(hi) - float(lo), 3) for lo, hi in zip(bounds_min, bounds_max)]
  covered = [round(n * resolution, 3) for n in shape]
  if any(span > c + 1e-6 for span, c in zip(spans, covered)):
    raise ValueError(f"bounds: the room spans {spans} m; the distance grids cover at most {covered} m")


def cell_centres(bounds_min: jax.Array, shape: tuple[int, ...], resolution: float) -> jax.Array:
  """(*shape, d) coordinates of the cell centres of a grid whose corner is `bounds_min`."""
  axes = [bounds_min[i] + (jnp.arange(n) + 0.5) * resolution for i, n in enumerate(shape)]
  return jnp.stack(jnp.meshgrid(*axes, indexing="ij"), axis=-1)


def build_sdf_grid(scene: scene_lib.Scene, shape: tuple[int, int, int] = DEFAULT_SHAPE,
                   resolution: float = DEFAULT_RESOLUTION) -> SdfGrid:
  """Samples the scene's exact 3-D SDF at the cell centres of a grid starting at the room's lower corner.

  Each primitive's distance is split into a part per column of cells (x, y) and a part per layer (z), combined
  per cell in a few operations: boxes are upright, and a cylinder's axial offset is a column term plus a layer
  term. Same values as `scene.scene_sdf` at every centre, 2.9-6.7x faster than evaluating it there (CPU, session 9).
  """
  xy = cell_centres(scene.bounds_min[:2], shape[:2], resolution).reshape(-1, 2)  # (C, 2) column centres
  heights = scene.bounds_min[2] + (jnp.arange(shape[2]) + 0.5) * resolution  # (L,) layer centres
  columns = _column_terms(scene, xy)
  # One layer at a time: the temporaries are (C, primitives) per scene, not (C, L, primitives).
  layers = jax.lax.map(lambda z: _layer_distances(scene, columns, z), heights)  # (L, C)
  values = layers.T.reshape(shape)
  return SdfGrid(values, scene.bounds_min + 0.5 * resolution, jnp.asarray(resolution, values.dtype))


def _column_terms(scene: scene_lib.Scene, xy: jax.Array) -> dict[str, jax.Array]:
  """The parts of every primitive's distance that depend on the column (x, y) only, each (C, slots)."""
  c, s = jnp.cos(scene.box_yaw), jnp.sin(scene.box_yaw)
  dx, dy = xy[:, None, 0] - scene.box_center[:, 0], xy[:, None, 1] - scene.box_center[:, 1]
  qx = jnp.abs(c * dx + s * dy) - 0.5 * scene.box_size[:, 0]  # box frame: the yaw undone
  qy = jnp.abs(-s * dx + c * dy) - 0.5 * scene.box_size[:, 1]
  sphere_sq = jnp.sum((xy[:, None] - scene.sphere_center[:, :2])**2, axis=-1)
  cyl_d = xy[:, None] - scene.cylinder_center[:, :2]  # (C, NC, 2)
  return {"box_out_sq": jnp.maximum(qx, 0.0)**2 + jnp.maximum(qy, 0.0)**2, "box_max": jnp.maximum(qx, qy),
          "sphere_sq": sphere_sq, "cyl_d": cyl_d,
          "cyl_along": jnp.sum(cyl_d * scene.cylinder_axis[:, :2], axis=-1)}


def _cylinder_distances(scene: scene_lib.Scene, columns: dict[str, jax.Array], z: jax.Array) -> jax.Array:
  """(C, cylinders) exact distances at height `z` of every column: the axial offset is a column term plus a layer
  term."""
  dz = z - scene.cylinder_center[:, 2]
  along = columns["cyl_along"] + dz * scene.cylinder_axis[:, 2]
  radial_xy = columns["cyl_d"] - along[..., None] * scene.cylinder_axis[:, :2]
  radial = jnp.sqrt(jnp.sum(radial_xy**2, axis=-1) + (dz - along * scene.cylinder_axis[:, 2])**2)
  qr, qa = radial - scene.cylinder_radius, jnp.abs(along) - 0.5 * scene.cylinder_height
  return jnp.sqrt(jnp.maximum(qr, 0.0)**2 + jnp.maximum(qa, 0.0)**2) + jnp.minimum(jnp.maximum(qr, qa), 0.0)


def _layer_distances(scene: scene_lib.Scene, columns: dict[str, jax.Array], z: jax.Array) -> jax.Array:
  """(C,) exact scene distances at height `z` of every column, from the column terms."""
  qz = jnp.abs(z - scene.box_center[:, 2]) - 0.5 * scene.box_size[:, 2]
  d_box = jnp.sqrt(columns["box_out_sq"] + jnp.maximum(qz, 0.0)**2) + jnp.minimum(
      jnp.maximum(columns["box_max"], qz), 0.0)
  d_sphere = jnp.sqrt(columns["sphere_sq"] + (z - scene.sphere_center[:, 2])**2) - scene.sphere_radius
  d_cyl = _cylinder_distances(scene, columns, z)
  return scene_lib.nearest_of_kinds(
      ((d_box, scene.box_mask), (d_sphere, scene.sphere_mask), (d_cyl, scene.cylinder_mask)), axis=-1)


def _planar_grid(scene: scene_lib.Scene, bounds_min: jax.Array, shape: tuple[int, int], resolution,
                 slab_height: float) -> jax.Array:
  """(nx, ny) `scene.base_sdf` over the slab z in [0, slab_height] at the cell centres, from the same column terms
  as the 3-D grid (2.3x faster than `base_sdf` at every centre on Mixed scenes, CPU, session 34)."""
  xy = cell_centres(bounds_min, shape, resolution).reshape(-1, 2)
  columns = _column_terms(scene, xy)
  box_in_slab, sphere_in_slab, section_radius, cyl_in_slab = scene_lib.slab_members(scene, slab_height)
  d_box = jnp.sqrt(columns["box_out_sq"]) + jnp.minimum(columns["box_max"], 0.0)  # the footprint rectangle
  d_sphere = jnp.sqrt(columns["sphere_sq"]) - section_radius
  d_cyl = functools.reduce(jnp.minimum, [_cylinder_distances(scene, columns, z)
                                         for z in scene_lib.slab_heights(slab_height)])
  return scene_lib.nearest_of_kinds(
      ((d_box, box_in_slab), (d_sphere, sphere_in_slab), (d_cyl, cyl_in_slab)), axis=-1).reshape(shape)


def build_base_grid(scene: scene_lib.Scene, shape: tuple[int, int] = DEFAULT_SHAPE[:2],
                    resolution: float = DEFAULT_RESOLUTION,
                    robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> SdfGrid:
  """Samples the planar base clearance field (`scene.base_sdf` over the base's height) on a 2-D grid."""
  values = _planar_grid(scene, scene.bounds_min[:2], shape, resolution, robot.base_height)
  return SdfGrid(values, scene.bounds_min[:2] + 0.5 * resolution, jnp.asarray(resolution, values.dtype))


def passage_grid(base_grid: SdfGrid, scene: scene_lib.Scene, robot: robot_lib.RobotSpec = robot_lib.DDMOMA
                 ) -> SdfGrid:
  """The base grid, lowered where the arm's fixed column would not fit: where it is >= base_radius, both the base
  cylinder and the column (obstacles below column_top, kept column_reach from the axis at any yaw) are clear.

  For choosing passages (routes, whether a start and goal connect): an obstacle that only the base clears (a box
  whose bottom is 0.486 m up in held-out cuboid problem 3 before session 22) leaves no way through for any arm
  posture. Not for the optimiser's cost, whose 3-D field keeps the column clear at its actual yaw, less
  conservatively. The column term sees the scene's primitives (not a mesh folded into `base_grid`).
  """
  column = _planar_grid(scene, base_grid.origin - 0.5 * base_grid.resolution, base_grid.values.shape,
                        base_grid.resolution, robot.column_top)
  return base_grid.replace(values=jnp.minimum(base_grid.values, column + robot.base_radius - robot.column_reach))


def _lerp_all(corners: jax.Array, frac: jax.Array) -> jax.Array:
  """Multilinear interpolation of (2,) * d corner values, axis j of `corners` being the offset along axis d - 1 - j
  (the highest axis first), at fractions `frac` (d,)."""
  for k in reversed(range(frac.shape[0])):
    corners = corners[0] + frac[k] * (corners[1] - corners[0])
  return corners


@jax.custom_jvp
def _multilinear(corners: jax.Array, frac: jax.Array) -> jax.Array:
  return _lerp_all(corners, frac)


# The gradient in the fractions comes with the value, from the same corners (the difference across each axis,
# interpolated along the others): one pass instead of the nested lerps' transpose. The optimiser reads
# this in every iteration (results/optimizer_trace_s28/).
@functools.partial(_multilinear.defjvp, symbolic_zeros=True)
def _multilinear_jvp(primals, tangents):
  corners, frac = primals
  corners_dot, frac_dot = tangents
  dims = frac.shape[0]
  value = _lerp_all(corners, frac)
  slope = jnp.stack([_lerp_all(corners[(slice(None),) * (dims - 1 - k) + (1,)]
                               - corners[(slice(None),) * (dims - 1 - k) + (0,)], jnp.delete(frac, k))
                     for k in range(dims)])
  tangent = jnp.zeros_like(value)
  if not isinstance(frac_dot, jax.custom_derivatives.SymbolicZero):
    tangent = tangent + geometry.dot(slope, frac_dot)
  if not isinstance(corners_dot, jax.custom_derivatives.SymbolicZero):
    tangent = tangent + _lerp_all(corners_dot, frac)
  return value, tangent


def lookup(grid: SdfGrid, point: jax.Array) -> jax.Array:
  """Multilinear interpolation of the grid at one point (3-D or 2-D, matching the grid); clamped at the border."""
  dims = grid.values.ndim
  shape = jnp.asarray(grid.values.shape)
  index = jnp.clip((point - grid.origin) / grid.resolution, 0.0, shape - 1.0)
  lower = jnp.clip(jnp.floor(index), 0, shape - 2).astype(jnp.int32)
  frac = index - lower
  corners = jnp.asarray(_CORNERS[dims])  # (2^d, d) of 0/1; corner c's bit k is its offset along axis k
  # One gather of all corners through flat indices.
  strides = jnp.asarray(np.cumprod((1,) + grid.values.shape[:0:-1])[::-1].copy(), jnp.int32)
  values = grid.values.reshape(-1)[jnp.sum((lower + corners) * strides, axis=-1)]
  return _multilinear(values.reshape((2,) * dims), frac)


def lookup_many(grid: SdfGrid, points: jax.Array) -> jax.Array:
  """`lookup` over a (..., d) array of points."""
  flat = points.reshape(-1, points.shape[-1])
  return jax.vmap(lookup, (None, 0))(grid, flat).reshape(points.shape[:-1])
