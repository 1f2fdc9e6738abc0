"""The differential-drive mobile manipulator (DDMoMa): constants, forward kinematics, keypoints.

This module is the single source of truth for the robot. Everything else (the MJCF in `assets/`,
the optimiser's limits, the network's keypoint sequence, the referee) reads its numbers from `DDMOMA`.

State convention: `s = [x, y, theta, q1..q7]` (10 numbers, metres and radians), the path form used by
the network is `[x, y, cos theta, sin theta, q1..q7]` (11 numbers).

All functions take one state; batch them with `jax.vmap`.
"""

from __future__ import annotations

import dataclasses
import math
from typing import NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from ptdm_jax import geometry

STATE_DIM = 10
PATH_STATE_DIM = 11
PATH_WAYPOINTS = 64  # waypoints of a path in the network's form (the expert's arc-length resampling)
NUM_JOINTS = 7
NUM_SPHERES = 12
NUM_KEYPOINTS = 9
KEYPOINT_DIM = 4  # a keypoint row: [x, y, z, feature]


@dataclasses.dataclass(frozen=True)
class RobotSpec:
  """Geometry and limits of a differential-drive base carrying a 7-DoF arm (a RealMan RM75).

  Hashable, so it can be a static argument of a jitted function.
  """

  # Chassis box (full edge lengths, m); its top is at z = chassis_size[2].
  chassis_size: tuple[float, float, float] = (0.685, 0.57, 0.155)
  # Base collision model: a vertical cylinder from z = 0 to z = base_height.
  base_radius: float = 0.4
  base_height: float = 0.155
  # Arm mount in the base frame (relative to the chassis top centre) and its yaw about z.
  mount_offset: tuple[float, float, float] = (0.0, 0.115, 0.016)
  mount_yaw: float = -math.pi / 4
  # Segment lengths along the local z axis, split at the joints (segment i ends at joint i+1).
  segment_lengths: tuple[float, ...] = (0.139, 0.1015, 0.1525, 0.1035, 0.1285, 0.0815, 0.144, 0.05)
  # Joint axes in the local frame: "z" for joints 1, 3, 5, 7 and "y" for joints 2, 4, 6.
  joint_axes: tuple[str, ...] = ("z", "y", "z", "y", "z", "y", "z")
  # Symmetric joint limits |q_i| <= joint_limits[i] (rad).
  joint_limits: tuple[float, ...] = (3.1, 2.26, 3.1, 2.355, 3.1, 2.23, 6.28)
  # Collision spheres: the segment each sits on, its offset along local z from that segment's start, radius.
  sphere_segment: tuple[int, ...] = (0, 0, 1, 2, 2, 3, 4, 4, 5, 6, 6, 7)
  sphere_offset: tuple[float, ...] = (
      0.049, 0.139, 0.1015, 0.0725, 0.1525, 0.1035, 0.0585, 0.1285, 0.0815, 0.074, 0.144, 0.1)
  sphere_radius: tuple[float, ...] = (
      0.06, 0.06, 0.08, 0.055, 0.055, 0.07, 0.055, 0.055, 0.06, 0.055, 0.055, 0.08)
  # Self-collision: spheres i < j with j > i + 1 must not overlap; spheres with index >= this must
  # keep out of the chassis cylinder (radius base_radius, up to z = base_height + chassis_margin).
  first_chassis_checked_sphere: int = 3
  chassis_margin: float = 0.016
  # A compact arm posture folded over the base (top of the arm at 0.498 m, within 0.27 m of the base
  # centre, free of self-collision by > 2 cm): a seed for passing under low obstacles. Found by a
  # random search over joint space minimising height, then footprint; tests check its properties.
  tucked_joints: tuple[float, ...] = (2.81, -1.65, -1.44, -1.65, -0.13, -1.56, 0.0)
  # Dynamic limits.
  max_speed: float = 1.0  # |v|, m/s
  max_accel: float = 0.8  # |dv/dt|, m/s^2
  max_yaw_rate: float = 1.25  # |omega|, rad/s
  max_yaw_accel: float = 1.0  # |domega/dt|, rad/s^2
  max_joint_speed: float = 2.35  # rad/s
  max_joint_accel: float = 6.28  # rad/s^2

  @property
  def mount_height(self) -> float:
    """Height of the arm mount above the floor (m)."""
    return self.chassis_size[2] + self.mount_offset[2]

  @property
  def _upright_spheres(self) -> list[int]:
    """Spheres on the segments before the first non-z joint: on the mount's vertical axis whatever the joints."""
    upright_segments = next((i + 1 for i, axis in enumerate(self.joint_axes) if axis != "z"), len(self.joint_axes))
    return [k for k, segment in enumerate(self.sphere_segment) if segment < upright_segments]

  @property
  def column_top(self) -> float:
    """Top (m above the floor) of the arm's fixed column: the spheres no joint can move (0.49 m here). No posture
    takes the robot under an obstacle lower than this where the column passes."""
    starts = self.mount_height + np.concatenate([[0.0], np.cumsum(self.segment_lengths)])
    return float(max(starts[self.sphere_segment[k]] + self.sphere_offset[k] + self.sphere_radius[k]
                     for k in self._upright_spheres))

  @property
  def column_reach(self) -> float:
    """Planar distance (m) from the base axis within which the fixed column lies at any yaw."""
    return float(math.hypot(*self.mount_offset[:2]) + max(self.sphere_radius[k] for k in self._upright_spheres))

  @property
  def self_collision_pairs(self) -> np.ndarray:
    """(P, 2) int array of sphere index pairs (i, j), j > i + 1, checked for self-collision."""
    n = len(self.sphere_radius)
    return np.array([(i, j) for i in range(n) for j in range(i + 2, n)], dtype=np.int32)


