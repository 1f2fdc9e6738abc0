"""Exact clearances of one robot state in one scene: base, arm, self, chassis and room; and of whole paths.

The exact counterpart of the optimiser's grid lookups, used to sample problems, to check user input
and to confirm plans. All distances in metres, positive when clear.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib


class Clearances(NamedTuple):
  """Signed clearances of one state (m); the state is collision-free iff all are >= 0.

  base: planar base field minus the base radius. arm: min over the 12 spheres of the exact scene
  SDF at the centre minus the radius. self: min over `self_collision_pairs` of centre distance minus
  both radii. chassis: min over spheres from `first_chassis_checked_sphere` on of the reference's
  chassis rule (reference.md section 1): a sphere collides when its bottom is below the chassis top
  plus margin while its centre is within base_radius + r of the base axis; the clearance is the larger
  of those two margins. room: min over spheres of the distance to the room box's faces minus the
  radius (the floor above all: the scene has no floor primitive).
  """

  base: jax.Array
  arm: jax.Array
  self: jax.Array
  chassis: jax.Array
  room: jax.Array


def state_clearances(scene: scene_lib.Scene, state: jax.Array,
                     robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> Clearances:
  """Exact clearances of one state `[x, y, theta, q1..q7]` (10,) in one scene; see `Clearances`."""
  states = state[None]
  centres = robot_lib.sphere_centres(state, robot)[None]  # (1, 12, 3)
  base, arm = exact_scene_distances(scene, states, centres, robot)
  return jax.tree.map(lambda c: c[0], _clearances(scene, states, centres, base, arm, robot))


def _clearances(scene: scene_lib.Scene, states: jax.Array, centres: jax.Array, base_distance: jax.Array,
                arm_distance: jax.Array, robot: robot_lib.RobotSpec) -> Clearances:
  """`Clearances` (each (M,)) of states (M, 10) with sphere centres (M, 12, 3) and their planar base distances
  (M,) and sphere-centre scene distances (M, 12)."""
  radii = robot_lib.sphere_radii(robot)
  gaps, chassis = robot_lib.self_clearances_of(centres, states, robot)
  to_faces = jnp.concatenate([centres - scene.bounds_min, scene.bounds_max - centres], axis=-1)  # (M, 12, 6)
  return Clearances(base_distance - robot.base_radius, jnp.min(arm_distance - radii, axis=-1), jnp.min(gaps, -1),
                    jnp.min(chassis, -1), jnp.min(to_faces - radii[:, None], axis=(-2, -1)))


# A path's scene distances are measured against the boxes nearest each chunk of its consecutive states: on a CPU,
# 12 spheres of 2,048 states against 64 boxes took 62 ms, against 16 boxes 13 ms (session 16).
NEAREST_BOXES = 16


def _box_gaps(scene: scene_lib.Scene, lo: jax.Array, hi: jax.Array) -> jax.Array:
  """(NB,) distance from the axis-aligned region [lo, hi] (3,) to each box's axis-aligned bounds; masked: inf."""
  c, s = jnp.abs(jnp.cos(scene.box_yaw)), jnp.abs(jnp.sin(scene.box_yaw))
  sx, sy, sz = scene.box_size[:, 0], scene.box_size[:, 1], scene.box_size[:, 2]
  half = 0.5 * jnp.stack([c * sx + s * sy, s * sx + c * sy, sz], axis=-1)
  apart = jnp.maximum(0.0, jnp.maximum(scene.box_center - half - hi, lo - scene.box_center - half))
  return jnp.where(scene.box_mask, jnp.linalg.norm(apart, axis=-1), jnp.inf)


