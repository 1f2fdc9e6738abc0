"""Exact clearances of one robot state in one scene: base, arm, self, chassis and room.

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
  centres = robot_lib.sphere_centres(state, robot)  # (12, 3)
  radii = robot_lib.sphere_radii(robot)
  base = scene_lib.base_sdf(scene, state[:2], robot.base_height) - robot.base_radius
  arm = jnp.min(jax.vmap(scene_lib.scene_sdf, (None, 0))(scene, centres) - radii)

  gaps, chassis = robot_lib.self_clearances_of(centres, state, robot)
  self_clearance, chassis = jnp.min(gaps), jnp.min(chassis)

  to_faces = jnp.concatenate([centres - scene.bounds_min, scene.bounds_max - centres], axis=1)  # (12, 6)
  room = jnp.min(to_faces - radii[:, None])
  return Clearances(base, arm, self_clearance, chassis, room)
