"""Triangle-mesh obstacles (real scans, GLB/OBJ/STL through trimesh) in the same SDF and point-cloud path.

A scene file's optional "meshes" entries (see `scene_io.mesh_entries`) are loaded with trimesh, moved
by their poses and merged into one world-frame mesh. From it:

- `mesh_sdf_grid`: the exact signed distance at the cell centres of the same grid as
  `ptdm_jax.sdf.build_sdf_grid` (origin = bounds_min + res / 2), positive outside. The unsigned
  part is the exact point-triangle distance; the sign comes from the generalised winding number
  (inside where it is above 1/2). Watertight, consistently oriented meshes are assumed: for an open
  mesh the sign is only a guess, and a warning says so. trimesh's own `signed_distance` is not used:
  it needs rtree (not installed here) and is positive inside, the opposite of our convention.
- `mesh_base_grid`: the base's planar field, the minimum of the 3-D field over four heights in the
  base's slab (the same construction `scene.base_sdf` uses for tilted cylinders).
- `mesh_surface_points`: area-weighted surface samples (`trimesh.sample.sample_surface`).
- `scene_sdf_grid`, `scene_base_grid`, `scene_surface_points`: primitives and meshes together
  (elementwise minimum of the grids; points split between them by surface area).

The distance work is a jitted brute force over all triangles (points are processed in batches), so
it suits meshes of up to some ten thousand triangles on CPU; decimate bigger scans first.
"""

from __future__ import annotations

import os
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import trimesh

from envgen import scene_io
from ptdm_jax import geometry
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib
from ptdm_jax import sdf as sdf_lib
from ptdm_jax import pointcloud

# Point-triangle pairs evaluated per batch: bounds memory to a few hundred MB.
_PAIRS_PER_BATCH = 1 << 22

# Compiled primitive paths (the library functions are plain; these are called once per scene here).
_build_sdf_grid = jax.jit(sdf_lib.build_sdf_grid, static_argnames=("shape", "resolution"))
_build_base_grid = jax.jit(sdf_lib.build_base_grid, static_argnames=("shape", "resolution", "robot"))
_sample_surface_points = jax.jit(pointcloud.sample_surface_points, static_argnames=("num_points",))


def load_mesh(entry: scene_io.MeshEntry, field: str = "meshes[0]") -> trimesh.Trimesh:
  """One mesh file (anything trimesh reads: GLB/GLTF scenes are flattened) in world coordinates."""
  if not os.path.isfile(entry.file):
    raise ValueError(f"{field}.file: no such file {entry.file!r}")
  try:
    mesh = trimesh.load(entry.file, force="mesh")
  except Exception as err:  # trimesh raises many types for unreadable files
    raise ValueError(f"{field}.file: cannot read {entry.file!r} as a mesh ({err})") from err
  if not isinstance(mesh, trimesh.Trimesh) or len(mesh.faces) == 0:
    raise ValueError(f"{field}.file: {entry.file!r} holds no triangles")
  if not mesh.is_watertight:
    warnings.warn(f"{field}: {entry.file!r} is not watertight; its inside/outside sign may be wrong")
  mesh = mesh.copy()
  mesh.apply_transform(entry.pose)
  return mesh


def load_meshes(entries: list[scene_io.MeshEntry]) -> trimesh.Trimesh | None:
  """All entries merged into one world-frame mesh, or None when there are none."""
  meshes = [load_mesh(e, f"meshes[{i}]") for i, e in enumerate(entries)]
  if not meshes:
    return None
  return meshes[0] if len(meshes) == 1 else trimesh.util.concatenate(meshes)


def read_scene_with_meshes(path, capacity=None) -> tuple[scene_lib.Scene, trimesh.Trimesh | None]:
  """A scene file's primitives (Scene) and its meshes merged (or None)."""
  scene_file = scene_io.read_scene_file(path, capacity)
  try:
    return scene_file.scene, load_meshes(scene_file.meshes)
  except ValueError as err:
    raise ValueError(f"{path}: {err}") from err


def triangles(mesh: trimesh.Trimesh) -> jax.Array:
  """(T, 3, 3) float32 vertex coordinates per face."""
  return jnp.asarray(np.asarray(mesh.triangles, np.float32))


