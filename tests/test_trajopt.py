"""Trajectory optimiser and classical planner on problems with known answers.

Every scene here has the same capacity, so one compiled planner serves all of them.
"""

import dataclasses
import functools

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from jax.test_util import check_grads

from ptdm_jax import classical, geodesic, planner, robot, trajectory, trajopt
from ptdm_jax import scene as scene_lib

CAPACITY = (8, 1, 1)
CONFIG = classical.ClassicalConfig()
Q0 = [0.0] * 7
# rest-to-rest time of the 5 m straight drive used below, at the robot's speed and acceleration limits
STRAIGHT_OPTIMUM = float(trajopt.trapezoid_time(5.0, robot.DDMOMA.max_speed, robot.DDMOMA.max_accel))


def _problem(boxes, start, goal):
  scene = scene_lib.make_scene(boxes=scene_lib.room_walls() + boxes, capacity=CAPACITY)
  return scene, planner.prepare(scene, jnp.asarray(start, jnp.float32), jnp.asarray(goal, jnp.float32))


@functools.cache
def _planner():
  return jax.jit(classical.plan, static_argnums=1)


def _solve(problem):
  out = _planner()(problem, CONFIG)
  traj = trajopt.best_trajectory(out.result, out.candidates, problem)
  return out, traj


def _check_independently(scene, traj, robot_spec=robot.DDMOMA):
  """Limits by finite differences of 0.01 s samples, collisions by the exact scene SDF."""
  states = trajectory.states_every(traj, 0.01)
  dt = 0.01
  vel = np.diff(states, axis=0) / dt
  heading = np.stack([np.cos(states[:-1, 2]), np.sin(states[:-1, 2])], axis=1)
  forward = np.sum(vel[:, :2] * heading, axis=1)
  sideways = vel[:, 0] * -heading[:, 1] + vel[:, 1] * heading[:, 0]
  assert np.max(np.abs(sideways)) < 0.02, "the base slid sideways"
  assert np.max(np.abs(forward)) <= robot_spec.max_speed * 1.02
  assert np.max(np.abs(vel[:, 2])) <= robot_spec.max_yaw_rate * 1.02
  assert np.max(np.abs(vel[:, 3:])) <= robot_spec.max_joint_speed * 1.02
  assert np.all(np.abs(states[:, 3:]) <= np.asarray(robot_spec.joint_limits) + 1e-3)
  centres = jax.vmap(robot.sphere_centres)(jnp.asarray(states, jnp.float32))
  d_arm = jax.vmap(jax.vmap(scene_lib.scene_sdf, (None, 0)), (None, 0))(scene, centres)
  assert np.min(np.asarray(d_arm) - np.asarray(robot_spec.sphere_radius)) > 0.0, "an arm sphere hit an obstacle"
  d_base = jax.vmap(scene_lib.base_sdf, (None, 0, None))(scene, jnp.asarray(states[:, :2], jnp.float32),
                                                         robot_spec.base_height)
  assert np.min(d_base) > robot_spec.base_radius, "the base hit an obstacle"
  return states


def _seed(lateral, problem, config):
  """Optimiser variables of a 32-waypoint seed from (-2.5, 0) to (2.5, 0) with y = lateral(x), arm at rest."""
  x = np.linspace(-2.5, 2.5, 32)
  path = np.zeros((32, 10), np.float32)
  path[:, 0], path[:, 1] = x, lateral(x)
  yaw, reverse = classical.headings(jnp.asarray(path[:, :2]), 0.0, 0.0)
  return trajopt.initial_guess(jnp.asarray(path).at[:, 2].set(yaw), problem, config, reverse)


def test_trapezoid_time_of_a_5m_drive():
  # 1 m/s cruise after a 1.25 s ramp each way: 5 m / 1 m/s + 1 m/s / 0.8 m/s^2
  assert abs(float(trajopt.trapezoid_time(5.0, 1.0, 0.8)) - 6.25) < 1e-6


def test_straight_drive_is_near_time_optimal():
  scene, problem = _problem([], [-2.5, 0.0, 0.0] + Q0, [2.5, 0.0, 0.0] + Q0)
  out, traj = _solve(problem)
  assert bool(out.result.success)
  best = int(out.result.best)
  assert float(out.result.assessment.worst_limit_ratio[best]) <= 1.01
  duration = float(traj.duration)
  assert STRAIGHT_OPTIMUM <= duration * 1.01 and duration <= 1.10 * STRAIGHT_OPTIMUM, duration
  states = _check_independently(scene, traj)
  np.testing.assert_allclose(states[-1, :2], [2.5, 0.0], atol=0.011)