DDMOMA = RobotSpec()


class ArmPoints(NamedTuple):
  """World-frame points of forward kinematics (metres); leading axes are those of the states."""

  sphere_centres: jax.Array  # (..., 12, 3)
  joint_positions: jax.Array  # (..., 7, 3): joint i's origin, i = 1..7
  mount_position: jax.Array  # (..., 3)


# Forward kinematics keeps each 3-vector as a tuple of its components, each of the states' batch shape, so the
# whole chain is elementwise over the batch: on GPU, batched 3x3 dots ran as separate small-matrix kernels (FK
# several times slower than its arithmetic), and on CPU a vmapped chain of stacked 3-vectors took 1.6x as long
# as this with its gradient (session 28).
Vector = tuple[jax.Array, jax.Array, jax.Array]
# Elementwise as it is, the chain is fused whole into each consumer, which on GPU recomputes it per output element:
# an H100 spent 62 % of the optimiser's time in such fusions (three, at two batch shapes). There, materialising the
# frame every 3rd joint cut the optimiser's iteration 481 -> 166 us and the cost's value-and-gradient 5.9x, with the
# same plans; on this CPU the same barriers made the value-and-gradient 1.3-1.7x slower, so they are GPU-only
# (results/fk_fusion_s29/).
_MATERIALISE_FRAME_EVERY = 3


def _axpy(a: Vector, b: Vector, k) -> Vector:
  """a + k b."""
  return tuple(ai + k * bi for ai, bi in zip(a, b))


def _turn(columns: tuple[Vector, Vector, Vector], axis: str, angle: jax.Array) -> tuple[Vector, Vector, Vector]:
  """The columns of `R @ R_axis(angle)` from those of R (a rotation about local z or y mixes two columns)."""
  c, s = jnp.cos(angle), jnp.sin(angle)
  x, y, z = columns
  mix = lambda a, b, ka, kb: tuple(ka * ai + kb * bi for ai, bi in zip(a, b))
  if axis == "z":
    return (mix(x, y, c, s), mix(y, x, c, -s), z)
  if axis == "y":
    return (mix(x, z, c, -s), y, mix(x, z, s, c))
  raise ValueError(f"joint axis: expected 'z' or 'y', got {axis!r}")


