"""The scene families (cuboids, mixed, indoor) as pure, jittable generators, and their config registry.

`generate(key, config) -> Scene` is deterministic in the key, has fixed capacities (decided by the
config's static fields) and batches with `jax.jit(jax.vmap(generate, (0, None)))`. Configs are
pytree dataclasses: counts, capacities and the room bounds are static (they decide shapes, so they
live in the tree structure); numeric ranges are leaves and stay traced, so changing one does not
recompile. Every scene starts with the four room walls of `scene.room_walls` and comes out in the
canonical compacted form (`placement.compact_scene`), so the same obstacles give identical arrays.
The floor is z = 0 (the room's bounds_min z); lengths are metres, angles radians.

Reference figures (the paper's families; reference.md section 2):
- cuboids: 20 grounded boxes (footprint sides U[0.2, 0.8], height U[0.4, 1.5]) and 30 floating boxes
  (sides U[0.3, 0.6], bottom U[0.4, 0.8]), random yaw, no overlaps, all inside the walls.
- mixed: 10 cuboids (5 grounded + 5 floating, the cuboid rules, no overlaps among them), 10 spheres
  (radius 0.4, centre height U[0.4, 1.6]) and 25 cylinders (radius 0.25, tilted up to 45 deg, spanning
  floor to ceiling). Spheres and cylinders are drawn independently and may overlap anything.
- indoor: procedural furniture rooms (see `envgen.indoor`), the stand-in for ReplicaCAD.
"""

from __future__ import annotations

import dataclasses
import math

import jax
import jax.numpy as jnp
import ml_collections
from flax import struct

from envgen import indoor
from envgen import placement
from ptdm_jax import scene as scene_lib
from ptdm_jax import sdf as sdf_lib

ROOM_MIN = scene_lib.ROOM_MIN
ROOM_MAX = scene_lib.ROOM_MAX


@struct.dataclass
class CuboidsConfig:
  """Grounded and floating yawed boxes, no two overlapping. Lengths in metres."""

  name: str = struct.field(pytree_node=False, default="cuboids")
  bounds_min: tuple = struct.field(pytree_node=False, default=ROOM_MIN)
  bounds_max: tuple = struct.field(pytree_node=False, default=ROOM_MAX)
  num_grounded: int = struct.field(pytree_node=False, default=20)
  num_floating: int = struct.field(pytree_node=False, default=30)
  # Candidates drawn per slot; a slot whose candidates all overlap stays empty.
  num_candidates: int = struct.field(pytree_node=False, default=16)
  grounded_side: tuple = (0.2, 0.8)  # footprint edge lengths
  grounded_height: tuple = (0.4, 1.5)
  floating_side: tuple = (0.3, 0.6)  # all three edge lengths
  floating_bottom: tuple = (0.4, 0.8)  # height of the bottom face


@struct.dataclass
class MixedConfig:
  """A few cuboids plus floating spheres and tilted floor-to-ceiling cylinders."""

  name: str = struct.field(pytree_node=False, default="mixed")
  bounds_min: tuple = struct.field(pytree_node=False, default=ROOM_MIN)
  bounds_max: tuple = struct.field(pytree_node=False, default=ROOM_MAX)
  num_grounded: int = struct.field(pytree_node=False, default=5)
  num_floating: int = struct.field(pytree_node=False, default=5)
  num_spheres: int = struct.field(pytree_node=False, default=10)
  num_cylinders: int = struct.field(pytree_node=False, default=25)
  num_candidates: int = struct.field(pytree_node=False, default=16)
  grounded_side: tuple = (0.2, 0.8)
  grounded_height: tuple = (0.4, 1.5)
  floating_side: tuple = (0.3, 0.6)
  floating_bottom: tuple = (0.4, 0.8)
  sphere_radius: float = 0.4
  sphere_height: tuple = (0.4, 1.6)  # centre height
  cylinder_radius: float = 0.25
  max_tilt: float = math.pi / 4  # from vertical (rad)


def cuboids_config() -> CuboidsConfig:
  return CuboidsConfig()


def mixed_config() -> MixedConfig:
  return MixedConfig()


def indoor_config() -> indoor.IndoorConfig:
  return indoor.IndoorConfig()


_CONFIGS = {"cuboids": cuboids_config, "mixed": mixed_config, "indoor": indoor_config}
FAMILIES = tuple(sorted(_CONFIGS))