def test_box_in_the_way_is_avoided():
  scene, problem = _problem([((0.0, 0.0, 0.6), (1.0, 2.0, 1.2), 0.0)], [-2.5, 0.0, 0.0] + Q0, [2.5, 0.2, 0.0] + Q0)
  out, traj = _solve(problem)
  assert bool(out.result.success)
  states = _check_independently(scene, traj)
  assert np.max(np.abs(states[:, 1])) > 1.0  # it went around


def test_screening_keeps_the_straight_seed_and_reaches_the_optimum():
  # Straight drive: a straight seed and three detours through y = +-1.5 m and y = 2.5 m; the straight seed costs
  # least at the screen and is kept alone, and must still reach the trapezoidal optimum. The detours keep their
  # screened state.
  scene, problem = _problem([], [-2.5, 0.0, 0.0] + Q0, [2.5, 0.0, 0.0] + Q0)
  config = dataclasses.replace(CONFIG.trajopt, survivors=1)
  seeds = [_seed(lambda x, bulge=bulge: bulge * (1.0 - (x / 2.5) ** 2), problem, config)
           for bulge in (0.0, 1.5, -1.5, 2.5)]
  params, candidates = jax.tree.map(lambda *a: jnp.stack(a), *seeds)
  optimize = jax.jit(trajopt.optimize, static_argnums=3)
  result = optimize(problem, params, candidates, config)
  assert bool(result.success) and int(result.best) == 0
  assert float(result.assessment.duration[0]) <= 1.10 * STRAIGHT_OPTIMUM
  assert result.params.interior.shape[0] == 4 and np.all(np.isfinite(np.asarray(result.params.interior)))
  # the detours stopped after the screen, longer than the straight drive
  assert np.all(np.asarray(result.assessment.duration[1:]) > float(result.assessment.duration[0]))

  # The straight seed marked inactive (never accepted, like a padding candidate) survives the screen and cannot
  # pass: the others are measured where the screen left them, for an answer; every candidate run on together (a
  # planner's second stage) straightens a detour to the optimum.
  inactive = dataclasses.replace(candidates, active=jnp.array([False, True, True, True]))
  screened_only = optimize(problem, params, inactive, config)
  assert not bool(screened_only.assessment.feasible[0])
  assert np.all(np.isfinite(np.asarray(screened_only.assessment.duration)))
  together = optimize(problem, params, inactive, dataclasses.replace(config, survivors=0))
  assert bool(together.success) and int(together.best) in (1, 2), together.best
  assert float(together.assessment.duration[together.best]) <= 1.10 * STRAIGHT_OPTIMUM


def test_polishing_shortens_the_accepted_plan():
  # Straight drive from a wavy seed, accepted early (cost falling < 5 % per check, as the learned planner does): the
  # polish runs the accepted plan on towards the trapezoidal optimum, never making it slower or infeasible.
  scene, problem = _problem([], [-2.5, 0.0, 0.0] + Q0, [2.5, 0.0, 0.0] + Q0)
  early = trajopt.TrajOptConfig(converged_fraction=0.05)
  wavy = _seed(lambda x: 0.6 * np.sin(np.pi * (x + 2.5) / 2.5), problem, early)
  params, candidate = jax.tree.map(lambda a: a[None], wavy)
  optimize = jax.jit(trajopt.optimize, static_argnums=3)
  accepted = optimize(problem, params, candidate, early)
  polished = optimize(problem, params, candidate, dataclasses.replace(early, polish_iterations=200))
  assert bool(accepted.success) and bool(polished.success)
  before, after = float(accepted.assessment.duration[0]), float(polished.assessment.duration[0])
  assert int(polished.iterations) > int(accepted.iterations)
  assert after < before and after <= 1.10 * STRAIGHT_OPTIMUM, (before, after)  # seen: 7.30 -> 6.79 s
  _check_independently(scene, trajopt.best_trajectory(polished, candidate, problem))


