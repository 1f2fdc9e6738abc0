"""Non-overlapping placement of upright obstacles, and the canonical (compacted) form of a scene.

Every obstacle (a cuboid, a piece of furniture, a wall, a keep-out zone) is placed through its
*footprint*: a yawed rectangle in the plane times a height interval. Two footprints are disjoint iff
their rectangles are separated (an exact 2-D separating-axis test) or their height intervals are.
Placement is a `lax.scan` over slots: each slot gets a fixed number of candidates (their uniforms
drawn for all slots in one PRNG call), keeps the first that clears every footprint already placed,
and stays empty (masked) when none does.
"""

from __future__ import annotations

import math
from typing import Callable

import jax
import jax.numpy as jnp
from flax import struct

from ptdm_jax import scene as scene_lib

# Footprint kinds; the gap table says how far apart two kinds must stay (see `separated`).
WALL, KEEPOUT, HUG, FREE, LAMP = range(5)
NUM_KINDS = 5


@struct.dataclass
class Footprints:
  """A padded set of footprints (or one footprint, without the leading axis).

  center: (N, 2) m; half: (N, 2) half edge lengths in the rectangle's own frame (m); yaw: (N,) rad;
  z_min, z_max: (N,) height interval (m); kind: (N,) int32, one of WALL..LAMP; mask: (N,) bool.
  """

  center: jax.Array
  half: jax.Array
  yaw: jax.Array
  z_min: jax.Array
  z_max: jax.Array
  kind: jax.Array
  mask: jax.Array


def footprint(center, half, yaw, z_min, z_max, kind, mask=True) -> Footprints:
  """One footprint from scalars/arrays (float32, int32, bool)."""
  f32 = lambda v: jnp.asarray(v, jnp.float32)
  return Footprints(f32(center), f32(half), f32(yaw), f32(z_min), f32(z_max),
                    jnp.asarray(kind, jnp.int32), jnp.asarray(mask, bool))


def empty_footprints(capacity: int) -> Footprints:
  """`capacity` masked slots."""
  z = jnp.zeros((capacity,), jnp.float32)
  return Footprints(jnp.zeros((capacity, 2)), jnp.zeros((capacity, 2)), z, z, z,
                    jnp.zeros((capacity,), jnp.int32), jnp.zeros((capacity,), bool))


def rect_separation(center_a, half_a, yaw_a, center_b, half_b, yaw_b) -> jax.Array:
  """Largest gap between two yawed rectangles' projections over their four edge normals (m).

  Positive iff the rectangles are disjoint (separating-axis theorem: for convex polygons some edge
  normal separates them exactly when they do not intersect). The value is a lower bound on their
  Euclidean distance, so asking for separation >= gap is a conservative clearance test.
  """
  def frame(yaw):
    c, s = jnp.cos(yaw), jnp.sin(yaw)
    return jnp.stack([jnp.array([c, s]), jnp.array([-s, c])])  # rows: local x and y axes

  axes_a, axes_b = frame(yaw_a), frame(yaw_b)
  normals = jnp.concatenate([axes_a, axes_b])  # (4, 2)
  radius_a = jnp.abs(normals @ axes_a.T) @ half_a  # half-width of A's projection on each normal
  radius_b = jnp.abs(normals @ axes_b.T) @ half_b
  distance = jnp.abs(normals @ (center_b - center_a))
  return jnp.max(distance - radius_a - radius_b)


def collides(candidate: Footprints, placed: Footprints, gap_table: jax.Array) -> jax.Array:
  """Whether one candidate footprint comes closer than allowed to any placed (unmasked) one.

  `gap_table[kind_a, kind_b]` is the planar clearance asked between kinds whose height intervals
  overlap; a zero gap forbids overlap only (touching counts as overlap, to stay on the safe side).
  """
  separation = jax.vmap(rect_separation, (None, None, None, 0, 0, 0))(
      candidate.center, candidate.half, candidate.yaw, placed.center, placed.half, placed.yaw)
  heights_overlap = (candidate.z_min < placed.z_max) & (placed.z_min < candidate.z_max)
  gap = gap_table[candidate.kind, placed.kind]
  return jnp.any(placed.mask & heights_overlap & (separation <= gap))


def draw_uniforms(key: jax.Array, shapes: dict[str, tuple[int, ...]]) -> dict[str, jax.Array]:
  """U[0, 1) arrays of the given shapes from ONE PRNG call, carved in dict order.

  Why one call: every threefry call is compiled separately, and on CPU that dominates the compile
  time of the generators; one flat draw keeps it to a single call per scene.
  """
  sizes = [math.prod(shape) for shape in shapes.values()]
  flat = jax.random.uniform(key, (sum(sizes),))
  out, start = {}, 0
  for (name, shape), size in zip(shapes.items(), sizes):
    out[name] = flat[start:start + size].reshape(shape)
    start += size
  return out


def lerp(u: jax.Array, bounds) -> jax.Array:
  """Maps U[0, 1) draws `u` onto U[bounds[0], bounds[1])."""
  return bounds[0] + (bounds[1] - bounds[0]) * u


