"""Start/goal sampling (reference.md section 2) and the exact collision test of one robot state.

A problem is a pair of collision-free states whose bases stand 3..8 m apart in the same connected
free region of the base's planar field. Sampling draws a fixed number of candidate states in one
vectorised step and keeps the first valid pair, so it is jittable, vmappable over (key, scene) and
reproducible from the key; `ok` is False when no pair of candidates qualifies.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ptdm_jax import geodesic
from ptdm_jax.clearance import Clearances, state_clearances  # noqa: F401 (re-exported)
from ptdm_jax import geometry
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib
from ptdm_jax import sdf as sdf_lib

NUM_CANDIDATES = 128
MIN_DISTANCE = 3.0
MAX_DISTANCE = 8.0
# Clearance a sampled state keeps on every check (m): states exactly touching an obstacle are legal
# but leave an optimiser no slack, and the margin absorbs float32 differences between compiled copies.
SAMPLE_MARGIN = 0.01


def state_is_free(scene: scene_lib.Scene, state: jax.Array, margin: float = 0.0,
                  robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> jax.Array:
  """Whether `state` is collision-free, with clearance >= `margin` (m) from obstacles and the room.

  The self and chassis clearances are held to zero only: some sphere pairs sit at a fixed distance
  whatever the joints (spheres 5 and 7 straddle joint 4 with a constant 3.5 mm gap), so a margin there
  would reject every state.
  """
  c = state_clearances(scene, state, robot)
  return (jnp.minimum(jnp.minimum(c.base, c.arm), c.room) >= margin) & (jnp.minimum(c.self, c.chassis) >= 0.0)


def _float32_within(limits) -> np.ndarray:
  """The largest float32 values not above the (float64) limits: float32(2.355) is 2e-8 above 2.355,
  and a joint sampled at the limit must still pass `robot.check_state`."""
  limits = np.asarray(limits, np.float64)
  rounded = limits.astype(np.float32)
  return np.where(rounded.astype(np.float64) > limits, np.nextafter(rounded, np.float32(0)), rounded)


def candidate_states(u: jax.Array, scene: scene_lib.Scene,
                     robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> jax.Array:
  """Maps (n, 10) U[0, 1) draws to (n, 10) states.

  Base xy uniform over the room shrunk by the base radius (so the base never pokes through a wall's
  far side), yaw U[-pi, pi], joints uniform within their limits.
  """
  lo = scene.bounds_min[:2] + robot.base_radius
  hi = scene.bounds_max[:2] - robot.base_radius
  limits = jnp.asarray(_float32_within(robot.joint_limits))
  xy = lo + (hi - lo) * u[:, :2]
  theta = -jnp.pi + 2.0 * jnp.pi * u[:, 2:3]
  q = limits * (2.0 * u[:, 3:] - 1.0)
  return jnp.concatenate([xy, theta, q], axis=1)


def base_free_mask(scene: scene_lib.Scene, robot: robot_lib.RobotSpec = robot_lib.DDMOMA):
  """(planar SdfGrid, (nx, ny) bool cells where the base and the arm's fixed column fit: `sdf.passage_grid`), over
  the default 100 x 100 grid."""
  grid = sdf_lib.passage_grid(sdf_lib.build_base_grid(scene, robot=robot), scene, robot)
  return grid, grid.values >= robot.base_radius


def sample_problem(key: jax.Array, scene: scene_lib.Scene, num_candidates: int = NUM_CANDIDATES,
                   min_distance: float = MIN_DISTANCE, max_distance: float = MAX_DISTANCE,
                   margin: float = SAMPLE_MARGIN, robot: robot_lib.RobotSpec = robot_lib.DDMOMA):
  """One start/goal pair for one scene.

  Draws `num_candidates` states at once; a candidate is usable when it is collision-free with
  `margin` to spare from obstacles and the floor (`state_is_free`) and its base cell is free in the
  planar grid. The pair is the first (i, j) in row-major order of usable candidates whose bases are
  in one connected free region and `min_distance..max_distance` apart, so the result depends on the
  key alone.

  Returns:
    (start (10,), goal (10,), ok bool). When ok is False start and goal are meaningless.
  """
  u = jax.random.uniform(key, (num_candidates, robot_lib.STATE_DIM))
  states = candidate_states(u, scene, robot)
  free = jax.vmap(lambda s: state_is_free(scene, s, margin, robot))(states)
  grid, free_cells = base_free_mask(scene, robot)
  labels = geodesic.connected_components(free_cells)
  cells = jax.vmap(geodesic.cell_of, (None, 0))(grid, states[:, :2])
  label = labels[cells[:, 0], cells[:, 1]]
  usable = free & free_cells[cells[:, 0], cells[:, 1]]
  distance = geometry.safe_norm(states[:, None, :2] - states[None, :, :2])
  valid = (usable[:, None] & usable[None, :] & (label[:, None] == label[None, :])
           & (distance >= min_distance) & (distance <= max_distance))
  flat = jnp.argmax(valid.reshape(-1))
  i, j = flat // num_candidates, flat % num_candidates
  return states[i], states[j], valid.reshape(-1)[flat]


def sample_problems(key: jax.Array, scenes: scene_lib.Scene, **kwargs):
  """`sample_problem` over a batch of scenes, one key each (split from `key`); (start, goal, ok) stacked."""
  keys = jax.random.split(key, scenes.box_mask.shape[0])
  return jax.vmap(lambda k, s: sample_problem(k, s, **kwargs))(keys, scenes)


def base_geodesic_distance(scene: scene_lib.Scene, start: jax.Array, goal: jax.Array,
                           robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> jax.Array:
  """Geodesic base distance (m) from start's cell to goal's cell over the free planar grid; inf if none."""
  grid, free_cells = base_free_mask(scene, robot)
  distance = geodesic.geodesic_distance(free_cells, geodesic.cell_of(grid, start[:2]), grid.resolution)
  goal_cell = geodesic.cell_of(grid, goal[:2])
  return distance[goal_cell[0], goal_cell[1]]


def describe_collision(clearances: Clearances, tolerance: float = 0.0) -> str | None:
  """Host-side: a human reason for the first negative clearance, or None when the state is free."""
  reasons = {"base": "the base overlaps an obstacle", "arm": "an arm sphere overlaps an obstacle",
             "self": "two arm spheres overlap (self-collision)", "chassis": "an arm sphere enters the chassis",
             "room": "an arm sphere leaves the room (below the floor or past the bounds)"}
  for name, value in clearances._asdict().items():
    if float(value) < -tolerance:
      return f"{reasons[name]} (clearance {float(value):.4f} m)"
  return None


# Compiled entry points (static knobs by keyword).
sample_problem_jit = jax.jit(sample_problem, static_argnames=("num_candidates", "robot"))
state_clearances_jit = jax.jit(state_clearances, static_argnames=("robot",))


def check_problem_state(scene: scene_lib.Scene, state, name: str, tolerance: float = 1e-6,
                        robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> np.ndarray:
  """Host-side check of a user-given start or goal: length, NaN, joint limits, in the room, collision-free.

  Raises ValueError naming `name`; returns the state as float64.
  """
  array = robot_lib.check_state(state, name, robot)
  lo, hi = np.asarray(scene.bounds_min[:2]), np.asarray(scene.bounds_max[:2])
  if np.any(array[:2] < lo) or np.any(array[:2] > hi):
    raise ValueError(f"{name}: base position ({array[0]:.3f}, {array[1]:.3f}) is outside the room "
                     f"[{lo[0]}, {hi[0]}] x [{lo[1]}, {hi[1]}]")
  # Padding to power-of-two capacities bounds the number of compiled copies across scenes.
  padded = scene_lib.pad_scene(scene, scene_lib.capacity_bucket(scene.counts()))
  reason = describe_collision(state_clearances_jit(padded, jnp.asarray(array, jnp.float32), robot=robot),
                              tolerance)
  if reason is not None:
    raise ValueError(f"{name}: in collision: {reason}")
  return array