def test_variable_scaling_changes_the_steps_not_the_optimum():
  # The wavy straight drive with the variables unscaled and scaled per channel (the default): both reach the
  # trapezoidal optimum; a scaling of the wrong length is refused.
  scene, problem = _problem([], [-2.5, 0.0, 0.0] + Q0, [2.5, 0.0, 0.0] + Q0)
  optimize = jax.jit(trajopt.optimize, static_argnums=3)
  durations, variables = [], []
  for scale in ((), CONFIG.trajopt.variable_scale):
    config = dataclasses.replace(CONFIG.trajopt, variable_scale=scale)
    wavy = _seed(lambda x: 0.6 * np.sin(np.pi * (x + 2.5) / 2.5), problem, config)
    params, candidate = jax.tree.map(lambda a: a[None], wavy)
    result = optimize(problem, params, candidate, config)
    assert bool(result.success)
    durations.append(float(result.assessment.duration[0]))
    variables.append(np.asarray(result.params.interior))
    _check_independently(scene, trajopt.best_trajectory(result, candidate, problem))
  assert max(durations) <= 1.10 * STRAIGHT_OPTIMUM, durations
  assert not np.allclose(*variables, atol=1e-4)  # other steps, another point near the same optimum
  with pytest.raises(ValueError, match="variable_scale: expected 11 positive factors"):
    optimize(problem, params, candidate, dataclasses.replace(CONFIG.trajopt, variable_scale=(1.0, 2.0)))


@pytest.mark.parametrize("pattern, count, expected", [
    ("FTTFF", 5, 2),   # the last two fail: the latest that passes before them
    ("TFFFT", 5, 4),   # the last passes: kept, nothing measured
    ("TFFTT", 3, 0),   # slots past `count` are stale buffer rows, never read
    ("FFF", 3, None),  # none passes
    ("F", 1, None)])   # one check, failing: nothing earlier to fall back to
def test_the_polish_falls_back_to_its_latest_passing_point(pattern, count, expected):
  passing = jnp.array([c == "T" for c in pattern])
  points = jnp.arange(len(pattern), dtype=jnp.float32)[:, None]  # point i is [i]
  measure = lambda point: passing[point[0].astype(jnp.int32)]
  x, checked, ok = trajopt.latest_passing(points, jnp.asarray(count), points[count - 1], passing[count - 1],
                                          measure, lambda passed: passed)
  assert bool(ok) == (expected is not None) and bool(checked) == bool(ok)
  if expected is not None:
    assert float(x[0]) == expected


def test_the_route_descent_is_the_step_by_step_walk():
  """The routes' all-steps-at-once descent against a walk of one neighbour at a time (NumPy). A geodesic field with
  a wall, a gap, an unreachable pocket and blocked cells, walked for 320 steps (the planner's) and cut short at 9;
  and a made-up field with tied neighbours, a finite plateau and an infinite cell."""
  free = np.ones((23, 17), bool)
  free[11, :14] = False  # a wall with a gap at j >= 14
  free[2:6, 2] = free[2:6, 6] = free[2, 2:7] = free[5, 2:7] = False  # a closed pocket around (3..4, 3..5)
  field = np.asarray(geodesic.geodesic_distance(free, np.array([20, 3]), 0.1))
  made_up = np.array([[3.0, 2.0, 2.0, 3.0, 4.0],
                      [2.0, 1.0, 1.0, 5.0, 5.0],  # ties: two equal lowest neighbours
                      [3.0, 1.0, 0.5, 5.0, np.inf],
                      [4.0, 4.0, 4.0, 5.0, 5.0]], np.float32)  # a plateau of 5s at a local minimum of 4s

  def walk(distance, cell, steps):
    cells, neighbours = [np.array(cell)], np.asarray(classical._NEIGHBOURS)
    for _ in range(steps):
      c = cells[-1]
      around = np.clip(c + neighbours, 0, np.array(distance.shape) - 1)
      values = distance[around[:, 0], around[:, 1]]
      best = int(np.argmin(values))
      cells.append(around[best] if values[best] < distance[c[0], c[1]] else c)
    return np.stack(cells)

  cases = [(field, 320, [(0, 0), (3, 4), (11, 5), (20, 3), (22, 16), (0, 16), (7, 9)]), (field, 9, [(0, 0), (0, 16)]),
           (made_up, 6, [(0, 0), (0, 1), (0, 2), (0, 3), (0, 4), (3, 4), (2, 4), (3, 0)])]
  for distance, steps, cells in cases:
    jumps = classical._descent_jumps(jnp.asarray(distance), steps)
    for cell in cells:
      np.testing.assert_array_equal(classical._descend(jumps, jnp.asarray(cell), steps, distance.shape[1]),
                                    walk(distance, cell, steps))
  assert np.all(walk(field, (0, 0), 320)[-1] == (20, 3)) and not np.all(walk(field, (0, 0), 9)[-1] == (20, 3))
  with pytest.raises(AssertionError, match="fewer than"):
    classical._descend(classical._descent_jumps(jnp.asarray(field), 9), jnp.asarray((0, 0)), 16, field.shape[1])


