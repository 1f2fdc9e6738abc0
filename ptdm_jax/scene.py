"""A scene as a fixed-shape pytree of padded primitives with masks, and its exact signed distance.

Capacities (how many boxes, spheres and cylinders a scene can hold) are the array shapes, so every
scene of a family has the same shapes and a batch of them is one pytree with a leading axis.
Padded slots have mask False and never count as obstacles.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from ptdm_jax import geometry

# Distance reported where no obstacle counts (an empty scene, a masked slot): far, but finite so
# that gradients and min-reductions stay well defined.
FAR = 1.0e3

ROOM_MIN = (-5.0, -5.0, 0.0)
ROOM_MAX = (5.0, 5.0, 1.6)


@struct.dataclass
class Scene:
  """Obstacles of one room (or a batch of rooms, with a leading axis on every field).

  Boxes: centre (m), full edge lengths (m), yaw about +z (rad). Spheres: centre, radius.
  Cylinders: centre (middle of the axis), unit axis, radius, full height. `bounds_*`: the room box.
  """

  box_center: jax.Array  # (NB, 3)
  box_size: jax.Array  # (NB, 3)
  box_yaw: jax.Array  # (NB,)
  box_mask: jax.Array  # (NB,) bool
  sphere_center: jax.Array  # (NS, 3)
  sphere_radius: jax.Array  # (NS,)
  sphere_mask: jax.Array  # (NS,) bool
  cylinder_center: jax.Array  # (NC, 3)
  cylinder_axis: jax.Array  # (NC, 3)
  cylinder_radius: jax.Array  # (NC,)
  cylinder_height: jax.Array  # (NC,)
  cylinder_mask: jax.Array  # (NC,) bool
  bounds_min: jax.Array  # (3,)
  bounds_max: jax.Array  # (3,)

  @property
  def capacity(self) -> tuple[int, int, int]:
    """(boxes, spheres, cylinders) slots, padding included."""
    return (self.box_mask.shape[-1], self.sphere_mask.shape[-1], self.cylinder_mask.shape[-1])

  def counts(self) -> tuple[int, int, int]:
    """Numbers of real (unmasked) boxes, spheres and cylinders of one scene (host side)."""
    return (int(np.sum(self.box_mask)), int(np.sum(self.sphere_mask)), int(np.sum(self.cylinder_mask)))


def make_scene(boxes=(), spheres=(), cylinders=(), capacity: tuple[int, int, int] | None = None,
               bounds_min=ROOM_MIN, bounds_max=ROOM_MAX) -> Scene:
  """Builds a scene on the host from lists of primitives, padded to `capacity` (at least one slot each).

  boxes: iterable of (center, size, yaw); spheres: (center, radius); cylinders: (center, axis, radius, height).
  The cylinder axis is normalised here. Raises ValueError if a list exceeds its capacity.
  """
  boxes, spheres, cylinders = list(boxes), list(spheres), list(cylinders)
  counts = (len(boxes), len(spheres), len(cylinders))
  if capacity is None:
    capacity = tuple(max(1, n) for n in counts)
  capacity = tuple(max(1, int(c)) for c in capacity)
  for name, n, cap in zip(("boxes", "spheres", "cylinders"), counts, capacity):
    if n > cap:
      raise ValueError(f"{name}: {n} given but the capacity is {cap}")
  nb, ns, nc = capacity

  def padded(rows, width, cap, fill=(0.0,)):
    out = np.tile(np.asarray(fill, np.float32), (cap, width // len(fill)))
    if rows:
      out[:len(rows)] = np.asarray(rows, dtype=np.float32).reshape(len(rows), width)
    return out

  axes = []
  for c in cylinders:
    axis = np.asarray(c[1], dtype=np.float64)
    norm = np.linalg.norm(axis)
    if not np.isfinite(norm) or norm < 1e-9:
      raise ValueError(f"cylinders: axis {axis.tolist()} is not a direction")
    axes.append(axis / norm)
  scene = Scene(
      box_center=padded([b[0] for b in boxes], 3, nb),
      box_size=padded([b[1] for b in boxes], 3, nb),
      box_yaw=padded([b[2] for b in boxes], 1, nb)[:, 0],
      box_mask=np.arange(nb) < len(boxes),
      sphere_center=padded([s[0] for s in spheres], 3, ns),
      sphere_radius=padded([s[1] for s in spheres], 1, ns)[:, 0],
      sphere_mask=np.arange(ns) < len(spheres),
      cylinder_center=padded([c[0] for c in cylinders], 3, nc),
      cylinder_axis=padded(axes, 3, nc, fill=(0.0, 0.0, 1.0)),
      cylinder_radius=padded([c[2] for c in cylinders], 1, nc)[:, 0],
      cylinder_height=padded([c[3] for c in cylinders], 1, nc)[:, 0],
      cylinder_mask=np.arange(nc) < len(cylinders),
      bounds_min=np.asarray(bounds_min, np.float32),
      bounds_max=np.asarray(bounds_max, np.float32),
  )
  return jax.tree.map(jnp.asarray, scene)


def room_walls(bounds_min=ROOM_MIN, bounds_max=ROOM_MAX, thickness: float = 0.1, height: float = 1.0):
  """The four walls of a room as (center, size, yaw) boxes straddling its sides."""
  (x0, y0, _), (x1, y1, _) = bounds_min, bounds_max
  cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
  lx, ly = x1 - x0, y1 - y0
  z = 0.5 * height
  return [
      ((x0, cy, z), (thickness, ly, height), 0.0),
      ((x1, cy, z), (thickness, ly, height), 0.0),
      ((cx, y0, z), (lx, thickness, height), 0.0),
      ((cx, y1, z), (lx, thickness, height), 0.0),
  ]


def masked_min(values: jax.Array, mask: jax.Array, axis: int | None = None) -> jax.Array:
  """Minimum of `values` where `mask` holds (over `axis`, default all); FAR where it holds nowhere."""
  return jnp.min(jnp.where(mask, values, FAR), axis=axis, initial=FAR)


def nearest_of_kinds(pairs, axis: int | None = None) -> jax.Array:
  """The least of `masked_min(distances, mask, axis)` over the (distances, mask) pair of each primitive kind."""
  return functools.reduce(jnp.minimum, [masked_min(d, mask, axis) for d, mask in pairs])


def primitive_distances(scene: Scene, point: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
  """Per-slot signed distances (boxes, spheres, cylinders) of one point; masked slots are FAR."""
  d_box = jax.vmap(geometry.box_sdf, (None, 0, 0, 0))(point, scene.box_center, scene.box_size, scene.box_yaw)
  d_sphere = jax.vmap(geometry.sphere_sdf, (None, 0, 0))(point, scene.sphere_center, scene.sphere_radius)
  d_cyl = jax.vmap(geometry.cylinder_sdf, (None, 0, 0, 0, 0))(
      point, scene.cylinder_center, scene.cylinder_axis, scene.cylinder_radius, scene.cylinder_height)
  return (jnp.where(scene.box_mask, d_box, FAR), jnp.where(scene.sphere_mask, d_sphere, FAR),
          jnp.where(scene.cylinder_mask, d_cyl, FAR))


def scene_sdf(scene: Scene, point: jax.Array) -> jax.Array:
  """Exact signed distance from one 3-D point to the union of the scene's obstacles (m)."""
  return jnp.min(jnp.concatenate(primitive_distances(scene, point)), initial=FAR)