def point_triangle_distance(point: jax.Array, triangle: jax.Array) -> jax.Array:
  """Exact Euclidean distance from a point (3,) to a filled triangle (3, 3).

  The closest point is inside the face (then it is the plane distance) or on one of the edges.
  """
  a, b, c = triangle[0], triangle[1], triangle[2]
  normal = jnp.cross(b - a, c - a)
  area2 = geometry.dot(normal, normal)
  # Inside the prism over the face iff the point is on the inner side of all three edges.
  inside = ((geometry.dot(jnp.cross(b - a, point - a), normal) >= 0.0)
            & (geometry.dot(jnp.cross(c - b, point - b), normal) >= 0.0)
            & (geometry.dot(jnp.cross(a - c, point - c), normal) >= 0.0) & (area2 > 0.0))
  plane = jnp.abs(geometry.dot(point - a, normal)) / jnp.sqrt(jnp.where(area2 > 0.0, area2, 1.0))

  def segment(p0, p1):
    d = p1 - p0
    t = jnp.clip(geometry.dot(point - p0, d) / jnp.maximum(geometry.dot(d, d), 1e-30), 0.0, 1.0)
    return geometry.safe_norm(point - (p0 + t * d))

  edges = jnp.minimum(jnp.minimum(segment(a, b), segment(b, c)), segment(c, a))
  return jnp.where(inside, plane, edges)


def solid_angle(point: jax.Array, triangle: jax.Array) -> jax.Array:
  """Signed solid angle (sr) the triangle subtends at the point (Van Oosterom and Strackee)."""
  a, b, c = triangle[0] - point, triangle[1] - point, triangle[2] - point
  la, lb, lc = geometry.safe_norm(a), geometry.safe_norm(b), geometry.safe_norm(c)
  numerator = geometry.dot(a, jnp.cross(b, c))
  denominator = la * lb * lc + geometry.dot(a, b) * lc + geometry.dot(a, c) * lb + geometry.dot(b, c) * la
  return 2.0 * jnp.arctan2(numerator, denominator)


def mesh_signed_distance(point: jax.Array, tris: jax.Array) -> jax.Array:
  """Signed distance (m, positive outside) from one point to a closed mesh given as (T, 3, 3) triangles."""
  distance = jnp.min(jax.vmap(point_triangle_distance, (None, 0))(point, tris))
  winding = jnp.sum(jax.vmap(solid_angle, (None, 0))(point, tris)) / (4.0 * jnp.pi)
  # |winding| so that inward-oriented meshes work too.
  return jnp.where(jnp.abs(winding) > 0.5, -distance, distance)


