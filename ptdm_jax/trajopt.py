"""Gradient-based whole-body trajectory optimisation over SDF grids (arc length-yaw form).

One candidate's cost is written once (`objective`): jerk + time + smoothed penalties on the dynamic
limits, joint limits, base clearance on the 2-D field, arm clearance on the 3-D grid and
self-collision, plus an augmented-Lagrangian term that brings the final base position to the goal.
`optimize` runs L-BFGS on all candidates of one problem at once (vmap), stops once some candidate passes
the acceptance test with a cost that improved by less than `converged_fraction` over the last check, and
keeps the shortest feasible one (optionally polished further on its own); vmap it again over problems.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from typing import Any, Callable, NamedTuple

import jax
import jax.flatten_util
import jax.numpy as jnp
from flax import struct

from ptdm_jax import clearance
from ptdm_jax import geometry
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib
from ptdm_jax import sdf as sdf_lib
from ptdm_jax import trajectory as traj_lib


@dataclasses.dataclass(frozen=True)
class TrajOptConfig:
  """Static settings of the optimiser (hashable: a jit static argument)."""

  num_pieces: int = 16
  samples_per_piece: int = 6  # penalty samples per spline piece
  check_samples_per_piece: int = 16  # denser samples for the acceptance test
  max_iterations: int = 300  # one cost evaluation per candidate each (line-search trials included), counted in
  # blocks of check_every; each block also re-evaluates its starting point once
  check_every: int = 20  # iterations between acceptance tests and multiplier updates
  # A feasible candidate is accepted once its cost improves by less than this fraction per check.
  converged_fraction: float = 1e-3
  # Screening: after one block of `screen_iterations` and its check, only the `survivors` candidates of least
  # cost run on (0 keeps all): on a CPU each evaluation costs about linearly in candidates. Where none of them
  # passes, the others' screened states are measured for an answer; a planner then runs every candidate together
  # (`survivors=0`) in a second call for those problems alone (`planner.Planner`).
  survivors: int = 0
  screen_iterations: int = 20
  # Polishing: once a candidate is accepted, it alone runs on for up to this many iterations, until its cost improves
  # by less than `polish_fraction` per check; its latest checked point that passes, if no slower, replaces it.
  # An early `converged_fraction` finds a plan fast; polishing shortens it at one candidate's cost per evaluation.
  polish_iterations: int = 0
  polish_fraction: float = 1e-3
  lbfgs_memory: int = 10
  # The optimiser's variables divided by these (the 9 channels' interior control points, arc_end, log_duration;
  # () none): L-BFGS scales its steps by one number, and the cost's curvature (its Hessian's diagonal at PTDM's
  # seeds) is ~50-3400x larger along the base's channels than along the joints'. These are the square roots of the
  # factors that would equalise it (medians over the 100 seeds of 10 Mixed problems): the full factors made PTDM's
  # plans 3.6 % longer on 40 Mixed problems, these 1.3 % shorter on 150 in 7 % fewer iterations, the classical
  # planner's 0.4 % shorter (results/variable_scale_s51).
  variable_scale: tuple[float, ...] = (1.05, 0.96, 2.8, 2.7, 3.9, 3.4, 5.4, 4.4, 7.6, 1.4, 0.87)
  armijo: float = 1e-4  # sufficient-decrease fraction of the line search
  # Cost weights (reference: time 50, velocity coupling 300, accelerations 3000, collisions 5e5,
  # joint limits 500); dynamic-limit penalties act on dimensionless ratios.
  w_jerk: float = 1.0
  w_time: float = 50.0
  w_coupling: float = 3e4
  w_accel: float = 3e4
  w_joint_dynamics: float = 3e4
  w_collision: float = 2e6
  w_joint_limits: float = 5e3
  smooth_width: float = 0.01  # width of the cubic start of the smoothed ReLU
  # Penalties aim slightly inside the limits so the optimum lands within the acceptance tolerance.
  limit_margin: float = 0.025
  limit_tolerance: float = 0.01  # acceptance: dynamic limits may be exceeded by 1 %
  base_clearance_factor: float = 1.05  # 2-D field >= 1.05 base radius (+ grid_margin)
  arm_clearance_factor: float = 1.1  # 3-D field >= 1.1 sphere radius (+ grid_margin)
  # The grids' interpolation error reaches ~2-3 cm near edges and corners at 0.1 m cells; the cost keeps
  # this much extra clearance so the exact acceptance test (and the referee) agree with it.
  grid_margin: float = 0.03
  # Acceptance: exact clearance at the dense samples must exceed this, covering motion between samples.
  exact_margin: float = 0.003
  # Self-collision slack in the cost; below the 3.5 mm fixed gap of spheres 5 and 7, which no joint changes.
  self_margin: float = 0.003
  goal_tolerance: float = 0.01  # final base xy within 1 cm
  penalty_init: float = 1e3  # augmented-Lagrangian weight of the final-position equality
  penalty_growth: float = 2.0
  penalty_max: float = 1e6
  # Gauss-Newton steps that move the variables onto the final-xy equality before each acceptance test
  # (minimum-norm corrections); without them the equality is the last constraint met.
  goal_projection_steps: int = 2
  time_factor: float = 1.3  # initial duration = factor x trapezoidal time
  robot: robot_lib.RobotSpec = robot_lib.DDMOMA

  @property
  def num_control(self) -> int:
    return self.num_pieces + 3


@struct.dataclass
class PlanningProblem:
  """What the optimiser needs of one task: boundary states, the scene and its distance grids.

  The cost reads the grids (cheap, smooth); the acceptance test reads the exact scene geometry, so a
  trajectory is never accepted on the strength of the grids' interpolation error.
  """

  start: jax.Array  # (10,)
  goal: jax.Array  # (10,)
  scene: scene_lib.Scene
  sdf_grid: sdf_lib.SdfGrid  # 3-D field for the arm
  base_grid: sdf_lib.SdfGrid  # 2-D field for the base


@struct.dataclass
class Params:
  """Optimisation variables of one candidate."""

  interior: jax.Array  # (N - 6, 9) free control points
  arc_end: jax.Array  # final arc length (m), signed
  log_duration: jax.Array  # log T (s)


@struct.dataclass
class Candidate:
  """Fixed data of one candidate.

  goal_yaw: the goal heading unwrapped to the branch its seed turns through.
  active: False for padding candidates (a route that was not found), which are never accepted.
  """

  goal_yaw: jax.Array
  active: jax.Array


def smooth_relu(x: jax.Array, width: float) -> jax.Array:
  """C2 penalty: 0 for x <= 0, x^3 / (3 w) up to w, then the matching quadratic."""
  cubic = x**3 / (3.0 * width)
  quadratic = width**2 / 3.0 + width * (x - width) + (x - width) ** 2
  return jnp.where(x <= 0.0, 0.0, jnp.where(x < width, cubic, quadratic))


def _smooth_abs(x: jax.Array) -> jax.Array:
  return jnp.sqrt(x * x + 1e-8)


def build_trajectory(params: Params, candidate: Candidate, problem: PlanningProblem) -> traj_lib.Trajectory:
  goal_channels = jnp.concatenate([params.arc_end[None], candidate.goal_yaw[None], problem.goal[3:]])
  control = traj_lib.clamped_control(problem.start, goal_channels, params.interior)
  return traj_lib.Trajectory(problem.start[:2], control, jnp.exp(params.log_duration))


class Violations(NamedTuple):
  """Per-sample constraint values; positive means violated. Dynamic ones are ratios minus one."""

  coupling: jax.Array  # (K,)  |v|/v_max + |w|/w_max - 1
  accel: jax.Array  # (K, 2) base linear and yaw acceleration
  joint_speed: jax.Array  # (K, 7)
  joint_accel: jax.Array  # (K, 7)
  joint_limits: jax.Array  # (K, 7)
  base_clearance: jax.Array | None  # (K,) metres short of the required base clearance (None: not measured)
  arm_clearance: jax.Array | None  # (K, 12) metres short of the required sphere clearance (None: not measured)
  self_collision: jax.Array  # (K, P + S) metres short of self clearance (pairs, then spheres vs chassis)


def violations(samples: traj_lib.Samples, problem: PlanningProblem, base_target: float, arm_factor: float,
               arm_margin: float, self_margin: float, robot: robot_lib.RobotSpec) -> Violations:
  """Constraint values at every sample of a trajectory, clearances on the grids.

  base_target: required planar base clearance (m); arm spheres need arm_factor * r + arm_margin;
  self-collision clearances (`robot.self_clearances_of`) need self_margin.
  """
  motion, centres = motion_violations(samples, self_margin, robot)
  base, arm = clearance_shortfalls(samples.states, centres, problem, base_target, arm_factor, arm_margin, robot)
  return motion._replace(base_clearance=base, arm_clearance=arm)


def motion_violations(samples: traj_lib.Samples, self_margin: float,
                      robot: robot_lib.RobotSpec) -> tuple[Violations, jax.Array]:
  """The constraints that need no scene: `Violations` with the base and arm clearances None, and the sphere
  centres (K, 12, 3) of the samples."""
  v, w = samples.vel[:, traj_lib.ARC], samples.vel[:, traj_lib.YAW]
  acc = samples.acc[:, :2] / jnp.array([robot.max_accel, robot.max_yaw_accel])
  coupling = _smooth_abs(v) / robot.max_speed + _smooth_abs(w) / robot.max_yaw_rate - 1.0
  joint_speed = _smooth_abs(samples.vel[:, 2:]) / robot.max_joint_speed - 1.0
  joint_accel = _smooth_abs(samples.acc[:, 2:]) / robot.max_joint_accel - 1.0
  joint_limits = jnp.abs(samples.states[:, 3:]) / jnp.asarray(robot.joint_limits) - 1.0
  centres = robot_lib.sphere_centres(samples.states, robot)  # (K, 12, 3)
  gaps, chassis = robot_lib.self_clearances_of(centres, samples.states, robot)
  self_collision = self_margin - jnp.concatenate([gaps, chassis], axis=1)
  return Violations(coupling, jnp.abs(acc) - 1.0, joint_speed, joint_accel, joint_limits, None, None,
                    self_collision), centres


def clearance_shortfalls(states: jax.Array, centres: jax.Array, problem: PlanningProblem, base_target: float,
                         arm_factor: float, arm_margin: float, robot: robot_lib.RobotSpec,
                         exact_chunk: int = 0) -> tuple[jax.Array, jax.Array]:
  """Metres short of the required base (K,) and arm-sphere (K, 12) clearances at states (K, 10) whose sphere
  centres are (K, 12, 3): on the grids, or with `exact_chunk` on the scene's primitives, that many consecutive
  states at a time against the boxes nearest them (`clearance.path_scene_distances`)."""
  if exact_chunk:
    base_distance, arm_distance = clearance.path_scene_distances(problem.scene, states, centres, exact_chunk, robot)
  else:
    base_distance = sdf_lib.lookup_many(problem.base_grid, states[:, :2])
    arm_distance = sdf_lib.lookup_many(problem.sdf_grid, centres)
  radii = jnp.asarray(robot.sphere_radius)
  # The scene has no floor primitive: the floor plane z = 0 bounds every sphere's clearance too.
  return base_target - base_distance, arm_factor * radii + arm_margin - jnp.minimum(arm_distance, centres[..., 2])


def objective(params: Params, multiplier: jax.Array, penalty: jax.Array, candidate: Candidate,
              problem: PlanningProblem, config: TrajOptConfig) -> jax.Array:
  """Scalar cost of one candidate under the current augmented-Lagrangian multiplier and penalty."""
  traj = build_trajectory(params, candidate, problem)
  intervals = config.num_pieces * config.samples_per_piece
  samples = traj_lib.sample_uniform(traj, intervals)
  viol = violations(samples, problem, config.base_clearance_factor * config.robot.base_radius + config.grid_margin,
                    config.arm_clearance_factor, config.grid_margin, config.self_margin, config.robot)
  dt = traj.duration / intervals
  m, width = config.limit_margin, config.smooth_width

  def pen(x, margin=0.0):
    return jnp.sum(smooth_relu(x + margin, width))

  dynamics = (config.w_coupling * pen(viol.coupling, m) + config.w_accel * pen(viol.accel, m)
              + config.w_joint_dynamics * (pen(viol.joint_speed, m) + pen(viol.joint_accel, m)))
  collisions = config.w_collision * (pen(viol.base_clearance) + pen(viol.arm_clearance) + pen(viol.self_collision))
  limits = config.w_joint_limits * pen(viol.joint_limits, m)
  residual = samples.states[-1, :2] - problem.goal[:2]
  equality = geometry.dot(multiplier, residual) + 0.5 * penalty * jnp.sum(residual**2)
  return (config.w_jerk * jnp.sum(traj_lib.jerk_integral(traj)) + config.w_time * traj.duration
          + dt * (dynamics + collisions + limits) + equality)


class Assessment(NamedTuple):
  feasible: jax.Array  # bool
  duration: jax.Array  # s
  worst_limit_ratio: jax.Array  # max over dynamic and joint limits of |value| / limit
  min_base_clearance: jax.Array  # m, exact planar distance minus base radius and exact_margin (NaN: not measured)
  min_arm_clearance: jax.Array  # m, exact distance minus each sphere's radius and exact_margin (NaN: not measured)
  max_self_overlap: jax.Array  # m
  goal_error: jax.Array  # m


def assess_without_scene(params: Params, candidate: Candidate, problem: PlanningProblem,
                         config: TrajOptConfig) -> tuple[Assessment, jax.Array, jax.Array]:
  """The acceptance test on dense samples but for the scene: limits within tolerance, no self-collision, goal
  reached. `feasible` says these pass; the clearances are NaN (not measured). Also returns the dense states
  (K, 10) and their sphere centres (K, 12, 3) for `exact_clearances`."""
  traj = build_trajectory(params, candidate, problem)
  samples = traj_lib.sample_uniform(traj, config.num_pieces * config.check_samples_per_piece)
  viol, centres = motion_violations(samples, 0.0, config.robot)
  worst = 1.0 + jnp.max(jnp.array([viol.coupling.max(), viol.accel.max(), viol.joint_speed.max(),
                                   viol.joint_accel.max(), viol.joint_limits.max()]))
  goal_error = jnp.linalg.norm(samples.states[-1, :2] - problem.goal[:2])
  unmeasured = jnp.asarray(jnp.nan, traj.duration.dtype)
  partial = Assessment(candidate.active, traj.duration, worst, unmeasured, unmeasured, viol.self_collision.max(),
                       goal_error)
  checks = passed_checks(partial, config)
  passes = candidate.active & functools.reduce(jnp.logical_and, (checks[c] for c in SCENELESS_CHECKS))
  return partial._replace(feasible=passes), samples.states, centres


# The acceptance test's checks (`passed_checks`): the first four need no scene.
SCENELESS_CHECKS = ("duration", "limits", "self-collision", "goal")


def passed_checks(assessment: Assessment, config: TrajOptConfig) -> dict[str, Any]:
  """Whether each check of the acceptance test passes, from an assessment's values (jax or host floats). NaN
  fails, so an unmeasured clearance fails its check."""
  a = assessment
  # (x - x == 0 is isfinite for jax arrays and host floats alike: inf - inf and NaN - NaN are NaN)
  return {"duration": a.duration - a.duration == 0.0, "limits": a.worst_limit_ratio <= 1.0 + config.limit_tolerance,
          "self-collision": a.max_self_overlap <= 0.0, "goal": a.goal_error <= config.goal_tolerance,
          "base clearance": a.min_base_clearance >= 0.0, "arm clearance": a.min_arm_clearance >= 0.0}


def exact_clearances(states: jax.Array, centres: jax.Array, problem: PlanningProblem,
                     config: TrajOptConfig) -> tuple[jax.Array, jax.Array]:
  """Least exact base and arm clearance (m) over states (K, 10) with sphere centres (K, 12, 3), beyond the radii
  and `exact_margin`."""
  base, arm = clearance_shortfalls(states, centres, problem, config.robot.base_radius + config.exact_margin, 1.0,
                                   config.exact_margin, config.robot, exact_chunk=config.check_samples_per_piece)
  return -base.max(), -arm.max()


def assess_all(params: Params, candidates: Candidate, problem: PlanningProblem, config: TrajOptConfig,
               measure: jax.Array | None = None) -> Assessment:
  """Acceptance test of C candidates (leading axis): limits within tolerance, no contact with the scene's
  primitives, no self-collision, goal reached. The exact scene distances, most of the test's cost, are measured
  one candidate at a time and only for those in `measure` (default: all) that pass the rest; elsewhere the
  clearances are NaN and the candidate is not feasible. Under a vmap over problems each candidate's branch becomes
  a select and the distances are measured for all."""
  partial, states, centres = jax.vmap(assess_without_scene, (0, 0, None, None))(params, candidates, problem, config)
  measure = partial.feasible if measure is None else partial.feasible & measure
  unmeasured = jnp.full((2,), jnp.nan, states.dtype)

  def clearances(args):
    states, centres, wanted = args
    return jax.lax.cond(wanted, lambda: jnp.stack(exact_clearances(states, centres, problem, config)),
                        lambda: unmeasured)

  base, arm = jax.lax.map(clearances, (states, centres, measure)).T
  done = partial._replace(min_base_clearance=base, min_arm_clearance=arm)
  checks = passed_checks(done, config)
  return done._replace(feasible=measure & checks["base clearance"] & checks["arm clearance"])


def trapezoid_time(distance: jax.Array, max_rate: float, max_accel: float) -> jax.Array:
  """Minimum time to travel `distance` from rest to rest under rate and acceleration limits."""
  distance = jnp.abs(distance)
  ramp = max_rate**2 / max_accel  # distance spent accelerating plus braking at full rate
  return jnp.where(distance >= ramp, distance / max_rate + max_rate / max_accel,
                   2.0 * jnp.sqrt(distance / max_accel))


def normalised_trapezoid(tau: jax.Array, ramp: float = 0.25) -> jax.Array:
  """Progress in [0, 1] at time fraction tau of a rest-to-rest trapezoid spending `ramp` on each ramp."""
  peak = 1.0 / (1.0 - ramp)  # cruise rate that covers the unit distance
  accel = peak / ramp
  rising = 0.5 * accel * tau**2
  cruise = 0.5 * peak * ramp + peak * (tau - ramp)
  falling = 1.0 - 0.5 * accel * (1.0 - tau) ** 2
  return jnp.where(tau < ramp, rising, jnp.where(tau < 1.0 - ramp, cruise, falling))


def initial_guess(path: jax.Array, problem: PlanningProblem, config: TrajOptConfig,
                  reverse: jax.Array | bool = False) -> tuple[Params, Candidate]:
  """Seeds a candidate from an (M, 10) geometric path from start to goal.

  The base follows the path's xy; yaw is the path's heading channel, unwrapped along the path (the
  caller sets it: tangents for a planar path, the network's headings for a sampled one); joints follow
  the path's joint channels. Time comes from a trapezoidal profile over the largest of the base
  distance, the yaw change and the joint travel. `reverse` drives the path backwards (negative arc rate).
  """
  robot = config.robot
  yaw = jnp.unwrap(path[:, 2])
  # Put the start of the unwrapped yaw at the start's true heading, keeping its turns.
  yaw = yaw - yaw[0] + problem.start[2]
  arc = traj_lib.path_arc_length(path[:, :2])
  length = arc[-1]
  turn = jnp.sum(jnp.abs(jnp.diff(yaw)))
  joint_travel = jnp.sum(jnp.abs(jnp.diff(path[:, 3:], axis=0)), axis=0)
  duration = config.time_factor * jnp.maximum(jnp.max(jnp.stack([
      trapezoid_time(length, robot.max_speed, robot.max_accel),
      trapezoid_time(turn, robot.max_yaw_rate, robot.max_yaw_accel),
      jnp.max(trapezoid_time(joint_travel, robot.max_joint_speed, robot.max_joint_accel)),
  ])), 1.0)
  # Progress along the path by combined normalised arc length, yaw and joint motion, so a path
  # that turns or moves the arm in place still advances in time.
  step = (jnp.linalg.norm(jnp.diff(path[:, :2], axis=0), axis=-1) / robot.max_speed
          + jnp.abs(jnp.diff(yaw)) / robot.max_yaw_rate
          + jnp.max(jnp.abs(jnp.diff(path[:, 3:], axis=0)), axis=-1) / robot.max_joint_speed)
  progress = jnp.concatenate([jnp.zeros(1), jnp.cumsum(step)])
  progress = progress / jnp.maximum(progress[-1], 1e-9)
  # Interior control points sit near uniform times (the Greville points of a uniform cubic spline).
  num_interior = config.num_control - 6
  times = (jnp.arange(num_interior) + 2.0) / (config.num_control - 1.0)
  along = normalised_trapezoid(times)
  sign = jnp.where(reverse, -1.0, 1.0)
  channels = jnp.concatenate([sign * arc[:, None], yaw[:, None], path[:, 3:]], axis=1)
  interior = jax.vmap(lambda column: jnp.interp(along, progress, column), in_axes=1, out_axes=1)(channels)
  # The goal heading on the branch nearest to where the path's yaw ends.
  goal_yaw = yaw[-1] + jnp.remainder(problem.goal[2] - yaw[-1] + jnp.pi, 2 * jnp.pi) - jnp.pi
  params = Params(interior, sign * length, jnp.log(duration))
  return params, Candidate(goal_yaw, jnp.asarray(True))


class Result(NamedTuple):
  """Outcome of optimising the candidates of one problem."""

  params: Params  # (C, ...) final variables of every candidate
  assessment: Assessment  # (C,) acceptance test of every candidate
  # index of the shortest feasible candidate; if none is feasible, the least bad active one by limits, goal error,
  # self-overlap and, where they were measured (see `assess_all`), clearances
  best: jax.Array
  success: jax.Array  # bool: some candidate passed
  iterations: jax.Array  # solver iterations run (each check block also re-evaluates its starting point once)


class _Search(NamedTuple):
  """L-BFGS state of one candidate over its flattened variables (D); memory slot 0 is the newest pair."""

  x: jax.Array  # (D,) accepted point
  value: jax.Array  # cost at x
  grad: jax.Array  # (D,)
  direction: jax.Array  # (D,)
  step: jax.Array  # trial step along the direction
  s: jax.Array  # (m, D) accepted steps
  y: jax.Array  # (m, D) their gradient changes
  rho: jax.Array  # (m,) 1 / (s . y); 0 marks an empty slot


class _Progress(NamedTuple):
  """The optimiser's loop state: every field but `iteration` has a leading candidate axis."""

  search: _Search
  multiplier: jax.Array  # (C, 2) of the final-xy equality
  penalty: jax.Array  # (C,)
  iteration: jax.Array
  assessment: Assessment  # of the latest check
  converged: jax.Array  # (C,) bool: the cost fell by less than `converged_fraction` over the latest block
  cost: jax.Array  # (C,) at the end of the latest block


def _lbfgs_direction(grad: jax.Array, s: jax.Array, y: jax.Array, rho: jax.Array) -> jax.Array:
  """-H grad of L-BFGS; with no memory, steepest descent capped to unit length. Slot 0 is the newest pair; an
  unused slot has rho 0. On a GPU each of the two-loop recursion's dependent dot products is a kernel of its own, so
  there the same arithmetic comes from one Gram matrix (an H200 iteration 15 % cheaper); on a CPU, which pays for
  arithmetic instead, that form gains nothing (0-5 % dearer), so the recursion stays there (session 50)."""
  form = _gram_direction if jax.default_backend() == "gpu" else _two_loop_direction
  return form(grad, s, y, rho)


def _two_loop_direction(grad: jax.Array, s: jax.Array, y: jax.Array, rho: jax.Array) -> jax.Array:
  """The two-loop recursion."""
  q, alphas = grad, []
  for k in range(s.shape[0]):
    alphas.append(rho[k] * geometry.dot(s[k], q))
    q = q - alphas[-1] * y[k]
  first = jnp.minimum(1.0, 1.0 / jnp.maximum(jnp.linalg.norm(grad), 1e-12))
  gamma = jnp.where(rho[0] > 0.0, 1.0 / (rho[0] * geometry.dot(y[0], y[0]) + 1e-30), first)
  r = gamma * q
  for k in reversed(range(s.shape[0])):
    r = r + (alphas[k] - rho[k] * geometry.dot(y[k], r)) * s[k]
  return -r


def _gram_direction(grad: jax.Array, s: jax.Array, y: jax.Array, rho: jax.Array) -> jax.Array:
  """The two-loop recursion's direction from every dot product it needs, taken at once (an H200, 10 candidates:
  6 kernels and 14-16 us an iteration against the recursion's 21 kernels and 31 us), then the recursion on those
  scalars."""
  m = s.shape[0]
  vectors, right = jnp.concatenate([s, y, grad[None]]), jnp.concatenate([y, grad[None]])  # (2m + 1, D), (m + 1, D)
  # In plain multiply-adds (no matrix unit, so no reduced-precision products): gram[i, j] = vectors_i . right_j.
  gram = jnp.sum(vectors[:, None, :] * right[None, :, :], axis=-1)
  sy, yy, sg, yg = gram[:m, :m], gram[m:2 * m, :m], gram[:m, m], gram[m:2 * m, m]
  # First loop: alpha_k = rho_k s_k . q_k with q_k = grad - sum_{j<k} alpha_j y_j.
  alphas = []
  for k in range(m):
    alphas.append(rho[k] * (sg[k] - sum(alphas[j] * sy[k, j] for j in range(k))))
  first = jnp.minimum(1.0, 1.0 / jnp.maximum(jnp.sqrt(gram[-1, -1]), 1e-12))
  gamma = jnp.where(rho[0] > 0.0, 1.0 / (rho[0] * yy[0, 0] + 1e-30), first)
  # Second loop, newest last: beta_k = rho_k y_k . r_k with r_k = gamma q + sum_{j>k} (alpha_j - beta_j) s_j and
  # q = grad - sum_j alpha_j y_j.
  betas = [None] * m
  for k in reversed(range(m)):
    yq = yg[k] - sum(alphas[j] * yy[k, j] for j in range(m))
    betas[k] = rho[k] * (gamma * yq + sum((alphas[j] - betas[j]) * sy[j, k] for j in range(k + 1, m)))
  alpha, beta = jnp.stack(alphas), jnp.stack(betas)
  weights = jnp.concatenate([alpha - beta, -gamma * alpha, gamma[None]])  # r = weights . vectors
  return -jnp.sum(weights[:, None] * vectors, axis=0)


def _search_step(search: _Search, value: jax.Array, grad: jax.Array, config: TrajOptConfig) -> _Search:
  """Takes the evaluated trial point x + step d (Armijo) or backtracks by safeguarded quadratic interpolation.

  Each iteration costs exactly one evaluation, so a batch of candidates never waits on another's line
  search. Pairs with too little curvature are not stored, which keeps the inverse Hessian positive definite.
  """
  slope = geometry.dot(search.grad, search.direction)
  trial = search.x + search.step * search.direction
  accept = jnp.isfinite(value) & (value <= search.value + config.armijo * search.step * slope)
  ds, dy = trial - search.x, grad - search.grad
  sy = geometry.dot(ds, dy)
  store = accept & (sy > 1e-8 * jnp.linalg.norm(ds) * jnp.linalg.norm(dy))
  push = lambda memory, new: jnp.where(store, jnp.concatenate([new[None], memory[:-1]]), memory)
  s, y = push(search.s, ds), push(search.y, dy)
  rho = push(search.rho, 1.0 / jnp.where(store, sy, 1.0))
  x = jnp.where(accept, trial, search.x)
  new_value = jnp.where(accept, value, search.value)
  new_grad = jnp.where(accept, grad, search.grad)
  excess = value - search.value - search.step * slope  # > 0 when Armijo fails on a finite value
  shrink = jnp.clip(-0.5 * slope * search.step / jnp.where(excess > 0.0, excess, 1.0), 0.1, 0.5)
  step = jnp.where(accept, 1.0, jnp.where(jnp.isfinite(value), shrink, 0.1) * search.step)
  # Stalled: forget the memory and restart from the (capped) steepest descent.
  stalled = step < 1e-6
  s, y, rho = (jnp.where(stalled, jnp.zeros_like(a), a) for a in (s, y, rho))
  direction = jnp.where(accept | stalled, _lbfgs_direction(new_grad, s, y, rho), search.direction)
  return _Search(x, new_value, new_grad, direction, jnp.where(stalled, 1.0, step), s, y, rho)


def optimize(problem: PlanningProblem, params: Params, candidates: Candidate,
             config: TrajOptConfig = TrajOptConfig()) -> Result:
  """Optimises C candidates of one problem together; stops once a feasible one has converged (see module).

  `params` and `candidates` carry a leading candidate axis. Jit with `config` static; vmap over problems.
  With `config.survivors`, the candidates screened out keep their variables and assessment of the screen.
  """
  num_candidates = candidates.goal_yaw.shape[0]
  _, unravel_unscaled = jax.flatten_util.ravel_pytree(jax.tree.map(lambda a: a[0], params))
  scale = variable_scale(params, config)
  unravel = lambda x: unravel_unscaled(x * scale)
  unravel_all = jax.vmap(unravel)

  def value_and_grad(x, multiplier, penalty, candidate):
    value, grad = jax.value_and_grad(objective)(unravel(x), multiplier, penalty, candidate, problem, config)
    # Each leaf materialised before they are flattened: on a GPU, XLA otherwise fuses the duration's and the arc
    # length's gradients (sums over every sample) into the flattening's concatenation, one thread block computing
    # them serially (24-32 us an iteration on an H200, session 49's dump).
    if jax.default_backend() == "gpu":
      grad = jax.lax.optimization_barrier(grad)
    return value, jax.flatten_util.ravel_pytree(grad)[0] * scale

  value_and_grad_all = jax.vmap(value_and_grad)
  step_all = jax.vmap(_search_step, (0, 0, 0, None))

  def restart(search):
    """Marks the point for re-evaluation under new multipliers (the memory carries over): the next iteration
    evaluates x itself, accepts it whatever its cost and turns its gradient into a fresh direction. Written
    as an iteration so that the cost and its gradient are traced once, in the loop."""
    return search._replace(value=jnp.full_like(search.value, jnp.inf), step=jnp.zeros_like(search.step))

  def final_residual(x, candidate, intervals):
    """Final-xy error with x, y integrated over `intervals` Simpson intervals."""
    traj = build_trajectory(unravel(x), candidate, problem)
    return traj_lib.final_xy(traj, intervals) - problem.goal[:2]

  def project(x, candidate):
    """Minimum-norm Gauss-Newton steps x <- x - J^T (J J^T)^-1 r on the final-xy residual r(x)."""
    # On the acceptance test's samples, so the goal error it measures is the one driven to zero.
    residual = lambda v: final_residual(v, candidate, config.num_pieces * config.check_samples_per_piece)
    for _ in range(config.goal_projection_steps):
      r, jac = residual(x), jax.jacrev(residual)(x)
      x = x - geometry.matmul(jac.T, jnp.linalg.solve(geometry.matmul(jac, jac.T) + 1e-9 * jnp.eye(2), r))
    return x

  def run(state: _Progress, candidates: Candidate, limit, block_length: int,
          converged_fraction: float = config.converged_fraction, assess_always: bool = False) -> _Progress:
    """Blocks of `block_length` iterations, each ending in a check, until some feasible candidate has converged
    (its cost fell by less than `converged_fraction` over the block) or `limit` iterations have run. A check tests
    the candidates only where one converged, unless `assess_always` (the screen, whose assessment the candidates
    screened out keep)."""
    def body(state):
      search, multiplier, penalty = state.search, state.multiplier, state.penalty

      def block(i, carry):  # iteration 0 re-evaluates x (see `restart`): its cost is the block's starting cost
        search, start_cost = carry
        trial = search.x + search.step[:, None] * search.direction
        value, grad = value_and_grad_all(trial, multiplier, penalty, candidates)
        search = step_all(search, value, grad, config)
        return search, jnp.where(i == 0, search.value, start_cost)

      search, start_cost = jax.lax.fori_loop(0, block_length + 1, block, (search, search.value))
      cost = search.value
      converged = (start_cost - cost) <= converged_fraction * jnp.abs(cost)
      residual = jax.vmap(final_residual, (0, 0, None))(search.x, candidates,
                                                        config.num_pieces * config.samples_per_piece)
      far = jnp.linalg.norm(residual, axis=-1) > config.goal_tolerance
      multiplier = multiplier + penalty[:, None] * residual
      penalty = jnp.where(far, jnp.minimum(penalty * config.penalty_growth, config.penalty_max), penalty)
      projected = jax.vmap(project)(search.x, candidates)
      # Keep a projection only where it lands finite (a degenerate Jacobian leaves the point as it was).
      search = search._replace(x=jnp.where(jnp.all(jnp.isfinite(projected), -1, keepdims=True), projected, search.x))
      # Only a converged candidate's feasibility can stop the loop, and only a converged candidate's assessment is
      # read after it (`complete` measures the others at the end): a check where none converged skips the test.
      test = lambda: assess_all(unravel_all(search.x), candidates, problem, config, measure=converged)
      assessment = (test() if assess_always else
                    jax.lax.cond(jnp.any(converged), test, lambda: unassessed(converged.shape, search.x.dtype)))
      return _Progress(restart(search), multiplier, penalty, state.iteration + block_length, assessment,
                       converged, cost)

    return jax.lax.while_loop(lambda state: running(state, candidates, limit), body, state)

  def running(state, candidates, limit):
    """Whether `run` goes on: under the limit, no feasible candidate converged, some candidate active."""
    return ((state.iteration < limit) & ~jnp.any(state.assessment.feasible & state.converged)
            & jnp.any(candidates.active))

  def unassessed(shape, dtype):
    """The assessment of candidates not tested (nothing feasible)."""
    far = jnp.full(shape, jnp.inf, dtype)
    return Assessment(jnp.zeros(shape, bool), far, far, -far, -far, far, far)

  def start(search, multiplier, penalty):
    """A loop state at iteration 0. The loop reads an assessment only after a block; until then, a placeholder."""
    far = jnp.full(search.value.shape, jnp.inf, search.x.dtype)
    return _Progress(search, multiplier, penalty, jnp.asarray(0), unassessed(far.shape, far.dtype),
                     jnp.zeros(far.shape, bool), far)

  def polish(progress, candidates, assessment, best):
    """(x, assessment, iterations) of every candidate after candidate `best` alone has run on (see
    `TrajOptConfig.polish_iterations`) from where `progress` left it."""
    one = lambda tree: jax.tree.map(lambda a: a[best][None], tree)
    candidate, accepted = one(candidates), progress.search.x[best]

    # The point of every check is kept, since a polished point can fail the test a check after passing it (held-out
    # cuboid problem 0 passed at 100 iterations and failed at 200).
    def check(carry):
      state, points = carry
      state = run(state, candidate, state.iteration + config.check_every, config.check_every, config.polish_fraction)
      return state, points.at[state.iteration // config.check_every - 1].set(state.search.x[0])

    another = lambda carry: running(carry[0], candidate, config.polish_iterations)  # else no check would advance
    alone = start(restart(one(progress.search)), one(progress.multiplier), one(progress.penalty))
    points = jnp.zeros((-(-config.polish_iterations // config.check_every), accepted.size), accepted.dtype)
    state, points = jax.lax.while_loop(another, check, (alone, points))
    final = jax.tree.map(lambda a: a[0], complete(state, candidate))
    no_slower = lambda checked: checked.feasible & (checked.duration <= assessment.duration[best])

    measure = lambda point: jax.tree.map(lambda a: a[0], assess_all(unravel_all(point[None]), candidate, problem,
                                                                     config))
    x, done, better = latest_passing(points, state.iteration // config.check_every, state.search.x[0], final,
                                     measure, no_slower)  # if none passes, the accepted point stays
    x = progress.search.x.at[best].set(jnp.where(better, x, accepted))
    assessment = jax.tree.map(lambda a, b: a.at[best].set(jnp.where(better, b, a[best])), assessment, done)
    return x, assessment, state.iteration

  def complete(progress, candidates):
    """Every candidate's assessment at the loop's end: the loop's last one measured the converged candidates at
    these very points (see `body`), so only the others are measured now."""
    rest = assess_all(unravel_all(progress.search.x), candidates, problem, config, measure=~progress.converged)
    return jax.tree.map(lambda done, now: jnp.where(progress.converged, done, now), progress.assessment, rest)

  x = jax.vmap(lambda p: jax.flatten_util.ravel_pytree(p)[0])(params) / scale
  memory = jnp.zeros((num_candidates, config.lbfgs_memory, x.shape[1]), x.dtype)
  zeros = jnp.zeros_like(x)
  search = restart(_Search(x, jnp.zeros(num_candidates, x.dtype), zeros, zeros, jnp.zeros(num_candidates, x.dtype),
                           memory, memory, memory[..., 0]))
  state = start(search, jnp.zeros((num_candidates, 2)), jnp.full((num_candidates,), config.penalty_init))
  if 0 < config.survivors < num_candidates:
    screened = run(state, candidates, config.screen_iterations, config.screen_iterations,  # one block
                   assess_always=True)
    # By cost, feasible or not: a long feasible candidate may lose to a short one about to become feasible, and
    # remains the answer if no survivor passes.
    keep = jnp.argsort(screened.cost)[:config.survivors]
    ran = jnp.zeros(num_candidates, bool).at[keep].set(True)
    pick = lambda tree: jax.tree.map(lambda a: a[keep], tree)
    put = lambda whole, part: jax.tree.map(lambda a, b: a.at[keep].set(b), whole, part)
    part = pick(screened._replace(iteration=None))._replace(iteration=jnp.asarray(0))  # None: not picked
    kept = run(part, pick(candidates), config.max_iterations - config.screen_iterations, config.check_every)
    progress = screened._replace(search=put(screened.search, kept.search), multiplier=put(screened.multiplier,
                                 kept.multiplier), penalty=put(screened.penalty, kept.penalty))
    assessment = put(screened.assessment, complete(kept, pick(candidates)))
    iterations = screened.iteration + kept.iteration
    # The candidates that did not run on are measured only when none that did passes, to give the answer then.
    assessment = jax.lax.cond(
        jnp.any(assessment.feasible & ran), lambda: assessment,
        lambda: jax.tree.map(lambda a, b: jnp.where(ran, a, b), assessment, complete(screened, candidates)))
  else:
    progress = run(state, candidates, config.max_iterations, config.check_every)
    assessment, iterations = complete(progress, candidates), progress.iteration
  x, best = progress.search.x, _best(assessment, candidates.active)
  if config.polish_iterations:
    x, assessment, polished = jax.lax.cond(
        assessment.feasible[best], lambda: polish(progress, candidates, assessment, best),
        lambda: (x, assessment, jnp.asarray(0)))
    iterations, best = iterations + polished, _best(assessment, candidates.active)
  return Result(unravel_all(x), assessment, best, jnp.any(assessment.feasible), iterations)


def variable_scale(params: Params, config: TrajOptConfig) -> jax.Array:
  """(D,) the flattened variables' `config.variable_scale` (ones without one)."""
  rows, channels = params.interior.shape[-2:]
  if not config.variable_scale:
    return jnp.ones(rows * channels + 2, params.interior.dtype)
  if len(config.variable_scale) != channels + 2 or min(config.variable_scale) <= 0:
    raise ValueError(f"variable_scale: expected {channels + 2} positive factors (the {channels} channels, arc_end, "
                     f"log_duration), got {config.variable_scale}")
  per_channel, ends = jnp.asarray(config.variable_scale[:channels]), jnp.asarray(config.variable_scale[channels:])
  return jnp.concatenate([jnp.tile(per_channel, rows), ends]).astype(params.interior.dtype)


def latest_passing(points: jax.Array, count: jax.Array, last: jax.Array, checked: Any, measure: Callable,
                   passes: Callable) -> tuple[jax.Array, Any, jax.Array]:
  """(point, its assessment, whether it passes) of the latest of `count` checked points that passes.

  The last point, `last`, comes measured (`checked`); when it fails, points[count - 2], points[count - 3], ... are
  measured backwards, up to the first that passes: usually one or two, which bounds the work of a vmap over
  problems too (its loop runs until every problem's search has stopped). Without a passing one, the search ends
  at points[0], failing.
  """
  def back(carry):
    i, _, _ = carry
    return i - 1, points[i], measure(points[i])

  searching = lambda carry: (carry[0] >= 0) & ~passes(carry[2])
  _, x, done = jax.lax.while_loop(searching, back, (count - 2, last, checked))
  return x, done, passes(done)


def _best(assessment: Assessment, active: jax.Array) -> jax.Array:
  """The shortest feasible candidate; if none is feasible, the least bad active one (see `Result.best`)."""
  # fmax: clearances left unmeasured (NaN, see `assess_all`) add nothing
  badness = (jnp.maximum(assessment.worst_limit_ratio - 1.0, 0.0) + jnp.fmax(-assessment.min_base_clearance, 0.0)
             + jnp.fmax(-assessment.min_arm_clearance, 0.0) + jnp.maximum(assessment.max_self_overlap, 0.0)
             + assessment.goal_error)
  score = jnp.where(assessment.feasible, assessment.duration, 1e6 + jnp.nan_to_num(badness, nan=1e6))
  return jnp.argmin(jnp.where(active, score, jnp.inf))


def failed_checks(assessment: Assessment, config: TrajOptConfig) -> str:
  """The checks one candidate's host-side assessment fails (`passed_checks`), in words, for a failed plan's reason;
  clearances left unmeasured (NaN: another check failed first) are not reported."""
  a = jax.tree.map(float, assessment)
  values = {"duration": "no finite duration",
            "limits": f"a limit exceeded {a.worst_limit_ratio:.3f}-fold",
            "self-collision": f"arm spheres overlapping by {1e3 * a.max_self_overlap:.1f} mm",
            "goal": f"the goal missed by {a.goal_error:.3f} m",
            "base clearance": f"the base {-1e3 * a.min_base_clearance:.1f} mm too close to the scene",
            "arm clearance": f"the arm {-1e3 * a.min_arm_clearance:.1f} mm too close to the scene"}
  unmeasured = {"base clearance": math.isnan(a.min_base_clearance), "arm clearance": math.isnan(a.min_arm_clearance)}
  failed = [values[name] for name, ok in passed_checks(a, config).items() if not ok and not unmeasured.get(name)]
  return ", ".join(failed) or "no failed check"


def best_trajectory(result: Result, candidates: Candidate, problem: PlanningProblem) -> traj_lib.Trajectory:
  """The chosen candidate of a `Result` as a `Trajectory`."""
  pick = lambda x: x[result.best]
  return build_trajectory(jax.tree.map(pick, result.params), jax.tree.map(pick, candidates), problem)