def test_doorway_is_used():
  # A tall wall across the room at x = 0 with a 1.2 m doorway centred at y = 2.
  wall = [((0.0, -1.7, 0.8), (0.2, 6.6, 1.6), 0.0), ((0.0, 4.3, 0.8), (0.2, 1.4, 1.6), 0.0)]
  scene, problem = _problem(wall, [-2.5, -1.0, 0.0] + Q0, [2.5, -1.0, 0.0] + Q0)
  out, traj = _solve(problem)
  assert bool(out.result.success)
  states = _check_independently(scene, traj)
  crossing = states[np.argmin(np.abs(states[:, 0]))]
  assert 1.4 < crossing[1] < 2.6


def test_arm_height_bar_forces_the_arm_down():
  # A bar across the whole room from z = 0.6 up: the base fits under it, the raised arm does not.
  bar = [((0.0, 0.0, 1.1), (0.4, 9.9, 1.0), 0.0)]
  scene, problem = _problem(bar, [-2.0, 0.0, 0.0] + Q0, [2.0, 0.0, 0.0] + Q0)
  out, traj = _solve(problem)
  assert bool(out.result.success)
  states = _check_independently(scene, traj)
  under = states[np.abs(states[:, 0]) < 0.2]
  tops = (jax.vmap(robot.sphere_centres)(jnp.asarray(under, jnp.float32))[..., 2]
          + np.asarray(robot.DDMOMA.sphere_radius))
  assert np.max(tops) < 0.6


def test_enclosed_goal_is_a_failure():
  ring = [((2.5, 1.0, 0.5), (2.0, 0.1, 1.0), 0.0), ((2.5, -1.0, 0.5), (2.0, 0.1, 1.0), 0.0),
          ((1.5, 0.0, 0.5), (0.1, 2.0, 1.0), 0.0), ((3.5, 0.0, 0.5), (0.1, 2.0, 1.0), 0.0)]
  _, problem = _problem(ring, [-2.5, 0.0, 0.0] + Q0, [2.5, 0.0, 0.0] + Q0)
  out, _ = _solve(problem)
  assert not bool(out.result.success)
  assert not bool(jnp.any(out.routes.valid))


def test_bar_below_the_arm_column_is_a_failure():
  # A bar across the room from z = 0.35 up: the base (0.155 m tall) fits under it, the arm's fixed column (up to
  # 0.49 m whatever the joints) does not, so no route is offered (the plan command's test reads the reason).
  bar = [((0.0, 0.0, 0.85), (0.4, 9.9, 1.0), 0.0)]
  _, problem = _problem(bar, [-2.0, 0.0, 0.0] + Q0, [2.0, 0.0, 0.0] + Q0)
  out, _ = _solve(problem)
  assert not bool(out.result.success) and not bool(jnp.any(out.routes.valid))


def test_every_product_of_the_classical_planner_is_full_float32(product_precisions):
  # At JAX's default precision a GPU may round float32 products to TF32, which made plans 7-11 % longer on an H200
  # (results/tf32_s41); the network's products are the only ones left at the default.
  _, problem = _problem([], [-2.5, 0.0, 0.0] + Q0, [2.5, 0.0, 0.0] + Q0)
  precisions = product_precisions(lambda p: classical.plan(p, CONFIG), problem)
  highest = (jax.lax.Precision.HIGHEST, jax.lax.Precision.HIGHEST)
  assert len(precisions) > 20 and all(p == highest for p in precisions)


def test_batch_equals_one_at_a_time():
  _, p1 = _problem([], [-2.5, 0.0, 0.0] + Q0, [2.5, 0.0, 0.0] + Q0)
  _, p2 = _problem([((0.0, 0.0, 0.6), (1.0, 2.0, 1.2), 0.0)], [-2.5, 0.0, 0.0] + Q0, [2.5, 0.2, 0.0] + Q0)
  batch = jax.tree.map(lambda a, b: jnp.stack([a, b]), p1, p2)
  batched = jax.jit(jax.vmap(classical.plan, (0, None)), static_argnums=1)(batch, CONFIG)
  for i, problem in enumerate((p1, p2)):
    single, _ = _solve(problem)
    assert bool(batched.result.success[i]) == bool(single.result.success)
    # Float rounding differs between batched and single kernels and L-BFGS amplifies it over
    # hundreds of steps, so the chosen trajectories agree to a fraction of a percent, not bitwise.
    batched_best = batched.result.assessment.duration[i, batched.result.best[i]]
    single_best = single.result.assessment.duration[single.result.best]
    np.testing.assert_allclose(batched_best, single_best, rtol=0.01)