@jax.jit
def _signed_distances(points: jax.Array, tris: jax.Array) -> jax.Array:
  batch = max(1, _PAIRS_PER_BATCH // tris.shape[0])
  return jax.lax.map(lambda p: mesh_signed_distance(p, tris), points, batch_size=min(batch, points.shape[0]))


def signed_distances(mesh: trimesh.Trimesh, points) -> jax.Array:
  """(N,) signed distances of (N, 3) points to the mesh."""
  return _signed_distances(jnp.asarray(points, jnp.float32), triangles(mesh))


def mesh_sdf_grid(mesh: trimesh.Trimesh, bounds_min, shape=sdf_lib.DEFAULT_SHAPE,
                  resolution: float = sdf_lib.DEFAULT_RESOLUTION) -> sdf_lib.SdfGrid:
  """The mesh's signed distance at the cell centres of the grid `sdf.build_sdf_grid` would use."""
  bounds_min = jnp.asarray(bounds_min, jnp.float32)
  points = sdf_lib.cell_centres(bounds_min, shape, resolution).reshape(-1, 3)
  values = signed_distances(mesh, points).reshape(shape)
  return sdf_lib.SdfGrid(values, bounds_min + 0.5 * resolution, jnp.asarray(resolution, values.dtype))


def mesh_base_grid(mesh: trimesh.Trimesh, bounds_min, shape=sdf_lib.DEFAULT_SHAPE[:2],
                   resolution: float = sdf_lib.DEFAULT_RESOLUTION,
                   robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> sdf_lib.SdfGrid:
  """Planar base field of the mesh: min of its 3-D distance at four heights in [0, base_height]."""
  bounds_min = jnp.asarray(bounds_min, jnp.float32)
  xy = sdf_lib.cell_centres(bounds_min[:2], shape, resolution).reshape(-1, 2)
  heights = bounds_min[2] + jnp.linspace(0.0, robot.base_height, 4)
  points = jnp.concatenate([jnp.repeat(xy, 4, axis=0), jnp.tile(heights, xy.shape[0])[:, None]], axis=1)
  values = jnp.min(signed_distances(mesh, points).reshape(-1, 4), axis=1).reshape(shape)
  return sdf_lib.SdfGrid(values, bounds_min[:2] + 0.5 * resolution, jnp.asarray(resolution, values.dtype))


def combine_grids(a: sdf_lib.SdfGrid, b: sdf_lib.SdfGrid) -> sdf_lib.SdfGrid:
  """Union of the obstacles of two grids on the same lattice: the elementwise minimum."""
  if a.values.shape != b.values.shape or not np.allclose(a.origin, b.origin) or not np.allclose(
      a.resolution, b.resolution):
    raise ValueError("grids: shapes, origins and resolutions must match to combine")
  return sdf_lib.SdfGrid(jnp.minimum(a.values, b.values), a.origin, a.resolution)


def scene_sdf_grid(scene: scene_lib.Scene, mesh: trimesh.Trimesh | None, shape=sdf_lib.DEFAULT_SHAPE,
                   resolution: float = sdf_lib.DEFAULT_RESOLUTION) -> sdf_lib.SdfGrid:
  """The 3-D grid of primitives and mesh together."""
  grid = _build_sdf_grid(scene, shape=tuple(shape), resolution=resolution)
  if mesh is None:
    return grid
  return combine_grids(grid, mesh_sdf_grid(mesh, scene.bounds_min, shape, resolution))


def scene_base_grid(scene: scene_lib.Scene, mesh: trimesh.Trimesh | None, shape=sdf_lib.DEFAULT_SHAPE[:2],
                    resolution: float = sdf_lib.DEFAULT_RESOLUTION,
                    robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> sdf_lib.SdfGrid:
  """The planar base grid of primitives and mesh together."""
  grid = _build_base_grid(scene, shape=tuple(shape), resolution=resolution, robot=robot)
  if mesh is None:
    return grid
  return combine_grids(grid, mesh_base_grid(mesh, scene.bounds_min, shape, resolution, robot))


def mesh_surface_points(mesh: trimesh.Trimesh, num_points: int, seed: int, bounds_min=None,
                        bounds_max=None) -> np.ndarray:
  """(num_points, 3) float32 points uniform over the mesh surface (area-weighted), reproducible from `seed`.

  With bounds, points outside the room or on the floor (z ~ 0) are dropped and the kept ones
  repeated to fill the shape, as `pointcloud.sample_surface_points` does for primitives.
  """
  points, _ = trimesh.sample.sample_surface(mesh, 2 * num_points, seed=seed)
  points = np.asarray(points, np.float32)
  if bounds_min is not None:
    lo, hi = np.asarray(bounds_min, np.float32), np.asarray(bounds_max, np.float32)
    keep = np.all(points >= lo, axis=1) & np.all(points <= hi, axis=1) & (points[:, 2] > lo[2] + 1e-4)
    if not np.any(keep):
      raise ValueError("meshes: no surface inside the room bounds")
    points = points[keep]
  return points[np.arange(num_points) % len(points)]


def _primitive_area(scene: scene_lib.Scene) -> float:
  areas = [np.where(scene.box_mask, jax.vmap(geometry.box_area)(scene.box_size), 0.0),
           np.where(scene.sphere_mask, jax.vmap(geometry.sphere_area)(scene.sphere_radius), 0.0),
           np.where(scene.cylinder_mask, jax.vmap(geometry.cylinder_area)(scene.cylinder_radius,
                                                                          scene.cylinder_height), 0.0)]
  return float(sum(np.sum(a) for a in areas))


def scene_surface_points(scene: scene_lib.Scene, mesh: trimesh.Trimesh | None, key: jax.Array,
                         num_points: int = pointcloud.NUM_POINTS) -> jax.Array:
  """(num_points, 3) world-frame surface points of primitives and mesh, each point from the mesh with
  probability mesh area / total area. Deterministic in `key`."""
  k_prim, k_mesh, k_pick = jax.random.split(key, 3)
  primitive_points = _sample_surface_points(scene, k_prim, num_points=num_points)
  if mesh is None:
    return primitive_points
  seed = int(jax.random.randint(k_mesh, (), 0, np.iinfo(np.int32).max))
  mesh_points = jnp.asarray(mesh_surface_points(mesh, num_points, seed, scene.bounds_min, scene.bounds_max))
  p_mesh = float(mesh.area) / (float(mesh.area) + _primitive_area(scene))
  from_mesh = jax.random.uniform(k_pick, (num_points, 1)) < p_mesh
  return jnp.where(from_mesh, mesh_points, primitive_points)