def slab_heights(slab_height: float) -> jax.Array:
  """The four heights at which `base_sdf` bounds a tilted cylinder's planar distance."""
  return jnp.linspace(0.0, slab_height, 4)


def slab_members(scene: Scene, slab_height: float) -> tuple[jax.Array, jax.Array, jax.Array, jax.Array]:
  """Which primitives reach the slab z in [0, slab_height]: (boxes, spheres, the spheres' section radii, cylinders).

  A sphere's cross-section nearest to its centre is a disc of radius sqrt(r^2 - dz^2); a tilted cylinder reaches
  the slab where the lowest point of its end discs is below the top.
  """
  box_bottom = scene.box_center[:, 2] - 0.5 * scene.box_size[:, 2]
  box_in_slab = scene.box_mask & (box_bottom < slab_height)
  dz = scene.sphere_center[:, 2] - jnp.clip(scene.sphere_center[:, 2], 0.0, slab_height)
  section_sq = scene.sphere_radius**2 - dz**2
  sphere_in_slab = scene.sphere_mask & (section_sq > 0.0)
  section_radius = jnp.sqrt(jnp.maximum(section_sq, 0.0))
  axis_z = scene.cylinder_axis[:, 2]
  lowest = (scene.cylinder_center[:, 2] - 0.5 * scene.cylinder_height * jnp.abs(axis_z)
            - scene.cylinder_radius * jnp.sqrt(jnp.maximum(1.0 - axis_z**2, 0.0)))
  cyl_in_slab = scene.cylinder_mask & (lowest < slab_height)
  return box_in_slab, sphere_in_slab, section_radius, cyl_in_slab