def test_cost_gradients():
  _, problem = _problem([((0.0, 0.0, 0.6), (1.0, 2.0, 1.2), 0.0)], [-2.5, 0.0, 0.0] + Q0, [2.5, 0.2, 0.0] + Q0)
  path = jnp.linspace(problem.start, problem.goal, 64)
  params, candidate = trajopt.initial_guess(path, problem, trajopt.TrajOptConfig())
  f = lambda p: trajopt.objective(p, jnp.zeros(2), 1e3, candidate, problem, trajopt.TrajOptConfig())
  grad = jax.jit(jax.grad(f))(params)
  assert all(np.all(np.isfinite(g)) for g in jax.tree.leaves(grad))  # this seed drives through the box
  # Smooth region (away from the grid's kinks): the cost is differentiable in the duration. Compiled: run
  # op by op, check_grads's evaluations took ~45 s on CI's CPU.
  g = jax.jit(lambda log_t: f(params.replace(log_duration=log_t)))
  check_grads(g, (params.log_duration,), order=1, modes=["rev"], atol=0.05, rtol=0.05, eps=1e-3)


@pytest.mark.parametrize("form", ["two-loop", "gram"])
@pytest.mark.parametrize("pairs", [0, 1, 4, 10])
def test_lbfgs_direction_is_the_bfgs_inverse_hessian_times_the_gradient(pairs, form):
  """Against the BFGS update H <- (I - rho s y^T) H (I - rho y s^T) + rho s s^T from H0 = gamma I, oldest pair
  first, in float64; slot 0 is the newest pair and the unused slots are zero, as in the optimiser's memory. Both
  forms: the recursion (this CPU's) and its Gram-matrix form (a GPU's)."""
  rng = np.random.default_rng(pairs)
  dim, memory = 40, 10
  a = rng.normal(size=(dim, dim))
  hessian = a @ a.T / dim + np.eye(dim)  # curvature pairs of a convex quadratic: s . y > 0
  s = np.zeros((memory, dim)); y = np.zeros((memory, dim)); rho = np.zeros(memory)
  for k in range(pairs):
    s[k] = rng.normal(size=dim)
    y[k] = hessian @ s[k]
    rho[k] = 1.0 / (s[k] @ y[k])
  grad = rng.normal(size=dim)
  if pairs:
    h = np.eye(dim) * (s[0] @ y[0]) / (y[0] @ y[0])
    for k in reversed(range(pairs)):
      left = np.eye(dim) - rho[k] * np.outer(s[k], y[k])
      h = left @ h @ left.T + rho[k] * np.outer(s[k], s[k])
  else:  # no memory: steepest descent, at most unit length
    h = np.eye(dim) * min(1.0, 1.0 / np.linalg.norm(grad))
  direction_of = trajopt._two_loop_direction if form == "two-loop" else trajopt._gram_direction
  direction = direction_of(*(jnp.asarray(v, jnp.float32) for v in (grad, s, y, rho)))
  np.testing.assert_allclose(np.asarray(direction), -h @ grad, rtol=1e-4, atol=1e-4 * np.linalg.norm(h @ grad))


def test_failed_checks_name_each_failed_check_and_skip_unmeasured_clearances():
  config = trajopt.TrajOptConfig()
  passing = trajopt.Assessment(feasible=True, duration=5.0, worst_limit_ratio=1.005, min_base_clearance=0.02,
                               min_arm_clearance=0.01, max_self_overlap=0.0, goal_error=0.005)
  assert all(trajopt.passed_checks(passing, config).values())
  assert trajopt.failed_checks(passing, config) == "no failed check"
  failing = passing._replace(duration=np.inf, worst_limit_ratio=1.25, max_self_overlap=0.002, goal_error=0.05,
                             min_base_clearance=-0.004, min_arm_clearance=-0.0125)
  assert not any(trajopt.passed_checks(failing, config).values())
  assert trajopt.failed_checks(failing, config) == (
      "no finite duration, a limit exceeded 1.250-fold, arm spheres overlapping by 2.0 mm, the goal missed by 0.050 m, "
      "the base 4.0 mm too close to the scene, the arm 12.5 mm too close to the scene")
  unmeasured = failing._replace(duration=5.0, min_base_clearance=np.nan, min_arm_clearance=np.nan)
  assert trajopt.failed_checks(unmeasured, config) == (
      "a limit exceeded 1.250-fold, arm spheres overlapping by 2.0 mm, the goal missed by 0.050 m")
  assert trajopt.failed_checks(passing._replace(goal_error=np.nan), config) == "the goal missed by nan m"


