"""Whole-body trajectories in the arc length-yaw form, as uniform cubic B-splines.

Channels: signed arc length a(t) travelled by the base (negative rate = reversing), yaw theta(t), and
the 7 joints q(t): 9 channels sharing one time axis [0, T]. The base position follows from the
nonholonomic model, x'(t) = a'(t) cos theta(t), y'(t) = a'(t) sin theta(t), integrated by Simpson's
rule, so every trajectory drives like a differential-drive base by construction.

Why a uniform cubic B-spline rather than MINCO's min-jerk quintic pieces: it is C2 (continuous
acceleration, the highest order the limits constrain), its variables are a fixed-size control-point
array that vmaps cleanly across candidates and problems, evaluation is one fixed 4x4 basis product,
clamping three control points gives the zero end velocity and acceleration exactly, and the convex-hull
property keeps joints inside their limits when the control points are. The jerk integral, which MINCO
minimises in closed form, is here an exact sum over the piecewise-constant jerk of the cubic pieces.
Time scaling uses one duration T (uniform knots); with 16 pieces (the optimiser's default) the control
points redistribute themselves to form trapezoidal speed profiles.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from ptdm_jax import geometry
from ptdm_jax import robot as robot_lib

NUM_CHANNELS = 2 + robot_lib.NUM_JOINTS  # arc length, yaw, joints
ARC, YAW = 0, 1

# Uniform cubic B-spline: p(u) = [1, u, u^2, u^3] @ _BASIS @ [c_i, c_i+1, c_i+2, c_i+3], u in [0, 1].
_BASIS = np.array([[1.0, 4.0, 1.0, 0.0], [-3.0, 0.0, 3.0, 0.0], [3.0, -6.0, 3.0, 0.0], [-1.0, 3.0, -3.0, 1.0]]) / 6.0


@struct.dataclass
class Trajectory:
  """One trajectory: start pose, spline control points and duration.

  start_xy: (2,) base position at t = 0 (m). control: (N, 9) control points of
  [arc length, yaw, q1..q7] (m, rad). duration: scalar T (s).
  """

  start_xy: jax.Array
  control: jax.Array
  duration: jax.Array

  @property
  def num_pieces(self) -> int:
    return self.control.shape[-2] - 3


def _piece_and_phase(traj: Trajectory, t: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
  pieces = traj.num_pieces
  h = traj.duration / pieces
  s = jnp.clip(t / h, 0.0, float(pieces))
  index = jnp.clip(jnp.floor(s), 0, pieces - 1).astype(jnp.int32)
  return index, s - index, h


def channel_derivatives(traj: Trajectory, t: jax.Array) -> jax.Array:
  """(4, 9): value, first, second and third time derivatives of every channel at time t (s)."""
  index, u, h = _piece_and_phase(traj, t)
  local = jax.lax.dynamic_slice_in_dim(traj.control, index, 4, axis=0)  # (4, 9)
  coeffs = geometry.matmul(jnp.asarray(_BASIS, local.dtype), local)  # coefficients in u, (4, 9)
  powers = jnp.stack([
      jnp.array([1.0, u, u**2, u**3]),
      jnp.array([0.0, 1.0, 2 * u, 3 * u**2]) / h,
      jnp.array([0.0, 0.0, 2.0, 6 * u]) / h**2,
      jnp.array([0.0, 0.0, 0.0, 6.0]) / h**3,
  ]).astype(local.dtype)
  return geometry.matmul(powers, coeffs)


def jerk_integral(traj: Trajectory) -> jax.Array:
  """Exact integral over [0, T] of the squared jerk of each channel, (9,). Cubic pieces have constant jerk."""
  c = traj.control
  h = traj.duration / traj.num_pieces
  jerk = (-c[:-3] + 3 * c[1:-2] - 3 * c[2:-1] + c[3:]) / h**3
  return jnp.sum(jerk**2, axis=0) * h


@struct.dataclass
class Samples:
  """A trajectory sampled at K + 1 uniform times t_k = k T / K (k = 0..K).

  states: (K+1, 10) [x, y, theta, q]; vel/acc: (K+1, 9) channel rates [a', theta', q'] and their
  second derivatives; times: (K+1,).
  """

  times: jax.Array
  states: jax.Array
  vel: jax.Array
  acc: jax.Array


@functools.lru_cache(maxsize=None)
def _uniform_sampling_basis(num_control: int, num_points: int) -> np.ndarray:
  """(4, num_points, num_control) maps control points to value and derivatives (per unit knot spacing).

  Uniform sample times sit at fixed fractions of T, so which piece and phase each falls on does not
  depend on T: sampling is one constant linear map, and derivatives only scale by powers of 1/h.
  """
  pieces = num_control - 3
  s = np.linspace(0.0, float(pieces), num_points)
  index = np.clip(np.floor(s), 0, pieces - 1).astype(int)
  u = s - index
  powers = np.stack([
      np.stack([np.ones_like(u), u, u**2, u**3], -1),
      np.stack([np.zeros_like(u), np.ones_like(u), 2 * u, 3 * u**2], -1),
      np.stack([np.zeros_like(u), np.zeros_like(u), 2 * np.ones_like(u), 6 * u], -1),
      np.stack([np.zeros_like(u), np.zeros_like(u), np.zeros_like(u), 6 * np.ones_like(u)], -1),
  ])  # (4, num_points, 4)
  basis = np.zeros((4, num_points, num_control))
  local = powers @ _BASIS  # (4, num_points, 4): weights of the piece's four control points
  for k in range(4):
    np.add.at(basis, (slice(None), np.arange(num_points), index + k), local[:, :, k])
  return basis


def sample_uniform(traj: Trajectory, num_intervals: int) -> Samples:
  """Samples at num_intervals + 1 uniform times; x, y by Simpson's rule on each interval."""
  num_control = traj.control.shape[-2]
  # Interval ends and midpoints together: 2 * num_intervals + 1 uniform points.
  basis = jnp.asarray(_uniform_sampling_basis(num_control, 2 * num_intervals + 1), traj.control.dtype)
  h = traj.duration / traj.num_pieces
  scale = jnp.stack([jnp.ones_like(h), 1.0 / h, 1.0 / h**2])
  derivs = (jnp.einsum("dpn,nc->dpc", basis[:3], traj.control, precision=geometry.EXACT)
            * scale[:, None, None])  # (3, 2K+1, 9)
  planar_rate = derivs[1, :, ARC, None] * jnp.stack([jnp.cos(derivs[0, :, YAW]), jnp.sin(derivs[0, :, YAW])], -1)
  ends, mids = planar_rate[0::2], planar_rate[1::2]
  step = traj.duration / num_intervals
  increments = (ends[:-1] + 4 * mids + ends[1:]) * step / 6.0
  xy = traj.start_xy + jnp.concatenate([jnp.zeros((1, 2), increments.dtype), jnp.cumsum(increments, 0)])
  at_ends = derivs[:, 0::2]
  states = jnp.concatenate([xy, at_ends[0, :, YAW:YAW + 1], at_ends[0, :, 2:]], axis=1)
  times = jnp.linspace(0.0, 1.0, num_intervals + 1) * traj.duration
  return Samples(times, states, at_ends[1], at_ends[2])


def final_xy(traj: Trajectory, num_intervals: int = 64) -> jax.Array:
  """Base position at t = T (m)."""
  return sample_uniform(traj, num_intervals).states[-1, :2]


def states_at_steps(traj: Trajectory, dt: float, num_steps: int) -> jax.Array:
  """(num_steps + 1, 10) states at t = k dt (k = 0..num_steps), clamped to t <= T; jittable.

  Channels are evaluated exactly at those times; x, y by Simpson's rule over each dt step. Times past T
  repeat the final state, so a fixed `num_steps` serves every duration up to num_steps * dt.
  """
  times = jnp.minimum(jnp.arange(num_steps + 1) * dt, traj.duration)
  mids = 0.5 * (times[1:] + times[:-1])
  at = jax.vmap(channel_derivatives, (None, 0))
  derivs, mid_derivs = at(traj, times), at(traj, mids)
  rate = lambda d: d[:, 1, ARC, None] * jnp.stack([jnp.cos(d[:, 0, YAW]), jnp.sin(d[:, 0, YAW])], -1)
  ends, middle = rate(derivs), rate(mid_derivs)
  increments = (ends[:-1] + 4 * middle + ends[1:]) * (times[1:] - times[:-1])[:, None] / 6.0
  xy = traj.start_xy + jnp.concatenate([jnp.zeros((1, 2), increments.dtype), jnp.cumsum(increments, 0)])
  return jnp.concatenate([xy, derivs[:, 0, YAW:YAW + 1], derivs[:, 0, 2:]], axis=1)


_states_at_steps = jax.jit(states_at_steps, static_argnums=(1, 2))


def steps_to_end(duration, dt: float) -> np.ndarray:
  """Host-side, elementwise: the number of dt steps that reach t = duration, so rows 0..that of
  `states_at_steps` are the trajectory and later rows repeat its final state."""
  return np.ceil(np.asarray(duration, np.float64) / dt - 1e-9).astype(int)


def states_every(traj: Trajectory, dt: float = 0.01) -> np.ndarray:
  """Host-side: (M, 10) float64 states from t = 0 to T every dt seconds, the last one at exactly T.

  Compiles once per power-of-two bucket of the step count, not once per duration.
  """
  duration = float(traj.duration)
  if not np.isfinite(duration) or duration <= 0.0:
    raise ValueError(f"duration: expected a positive finite number of seconds, got {duration}")
  steps = int(steps_to_end(duration, dt))
  bucket = 1 << max(8, (steps - 1).bit_length())
  states = np.asarray(_states_at_steps(traj, float(dt), bucket), dtype=np.float64)
  return states[:steps + 1]


def repeat_last(states: np.ndarray, size: int) -> np.ndarray:
  """States (M, D), M <= size, with the last one repeated up to `size` rows, so that jitted checks of
  trajectories of many lengths share one compiled program."""
  return np.concatenate([states, np.repeat(states[-1:], size - len(states), 0)])


def pad_to_power_of_two(states: np.ndarray) -> np.ndarray:
  """`repeat_last` up to the next power of two of M: one compiled program per bucket."""
  return repeat_last(states, 1 << (len(states) - 1).bit_length())


def clamped_control(start: jax.Array, goal_channels: jax.Array, interior: jax.Array) -> jax.Array:
  """(N, 9) control points: three copies of the start channels, the interior, three of the goal channels.

  start: (10,) start state (its arc length channel is 0); goal_channels: (9,) [final arc, yaw, q] at T.
  Tripled ends give zero velocity and acceleration at both ends.
  """
  start_channels = jnp.concatenate([jnp.zeros(1, start.dtype), start[2:]])
  return jnp.concatenate([jnp.broadcast_to(start_channels, (3, NUM_CHANNELS)), interior,
                          jnp.broadcast_to(goal_channels, (3, NUM_CHANNELS))])


def path_arc_length(path_xy: jax.Array) -> jax.Array:
  """(M,) cumulative planar arc length along an (M, 2) polyline, starting at 0."""
  seg = jnp.linalg.norm(jnp.diff(path_xy, axis=0), axis=-1)
  return jnp.concatenate([jnp.zeros(1, seg.dtype), jnp.cumsum(seg)])


def resample_by_arc_length(path: jax.Array, num: int = 64) -> jax.Array:
  """(num, D) states uniform in xy arc length along an (M, D) path (columns 0, 1 are x, y).

  Other columns are interpolated linearly in arc length; a path that does not move in xy (a turn or an
  arm motion in place) is resampled uniformly in its index instead.
  """
  arc = path_arc_length(path[:, :2])
  total = arc[-1]
  index_param = jnp.linspace(0.0, 1.0, path.shape[0])
  param = jnp.where(total > 1e-9, arc / jnp.maximum(total, 1e-9), index_param)
  target = jnp.linspace(0.0, 1.0, num)
  return jax.vmap(lambda column: jnp.interp(target, param, column), in_axes=1, out_axes=1)(path)