def exact_scene_distances(scene: scene_lib.Scene, states: jax.Array, centres: jax.Array,
                          robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> tuple[jax.Array, jax.Array]:
  """Planar base distance (M,) and each sphere centre's scene distance (M, 12) of states (M, 10) whose sphere
  centres are (M, 12, 3), on every primitive of the scene."""
  base = jax.vmap(scene_lib.base_sdf, (None, 0, None))(scene, states[:, :2], robot.base_height)
  arm = jax.vmap(jax.vmap(scene_lib.scene_sdf, (None, 0)), (None, 0))(scene, centres)
  return base, arm


def path_scene_distances(scene: scene_lib.Scene, states: jax.Array, centres: jax.Array, chunk: int,
                         robot: robot_lib.RobotSpec = robot_lib.DDMOMA,
                         nearest: int = NEAREST_BOXES) -> tuple[jax.Array, jax.Array]:
  """`exact_scene_distances` of a path, each chunk of `chunk` consecutive states measured against only the
  `nearest` boxes nearest the region its spheres and base occupy, and every sphere and cylinder.

  Every value is at most the distance of the nearest box left out, so it is exact wherever it is below that, and
  a lower bound elsewhere (never an overstated clearance): exact at every contact unless more than `nearest` boxes
  come within a radius of one chunk's region. Exact everywhere when the scene has no more than `nearest` box slots.
  """
  num_states = states.shape[0]
  if scene.box_mask.shape[0] <= nearest:
    return exact_scene_distances(scene, states, centres, robot)
  # The last chunk is filled up with copies of the last state.
  fill = lambda a: jnp.concatenate([a, jnp.repeat(a[-1:], -num_states % chunk, axis=0)])
  states, centres = fill(states), fill(centres)
  chunks = states.shape[0] // chunk
  spheres = centres.reshape(chunks, chunk * centres.shape[1], 3)
  xy = states[:, :2].reshape(chunks, chunk, 2)
  # The region holds the sphere centres and the base's slab above each base position: a box left out is farther
  # than its gap from every centre, and, if it reaches into the slab, from every base position.
  lo = jnp.minimum(spheres.min(1), jnp.concatenate([xy.min(1), jnp.zeros((chunks, 1))], -1))
  hi = jnp.maximum(spheres.max(1), jnp.concatenate([xy.max(1), jnp.full((chunks, 1), robot.base_height)], -1))
  negative_gaps, order = jax.lax.top_k(-jax.vmap(_box_gaps, (None, 0, 0))(scene, lo, hi), nearest + 1)
  beyond = -negative_gaps[:, nearest]  # (chunks,) the nearest box left out

  def one_chunk(boxes, states, centres, beyond):
    near = scene.replace(**{f: getattr(scene, f)[boxes] for f in ("box_center", "box_size", "box_yaw", "box_mask")})
    base, arm = exact_scene_distances(near, states, centres, robot)
    return jnp.minimum(base, beyond), jnp.minimum(arm, beyond)

  base, arm = jax.vmap(one_chunk)(order[:, :nearest], states.reshape(chunks, chunk, -1),
                                  centres.reshape(chunks, chunk, *centres.shape[1:]), beyond)
  return base.reshape(-1)[:num_states], arm.reshape(centres.shape[:2])[:num_states]


def path_state_clearances(scene: scene_lib.Scene, states: jax.Array, chunk: int = 64,
                          robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> Clearances:
  """`state_clearances` (each (M,)) of states (M, 10) along a path, the scene's part by `path_scene_distances`:
  exact wherever negative (unless more than `NEAREST_BOXES` boxes crowd one chunk), a lower bound elsewhere."""
  centres = robot_lib.sphere_centres(states, robot)  # (M, 12, 3)
  base, arm = path_scene_distances(scene, states, centres, min(chunk, states.shape[0]), robot)
  return _clearances(scene, states, centres, base, arm, robot)


def path_clearances(scene: scene_lib.Scene, states: jax.Array, count: jax.Array, block: int = 256, chunk: int = 64,
                    robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> Clearances:
  """The least `path_state_clearances` of the first `count` of states (M, 10), M a multiple of `block`: the path
  is clear iff all are >= 0. The states after `count` must repeat the last one (as `trajectory.repeat_last` does).

  Blocks of `block` states are measured until `count` is covered, so one compiled program serves every path up to
  M states at the work of at most one block more than its own.
  """
  blocks = states.reshape(-1, block, states.shape[-1])
  least = lambda i: jax.tree.map(jnp.min, path_state_clearances(scene, blocks[i], chunk, robot))
  body = lambda carry: (carry[0] + 1, jax.tree.map(jnp.minimum, carry[1], least(carry[0])))
  return jax.lax.while_loop(lambda carry: carry[0] * block < count, body, (1, least(0)))[1]