def test_the_best_candidate_is_the_shortest_feasible_else_the_least_bad_active_one():
  nan = np.nan
  assessment = trajopt.Assessment(feasible=np.array([False, False, False]), duration=np.array([5.0, 5.0, 5.0]),
                                  worst_limit_ratio=np.array([1.0, 1.5, 1.2]), min_base_clearance=np.full(3, nan),
                                  min_arm_clearance=np.full(3, nan), max_self_overlap=np.zeros(3),
                                  goal_error=np.zeros(3))
  assert int(trajopt._best(assessment, np.array([True, True, True]))) == 0
  assert int(trajopt._best(assessment, np.array([False, True, True]))) == 2  # 0 is least bad, but inactive
  feasible = assessment._replace(feasible=np.array([True, True, False]), duration=np.array([6.0, 5.0, 4.0]))
  assert int(trajopt._best(feasible, np.array([True, True, True]))) == 1


@pytest.mark.parametrize("x", [-1.0, 0.0, 0.01, 0.02, 0.5])
def test_smooth_relu_is_c2_with_finite_gradients(x):
  w = 0.02
  f = lambda v: trajopt.smooth_relu(v, w)
  g, h = jax.grad(f)(x), jax.grad(jax.grad(f))(x)
  assert np.isfinite(g) and np.isfinite(h)
  eps = 1e-4
  for fn in (f, jax.grad(f)):
    assert abs(float(fn(x + eps)) - float(fn(x - eps))) < 1e-2  # continuous up to the second derivative


def test_acceptance_measures_the_scene_only_when_the_rest_passes():
  scene, problem = _problem([((0.0, 1.5, 0.5), (1.0, 0.5, 1.0), 0.0)], [-2.5, 0.0, 0.0] + Q0, [2.5, 0.0, 0.0] + Q0)
  out, _ = _solve(problem)
  config, best = CONFIG.trajopt, int(out.result.best)
  solved = trajopt.assess_all(out.result.params, out.candidates, problem, config)
  assert bool(solved.feasible[best])
  # The base clearance it reports, against the exact planar distance at the same dense samples.
  pick = lambda x: x[best]
  traj = trajopt.build_trajectory(jax.tree.map(pick, out.result.params), jax.tree.map(pick, out.candidates), problem)
  xy = trajectory.sample_uniform(traj, config.num_pieces * config.check_samples_per_piece).states[:, :2]
  exact = jax.vmap(scene_lib.base_sdf, (None, 0, None))(scene, xy, robot.DDMOMA.base_height)
  expected = float(jnp.min(exact)) - robot.DDMOMA.base_radius - config.exact_margin
  np.testing.assert_allclose(float(solved.min_base_clearance[best]), expected, atol=1e-5)
  # Asked for the chosen candidate only: its figures, and nothing measured (nor feasible) for the others.
  only = trajopt.assess_all(out.result.params, out.candidates, problem, config,
                            measure=jnp.arange(len(solved.feasible)) == best)
  np.testing.assert_allclose(float(only.min_base_clearance[best]), expected, atol=1e-5)
  others = np.arange(len(solved.feasible)) != best
  assert bool(only.feasible[best]) and not np.any(np.asarray(only.feasible)[others])
  assert np.all(np.isnan(np.asarray(only.min_arm_clearance)[others]))
  # Three times faster, every candidate breaks the speed limits: the scene is left unmeasured.
  rushed = out.result.params.replace(log_duration=out.result.params.log_duration - np.log(3.0))
  fast = trajopt.assess_all(rushed, out.candidates, problem, config)
  assert not bool(jnp.any(fast.feasible))
  assert float(jnp.min(fast.worst_limit_ratio)) > 1.5
  assert bool(jnp.all(jnp.isnan(fast.min_base_clearance))) and bool(jnp.all(jnp.isnan(fast.min_arm_clearance)))