def forward_kinematics(state: jax.Array, robot: RobotSpec = DDMOMA, materialise_frames: bool | None = None
                       ) -> ArmPoints:
  """Collision-sphere centres, joint origins and mount position of states `[x, y, theta, q1..q7]` (..., 10).

  materialise_frames: put optimisation barriers on the chain (the same values; see `_MATERIALISE_FRAME_EVERY`);
  None: where the default backend is a GPU, read when traced."""
  x, y, theta, q = state[..., 0], state[..., 1], state[..., 2], state[..., 3:]
  c, s = jnp.cos(theta), jnp.sin(theta)
  zero, one = jnp.zeros_like(x), jnp.ones_like(x)
  mx, my, mz = robot.mount_offset
  mount_position = (x + c * mx - s * my, y + s * mx + c * my, zero + (robot.chassis_size[2] + mz))
  cy, sy = jnp.cos(theta + robot.mount_yaw), jnp.sin(theta + robot.mount_yaw)
  columns = ((cy, sy, zero), (-sy, cy, zero), (zero, zero, one))
  position = mount_position
  materialise = jax.default_backend() == "gpu" if materialise_frames is None else materialise_frames
  segment_starts, segment_axes = [], []
  for i, length in enumerate(robot.segment_lengths):
    segment_starts.append(position)
    segment_axes.append(columns[2])
    position = _axpy(position, columns[2], length)
    if i < NUM_JOINTS:
      columns = _turn(columns, robot.joint_axes[i], q[..., i])
      if materialise and (i + 1) % _MATERIALISE_FRAME_EVERY == 0:
        position, columns = jax.lax.optimization_barrier((position, columns))
  stack = lambda vectors: jnp.stack([jnp.stack(v, -1) for v in vectors], -2)
  sphere_centres = stack([_axpy(segment_starts[k], segment_axes[k], offset)
                          for k, offset in zip(robot.sphere_segment, robot.sphere_offset)])
  return ArmPoints(sphere_centres, stack(segment_starts[1:NUM_JOINTS + 1]), jnp.stack(mount_position, -1))


def sphere_centres(state: jax.Array, robot: RobotSpec = DDMOMA) -> jax.Array:
  """(..., 12, 3) world-frame collision-sphere centres of states (..., 10)."""
  return forward_kinematics(state, robot).sphere_centres


def self_clearances(state: jax.Array, robot: RobotSpec = DDMOMA) -> tuple[jax.Array, jax.Array]:
  """Self-collision clearances of one state (m); the state is self-collision-free iff all are >= 0.

  Returns (pair_gaps (P,), chassis (12 - first_chassis_checked_sphere,)): for each checked sphere pair
  the distance between surfaces; for each checked sphere the larger of its height above the chassis
  top (+ margin) and its distance outside the chassis radius, the rule of the robot's reference sheet.
  """
  return self_clearances_of(sphere_centres(state, robot), state, robot)


def self_clearances_of(centres: jax.Array, state: jax.Array, robot: RobotSpec = DDMOMA
                       ) -> tuple[jax.Array, jax.Array]:
  """`self_clearances` from the state's (12, 3) sphere centres, for callers that have them already; leading axes
  of `centres` (..., 12, 3) and `state` (..., 10) are batch axes, to be given whole rather than vmapped."""
  radii = sphere_radii(robot)
  pairs = robot.self_collision_pairs
  # Pair differences as one (P, 12) @ (12, 3) product: its gradient is a product too, where gathers
  # backpropagate as scatters (2x slower for this term on CPU). Written over the batch axes with the pairs
  # after them: a vmapped product put the pairs first, and its norms ran 2x slower (CPU, session 28).
  one_hot = np.eye(radii.shape[0], dtype=np.float32)
  difference = jnp.asarray(one_hot[pairs[:, 0]] - one_hot[pairs[:, 1]], centres.dtype)  # (P, 12)
  gaps = (geometry.safe_norm(jnp.einsum("pj,...jd->...pd", difference, centres, precision=geometry.EXACT))
          - radii[pairs[:, 0]] - radii[pairs[:, 1]])
  first = robot.first_chassis_checked_sphere
  above = centres[..., first:, 2] - radii[first:] - (robot.base_height + robot.chassis_margin)
  radial = geometry.safe_norm(centres[..., first:, :2] - state[..., None, :2]) - robot.base_radius - radii[first:]
  return gaps, jnp.maximum(above, radial)


def sphere_radii(robot: RobotSpec = DDMOMA) -> jax.Array:
  """(12,) collision-sphere radii (m), in the order of `sphere_centres`."""
  return jnp.asarray(robot.sphere_radius)


def normalise_joints(q: jax.Array, robot: RobotSpec = DDMOMA) -> jax.Array:
  """Joint angles mapped to [-1, 1] by their limits: (2q - max - min) / (max - min)."""
  return q / jnp.asarray(robot.joint_limits, q.dtype)