def family_config(name: str):
  """The default config of a family by name ("cuboids", "mixed", "indoor").

  Variants: `dataclasses.replace(family_config("cuboids"), num_floating=10)` (or `.replace(...)`).
  """
  if name not in _CONFIGS:
    raise ValueError(f"unknown scene family {name!r}; valid names: {', '.join(FAMILIES)}")
  return _CONFIGS[name]()


def to_config_dict(config) -> ml_collections.ConfigDict:
  """A family config as a ConfigDict (to log or save beside a checkpoint); `from_config_dict` inverts it."""
  return ml_collections.ConfigDict(dataclasses.asdict(config))


def from_config_dict(config_dict) -> object:
  """The family config a ConfigDict (from `to_config_dict`, possibly edited) describes."""
  fields = dict(config_dict.to_dict() if hasattr(config_dict, "to_dict") else config_dict)
  base = family_config(fields.pop("name"))
  fields = {k: tuple(v) if isinstance(v, list) else v for k, v in fields.items()}
  return dataclasses.replace(base, **fields)


# U[0, 1) draws per cuboid candidate: 3 sizes, the bottom height, yaw, 2 for the centre.
_CUBOID_DRAWS = 7


def _cuboid_candidate(u: jax.Array, config, floating: bool):
  """One candidate box (grounded or floating) and its footprint from 7 uniforms; `floating` is static."""
  lerp = placement.lerp
  if floating:
    size = lerp(u[0:3], config.floating_side)
    bottom = lerp(u[3], config.floating_bottom)
  else:
    size = jnp.concatenate([lerp(u[0:2], config.grounded_side), lerp(u[2:3], config.grounded_height)])
    bottom = jnp.zeros(())
  yaw = lerp(u[4], (-jnp.pi, jnp.pi))
  half = 0.5 * size[:2]
  lo, hi = placement.inner_extent(config.bounds_min, config.bounds_max)
  # Sampling within the walls' inner faces keeps every box inside the room without rejection.
  xy = placement.uniform_center_inside(u[5:7], placement.rect_aabb_half(half, yaw), lo, hi)
  top = bottom + size[2]
  fp = placement.footprint(xy, half, yaw, bottom, top, placement.FREE)
  center = jnp.concatenate([xy, (0.5 * (bottom + top))[None]])
  return fp, (center, size, yaw), jnp.asarray(True)


def _cuboid_draw_shapes(config) -> dict[str, tuple[int, ...]]:
  return {"grounded": (config.num_grounded, config.num_candidates, _CUBOID_DRAWS),
          "floating": (config.num_floating, config.num_candidates, _CUBOID_DRAWS)}


def _place_cuboids(draws: dict[str, jax.Array], config):
  """Room walls, then grounded boxes (they are larger), then floating ones, none overlapping.

  Returns the boxes (centers (nb, 3), sizes (nb, 3), yaws (nb,), mask (nb,)), nb = 4 + grounded + floating.
  """
  gap = jnp.zeros((placement.NUM_KINDS, placement.NUM_KINDS))  # plain non-overlap
  walls = placement.wall_footprints(config.bounds_min, config.bounds_max)
  n = config.num_grounded + config.num_floating
  placed = jax.tree.map(lambda a, b: jnp.concatenate([a, b]), walls, placement.empty_footprints(n))
  parts = [placement.wall_boxes(config.bounds_min, config.bounds_max) + (jnp.ones((4,), bool),)]
  for name, floating, first in (("grounded", False, 4), ("floating", True, 4 + config.num_grounded)):
    u = draws[name]
    placed, boxes, found = placement.place_slots(
        u, placed, first, lambda uu, floating=floating: _cuboid_candidate(uu, config, floating),
        jnp.ones((u.shape[0],), bool), gap)
    parts.append((*boxes, found))
  return tuple(jnp.concatenate(field) for field in zip(*parts))


def _scene(config, boxes, spheres, cylinders) -> scene_lib.Scene:
  """A canonical Scene from boxes (center, size, yaw, mask), spheres (center, radius, mask) and
  cylinders (center, axis, radius, height, mask)."""
  scene = scene_lib.Scene(*boxes, *spheres, *cylinders,
                          bounds_min=jnp.asarray(config.bounds_min, jnp.float32),
                          bounds_max=jnp.asarray(config.bounds_max, jnp.float32))
  return placement.compact_scene(scene)


def _no_spheres():
  return jnp.zeros((1, 3)), jnp.zeros((1,)), jnp.zeros((1,), bool)