def base_sdf(scene: Scene, point_xy: jax.Array, slab_height: float) -> jax.Array:
  """Planar clearance field for the base: distance from `point_xy` to obstacles in the slab z in [0, slab_height].

  Obstacles entirely above the slab (floating boxes, lamps) do not count: the base passes under them.
  Exact for upright boxes and spheres (their cross-sections); for tilted cylinders it is the 3-D distance
  at four heights in the slab, a lower bound on the planar distance, so the field never overstates clearance.
  """
  box_in_slab, sphere_in_slab, section_radius, cyl_in_slab = slab_members(scene, slab_height)
  # Boxes are upright (yaw only): their slab cross-section is the footprint rectangle.
  d_box = jax.vmap(geometry.rect_sdf, (None, 0, 0, 0))(
      point_xy, scene.box_center[:, :2], scene.box_size[:, :2], scene.box_yaw)
  d_sphere = geometry.safe_norm(point_xy[None] - scene.sphere_center[:, :2]) - section_radius
  points = jnp.concatenate([jnp.broadcast_to(point_xy, (4, 2)), slab_heights(slab_height)[:, None]], axis=1)
  d_cyl = jax.vmap(lambda p: jax.vmap(geometry.cylinder_sdf, (None, 0, 0, 0, 0))(
      p, scene.cylinder_center, scene.cylinder_axis, scene.cylinder_radius, scene.cylinder_height))(points)
  d_cyl = jnp.min(d_cyl, axis=0)
  return nearest_of_kinds(((d_box, box_in_slab), (d_sphere, sphere_in_slab), (d_cyl, cyl_in_slab)))


_GROUPS = (("boxes", "box_mask", ("box_center", "box_size", "box_yaw")),
           ("spheres", "sphere_mask", ("sphere_center", "sphere_radius")),
           ("cylinders", "cylinder_mask",
            ("cylinder_center", "cylinder_axis", "cylinder_radius", "cylinder_height")))


def pad_scene(scene: Scene, capacity: tuple[int, int, int]) -> Scene:
  """One scene in canonical form with (boxes, spheres, cylinders) slots = `capacity` (host side, numpy).

  Gives the same arrays as `compact_scene` followed by padding. Raises ValueError when a kind has
  more real primitives than its new capacity.
  """
  fields = {}
  for (name, mask_name, names), cap in zip(_GROUPS, capacity):
    mask = np.asarray(getattr(scene, mask_name), bool)
    cap, n = max(1, int(cap)), int(mask.sum())
    if n > cap:
      raise ValueError(f"{name}: {n} given but the capacity is {cap}")
    fields[mask_name] = np.arange(cap) < n
    for field in names:
      value = np.asarray(getattr(scene, field))[mask]  # boolean indexing keeps the slot order
      out = np.zeros((cap,) + value.shape[1:], value.dtype)
      if field == "cylinder_axis":
        out[:, 2] = 1.0
      out[:n] = value
      fields[field] = out
  return jax.tree.map(jnp.asarray, scene.replace(**fields))


def capacity_bucket(counts: tuple[int, int, int]) -> tuple[int, int, int]:
  """Power-of-two slot counts: scenes padded to them share compiled programs across sizes."""
  return tuple(1 << max(0, int(n) - 1).bit_length() for n in counts)


def common_capacity(scenes: list[Scene], floor: tuple[int, int, int] = (1, 1, 1)) -> tuple[int, int, int]:
  """The capacity bucket that holds every scene of `scenes` and `floor` slots (one compiled program for all)."""
  return capacity_bucket(tuple(int(c) for c in np.max([s.counts() for s in scenes] + [floor], axis=0)))


def pad_and_stack(scenes: list[Scene], floor: tuple[int, int, int] = (1, 1, 1)) -> Scene:
  """Scenes padded to their common capacity bucket (at least `floor`) and stacked into one batch."""
  capacity = common_capacity(scenes, floor)
  return stack_scenes([pad_scene(s, capacity) for s in scenes])


def stack_scenes(scenes: list[Scene]) -> Scene:
  """Stacks scenes of equal capacity into one batched pytree."""
  return jax.tree.map(lambda *xs: jnp.stack(xs), *scenes)


def index_scene(scenes: Scene, i: int) -> Scene:
  """The i-th scene of a batch."""
  return jax.tree.map(lambda x: x[i], scenes)