def denormalise_joints(q_normalised: jax.Array, robot: RobotSpec = DDMOMA) -> jax.Array:
  """Inverse of `normalise_joints`."""
  return q_normalised * jnp.asarray(robot.joint_limits, q_normalised.dtype)


def keypoints(state: jax.Array, robot: RobotSpec = DDMOMA) -> jax.Array:
  """The keypoint sequence (KSE) of one state: (9, 4) rows `[x, y, z, feature]`.

  Row 0 is the base centre on the floor (feature cos theta), row 1 the arm mount (feature sin theta),
  rows 2..8 the origins of joints 1..7 (feature: that joint's angle normalised to [-1, 1]).
  """
  points = forward_kinematics(state, robot)
  theta = state[2]
  base = jnp.array([state[0], state[1], 0.0], state.dtype)
  xyz = jnp.concatenate([base[None], points.mount_position[None], points.joint_positions])
  feature = jnp.concatenate([jnp.stack([jnp.cos(theta), jnp.sin(theta)]),
                             normalise_joints(state[3:], robot)])
  return jnp.concatenate([xyz, feature[:, None]], axis=1)


def task_keypoints(start: jax.Array, goal: jax.Array, robot: RobotSpec = DDMOMA) -> jax.Array:
  """(18, 4) keypoint tokens of a task: the start's 9 keypoints, then the goal's.

  Built from the true start and goal headings; the caller expresses them in whichever frame it needs.
  """
  return jnp.concatenate([keypoints(start, robot), keypoints(goal, robot)])


def to_path_form(state: jax.Array) -> jax.Array:
  """`[x, y, theta, q]` (10) -> `[x, y, cos theta, sin theta, q]` (11)."""
  return jnp.concatenate([state[:2], jnp.cos(state[2:3]), jnp.sin(state[2:3]), state[3:]])


def from_path_form(path_state: jax.Array) -> jax.Array:
  """`[x, y, cos, sin, q]` (11) -> `[x, y, theta, q]` (10); (cos, sin) need not be unit length."""
  theta = jnp.arctan2(path_state[3], path_state[2])
  return jnp.concatenate([path_state[:2], theta[None], path_state[4:]])


def check_state(state, name: str = "state", robot: RobotSpec = DDMOMA) -> np.ndarray:
  """Host-side validation of a user-given state; returns it as a float64 numpy array.

  Raises ValueError naming `name` for a wrong length, non-finite values or joints beyond their limits.
  """
  try:
    array = np.asarray(state, dtype=np.float64)
  except (TypeError, ValueError) as err:
    raise ValueError(f"{name}: expected {STATE_DIM} numbers [x, y, theta, q1..q7], got {state!r}") from err
  if array.shape != (STATE_DIM,):
    raise ValueError(f"{name}: expected {STATE_DIM} numbers [x, y, theta, q1..q7], got shape {array.shape}")
  if not np.all(np.isfinite(array)):
    raise ValueError(f"{name}: contains NaN or infinity: {array.tolist()}")
  limits = np.asarray(robot.joint_limits)
  beyond = np.nonzero(np.abs(array[3:]) > limits + 1e-6)[0]  # float32 copies of the limits round up
  if beyond.size:
    j = int(beyond[0])
    raise ValueError(f"{name}: joint q{j + 1} = {array[3 + j]:.4f} rad is beyond its limit +-{limits[j]}")
  return array


def random_states(key: jax.Array, num: int, half_extent: float = 4.5,
                  robot: RobotSpec = DDMOMA) -> jax.Array:
  """(num, 10) states with base xy uniform in a square, yaw uniform, joints uniform within limits."""
  k_xy, k_theta, k_q = jax.random.split(key, 3)
  xy = jax.random.uniform(k_xy, (num, 2), minval=-half_extent, maxval=half_extent)
  theta = jax.random.uniform(k_theta, (num, 1), minval=-jnp.pi, maxval=jnp.pi)
  limits = jnp.asarray(robot.joint_limits)
  q = jax.random.uniform(k_q, (num, NUM_JOINTS), minval=-limits, maxval=limits)
  return jnp.concatenate([xy, theta, q], axis=1)