def place_slots(uniforms: jax.Array, placed: Footprints, first_slot: int, candidate_fn: Callable,
                active: jax.Array, gap_table: jax.Array):
  """Fills `num_slots` footprint slots, starting at index `first_slot` of `placed`, one at a time.

  Args:
    uniforms: (num_slots, num_candidates, n) U[0, 1) draws, one row per candidate.
    placed: Footprints of fixed capacity holding what is already there (walls, earlier items).
    candidate_fn: `(n,) uniforms -> (Footprints (one), payload pytree, valid bool)`; the payload is
      whatever the caller needs back for the chosen candidate (its primitives).
    active: (num_slots,) bool; inactive slots place nothing.
    gap_table: (NUM_KINDS, NUM_KINDS) planar clearances, see `collides`.
  Returns:
    (placed with the new footprints, payload stacked over slots (num_slots, ...), found (num_slots,) bool).
  """
  num_slots = uniforms.shape[0]

  def step(placed, slot_draws):
    slot, draws = slot_draws
    candidates, payloads, valid = jax.vmap(candidate_fn)(draws)
    hits = jax.vmap(collides, (0, None, None))(candidates, placed, gap_table)
    ok = valid & ~hits
    first = jnp.argmax(ok)  # the first valid candidate: deterministic, no extra randomness
    found = ok[first] & active[slot]
    chosen = jax.tree.map(lambda x: x[first], candidates)
    chosen = chosen.replace(mask=found)
    placed = jax.tree.map(lambda all_, one: all_.at[first_slot + slot].set(one), placed, chosen)
    return placed, (jax.tree.map(lambda x: x[first], payloads), found)

  placed, (payloads, found) = jax.lax.scan(step, placed, (jnp.arange(num_slots), uniforms))
  return placed, payloads, found


def _compact(mask: jax.Array, fields: list[jax.Array], pads: list[jax.Array]):
  """Moves unmasked rows to the front (stable) and overwrites the rest with padding values."""
  order = jnp.argsort(~mask, stable=True)
  mask = mask[order]
  out = []
  for field, pad in zip(fields, pads):
    field = field[order]
    keep = mask.reshape(mask.shape + (1,) * (field.ndim - 1))
    out.append(jnp.where(keep, field, jnp.asarray(pad, field.dtype)))
  return mask, out


def compact_scene(scene: scene_lib.Scene) -> scene_lib.Scene:
  """The canonical form of one scene: real primitives first, in order, padded slots as `make_scene` pads.

  Two scenes with the same obstacles in the same order are then bit-identical, which is what makes
  a scene read back from its file equal to the generated one.
  """
  box_mask, (bc, bs, by) = _compact(scene.box_mask, [scene.box_center, scene.box_size, scene.box_yaw],
                                    [0.0, 0.0, 0.0])
  sphere_mask, (sc, sr) = _compact(scene.sphere_mask, [scene.sphere_center, scene.sphere_radius], [0.0, 0.0])
  cylinder_mask, (cc, ca, cr, ch) = _compact(
      scene.cylinder_mask,
      [scene.cylinder_center, scene.cylinder_axis, scene.cylinder_radius, scene.cylinder_height],
      [0.0, jnp.array([0.0, 0.0, 1.0]), 0.0, 0.0])
  return scene_lib.Scene(bc, bs, by, box_mask, sc, sr, sphere_mask, cc, ca, cr, ch, cylinder_mask,
                         scene.bounds_min, scene.bounds_max)


def wall_boxes(bounds_min, bounds_max) -> tuple[jax.Array, jax.Array, jax.Array]:
  """The room's four walls (`scene.room_walls`) as (centers (4, 3), sizes (4, 3), yaws (4,)) float32."""
  walls = scene_lib.room_walls(bounds_min, bounds_max)
  return (jnp.asarray([w[0] for w in walls], jnp.float32), jnp.asarray([w[1] for w in walls], jnp.float32),
          jnp.asarray([w[2] for w in walls], jnp.float32))


def wall_footprints(bounds_min, bounds_max) -> Footprints:
  """Footprints (kind WALL) of the four room walls."""
  centers, sizes, yaws = wall_boxes(bounds_min, bounds_max)
  return Footprints(centers[:, :2], 0.5 * sizes[:, :2], yaws, centers[:, 2] - 0.5 * sizes[:, 2],
                    centers[:, 2] + 0.5 * sizes[:, 2], jnp.full((4,), WALL, jnp.int32), jnp.ones((4,), bool))


def inner_extent(bounds_min, bounds_max, wall_thickness: float = 0.1) -> tuple[jax.Array, jax.Array]:
  """(lo (2,), hi (2,)) of the floor inside the room walls' inner faces."""
  half = 0.5 * wall_thickness
  return (jnp.asarray(bounds_min[:2], jnp.float32) + half, jnp.asarray(bounds_max[:2], jnp.float32) - half)


def rect_aabb_half(half: jax.Array, yaw: jax.Array) -> jax.Array:
  """(2,) half extents of the axis-aligned box around a yawed rectangle with half sides `half`."""
  c, s = jnp.abs(jnp.cos(yaw)), jnp.abs(jnp.sin(yaw))
  return jnp.array([c * half[0] + s * half[1], s * half[0] + c * half[1]])


def uniform_center_inside(u: jax.Array, aabb_half: jax.Array, lo: jax.Array, hi: jax.Array) -> jax.Array:
  """(2,) centre uniform over the positions that keep an AABB of half extents `aabb_half` within [lo, hi].

  u: (2,) U[0, 1) draws.
  """
  return (lo + aabb_half) + (hi - lo - 2.0 * aabb_half) * u