def _no_cylinders():
  return jnp.zeros((1, 3)), jnp.array([[0.0, 0.0, 1.0]]), jnp.zeros((1,)), jnp.zeros((1,)), jnp.zeros((1,), bool)


def generate_cuboids(key: jax.Array, config: CuboidsConfig) -> scene_lib.Scene:
  """A cuboids scene: capacity (4 + num_grounded + num_floating, 1, 1), the sphere/cylinder slot masked."""
  draws = placement.draw_uniforms(key, _cuboid_draw_shapes(config))
  return _scene(config, _place_cuboids(draws, config), _no_spheres(), _no_cylinders())


def _sphere(u: jax.Array, config: MixedConfig):
  """(center (3,), radius) of one sphere kept inside the walls in the plane, from 3 uniforms."""
  r = jnp.asarray(config.sphere_radius, jnp.float32)
  lo, hi = placement.inner_extent(config.bounds_min, config.bounds_max)
  xy = placement.uniform_center_inside(u[0:2], jnp.stack([r, r]), lo, hi)
  return jnp.concatenate([xy, placement.lerp(u[2:3], config.sphere_height)]), r


def _tilted_cylinder(u: jax.Array, config: MixedConfig):
  """(center, axis, radius, height) of a cylinder tilted up to max_tilt spanning floor to ceiling, from 4 uniforms.

  Tilt angle U[0, max_tilt] from vertical, azimuth U[-pi, pi]. Its height (H + 2 r sin(tilt)) / cos(tilt)
  makes every horizontal slice between floor and ceiling a full ellipse (the tilted end caps lie
  wholly below the floor and above the ceiling). The centre keeps those slices inside the walls.
  """
  z0, z1 = config.bounds_min[2], config.bounds_max[2]
  room_height = z1 - z0
  r = jnp.asarray(config.cylinder_radius, jnp.float32)
  tilt = u[0] * config.max_tilt
  azimuth = placement.lerp(u[1], (-jnp.pi, jnp.pi))
  ct, st = jnp.cos(tilt), jnp.sin(tilt)
  ca, sa = jnp.cos(azimuth), jnp.sin(azimuth)
  axis = jnp.stack([st * ca, st * sa, ct])
  height = (room_height + 2.0 * r * st) / ct
  # Slice ellipses: semi-axes r / cos(tilt) along the azimuth and r across it, their centres drifting
  # by up to H/2 tan(tilt) along the azimuth between floor and ceiling.
  drift = 0.5 * room_height * st / ct
  ellipse = jnp.stack([jnp.sqrt((r / ct * ca)**2 + (r * sa)**2), jnp.sqrt((r / ct * sa)**2 + (r * ca)**2)])
  extent = drift * jnp.abs(jnp.stack([ca, sa])) + ellipse
  lo, hi = placement.inner_extent(config.bounds_min, config.bounds_max)
  xy = placement.uniform_center_inside(u[2:4], extent, lo, hi)
  center = jnp.concatenate([xy, jnp.full((1,), 0.5 * (z0 + z1), jnp.float32)])
  return center, axis, r, height


def generate_mixed(key: jax.Array, config: MixedConfig) -> scene_lib.Scene:
  """A mixed scene: capacity (4 + num_grounded + num_floating, num_spheres, num_cylinders)."""
  shapes = _cuboid_draw_shapes(config)
  shapes.update(spheres=(config.num_spheres, 3), cylinders=(config.num_cylinders, 4))
  draws = placement.draw_uniforms(key, shapes)
  sc, sr = jax.vmap(lambda u: _sphere(u, config))(draws["spheres"])
  cc, ca, cr, ch = jax.vmap(lambda u: _tilted_cylinder(u, config))(draws["cylinders"])
  return _scene(config, _place_cuboids(draws, config), (sc, sr, jnp.ones((config.num_spheres,), bool)),
                (cc, ca, cr, ch, jnp.ones((config.num_cylinders,), bool)))


_GENERATORS = {CuboidsConfig: generate_cuboids, MixedConfig: generate_mixed,
               indoor.IndoorConfig: indoor.generate_indoor}


def generate(key: jax.Array, config) -> scene_lib.Scene:
  """One scene of the config's family, deterministic in `key` (a typed or raw PRNG key)."""
  sdf_lib.check_room_fits(config.bounds_min, config.bounds_max)  # static bounds: checked once per trace
  return _GENERATORS[type(config)](key, config)


# Batched, compiled once per config structure: `generate_batch(keys, config)`.
generate_batch = jax.jit(jax.vmap(generate, (0, None)))
