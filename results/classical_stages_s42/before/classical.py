"""The classical planner: distinct base paths over the 2-D field, arm seeds, one vmapped optimisation.

A JAX-native take on the TopAY frontend. Geodesic distance fields from the start and from the goal
(vectorised relaxation over the base grid) give the shortest base path and, through via-points chosen
far from the paths found so far, a few alternative routes. Each route gets a few arm seeds (joints
interpolated directly, or folded low through the tucked posture); every candidate is then optimised
in one vmapped call of `trajopt.optimize`, which keeps the shortest feasible trajectory.
"""

from __future__ import annotations

import dataclasses
from typing import NamedTuple

import jax
import jax.numpy as jnp

from ptdm_jax import geodesic
from ptdm_jax import robot as robot_lib
from ptdm_jax import sdf as sdf_lib
from ptdm_jax import trajectory as traj_lib
from ptdm_jax import trajopt

ARM_SEEDS = ("direct", "tucked")
_NEIGHBOURS = jnp.array([(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)])


@dataclasses.dataclass(frozen=True)
class ClassicalConfig:
  """Static settings of the classical planner (hashable)."""

  num_base_paths: int = 3
  arm_seeds: tuple[str, ...] = ARM_SEEDS
  detour_factor: float = 2.0  # alternative routes at most this times the shortest
  min_separation: float = 0.8  # m: a via-point this far from every earlier route makes a new one
  separation_cap: float = 2.0  # m: beyond this, prefer the shorter route
  path_points: int = robot_lib.PATH_WAYPOINTS
  descent_steps: int = 320  # grid cells walked down a geodesic field (covers 2x the longest room path)
  smoothing_passes: int = 4
  trajopt: trajopt.TrajOptConfig = trajopt.TrajOptConfig()


def _descend(distance: jax.Array, cell: jax.Array, num_steps: int) -> jax.Array:
  """(num_steps + 1, 2) cells walked from `cell` down the geodesic field to its source (then staying)."""
  shape = jnp.asarray(distance.shape)

  def step(current, _):
    neighbours = jnp.clip(current + _NEIGHBOURS, 0, shape - 1)
    values = distance[neighbours[:, 0], neighbours[:, 1]]
    best = jnp.argmin(values)
    nxt = jnp.where(values[best] < distance[current[0], current[1]], neighbours[best], current)
    return nxt, nxt

  _, cells = jax.lax.scan(step, cell, None, length=num_steps)
  return jnp.concatenate([cell[None], cells])


def _smooth(path: jax.Array, passes: int) -> jax.Array:
  """Laplacian smoothing of an (M, 2) polyline with fixed ends."""
  for _ in range(passes):
    inner = 0.25 * path[:-2] + 0.5 * path[1:-1] + 0.25 * path[2:]
    path = jnp.concatenate([path[:1], inner, path[-1:]])
  return path


class BasePaths(NamedTuple):
  paths: jax.Array  # (P, M, 2) base xy from start to goal
  valid: jax.Array  # (P,) bool: a distinct route was found


def base_paths(base_grid: sdf_lib.SdfGrid, start_xy: jax.Array, goal_xy: jax.Array, config: ClassicalConfig,
               robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> BasePaths:
  """Up to `num_base_paths` distinct collision-free base routes over a planar field (`plan` passes
  `sdf.passage_grid`)."""
  free = base_grid.values >= robot.base_radius
  start_cell = geodesic.cell_of(base_grid, start_xy)
  goal_cell = geodesic.cell_of(base_grid, goal_xy)
  # The boundary states are collision-free by contract; their cells may still round onto a blocked one.
  free = free.at[start_cell[0], start_cell[1]].set(True).at[goal_cell[0], goal_cell[1]].set(True)
  res = base_grid.resolution
  from_start = geodesic.geodesic_distance(free, start_cell, res)
  from_goal = geodesic.geodesic_distance(free, goal_cell, res)
  shortest = from_start[goal_cell[0], goal_cell[1]]
  total = from_start + from_goal
  admissible = jnp.isfinite(total) & (total <= config.detour_factor * shortest)
  centres = sdf_lib.cell_centres(base_grid.origin - 0.5 * res, base_grid.values.shape, res)

  def route_through(via_cell):
    to_start = _descend(from_start, via_cell, config.descent_steps)[::-1]
    to_goal = _descend(from_goal, via_cell, config.descent_steps)
    cells = jnp.concatenate([to_start, to_goal[1:]])
    xy = centres[cells[:, 0], cells[:, 1]]
    xy = jnp.concatenate([start_xy[None], xy, goal_xy[None]])
    return _smooth(traj_lib.resample_by_arc_length(xy, config.path_points), config.smoothing_passes)

  routes = [route_through(goal_cell)]
  valid = [jnp.isfinite(shortest)]
  for _ in range(config.num_base_paths - 1):
    earlier = jnp.concatenate(routes)
    gap = jnp.min(jnp.linalg.norm(centres[:, :, None, :] - earlier[None, None], axis=-1), axis=-1)
    score = jnp.where(admissible, jnp.minimum(gap, config.separation_cap) - 0.1 * total / shortest, -jnp.inf)
    flat = jnp.argmax(score)
    via = jnp.array([flat // score.shape[1], flat % score.shape[1]])
    routes.append(route_through(via))
    valid.append(jnp.isfinite(shortest) & (gap.reshape(-1)[flat] >= config.min_separation))
  return BasePaths(jnp.stack(routes), jnp.stack(valid))


def headings(xy: jax.Array, start_yaw: jax.Array, goal_yaw: jax.Array) -> tuple[jax.Array, jax.Array]:
  """Yaw along a route (tangents, unwrapped) and whether to drive it in reverse.

  Reverse when that needs less turning at the two ends than driving forwards.
  """
  delta = jnp.diff(xy, axis=0)
  tangent = jnp.arctan2(delta[:, 1], delta[:, 0])
  tangent = jnp.unwrap(jnp.concatenate([tangent, tangent[-1:]]))
  wrap = lambda a: jnp.remainder(a + jnp.pi, 2 * jnp.pi) - jnp.pi
  turning = lambda offset: (jnp.abs(wrap(tangent[0] + offset - start_yaw))
                            + jnp.abs(wrap(goal_yaw - tangent[-1] - offset)))
  reverse = turning(jnp.pi) < turning(0.0)
  yaw = tangent + jnp.where(reverse, jnp.pi, 0.0)
  # Begin exactly at the start heading (on the branch nearest the first tangent) and end at the goal's.
  yaw = yaw.at[0].set(yaw[0] + wrap(start_yaw - yaw[0]))
  yaw = yaw.at[-1].set(yaw[-1] + wrap(goal_yaw - yaw[-1]))
  return jnp.unwrap(yaw), reverse


def arm_profile(seed: str, start_q: jax.Array, goal_q: jax.Array, num: int, robot: robot_lib.RobotSpec) -> jax.Array:
  """(num, 7) joint path of an arm seed along the route's progress."""
  s = jnp.linspace(0.0, 1.0, num)[:, None]
  if seed == "direct":
    return start_q + s * (goal_q - start_q)
  if seed == "tucked":
    tucked = jnp.asarray(robot.tucked_joints, start_q.dtype)
    fold = jnp.clip(s / 0.25, 0.0, 1.0)
    unfold = jnp.clip((s - 0.75) / 0.25, 0.0, 1.0)
    return jnp.where(s < 0.5, start_q + fold * (tucked - start_q), tucked + unfold * (goal_q - tucked))
  raise ValueError(f"arm seed {seed!r}: valid ones are {ARM_SEEDS}")


class ClassicalPlan(NamedTuple):
  result: trajopt.Result
  candidates: trajopt.Candidate
  seeds: jax.Array  # (C, M, 10) the geometric seeds optimised
  routes: BasePaths


def route_candidates(problem: trajopt.PlanningProblem, config: ClassicalConfig = ClassicalConfig()):
  """The optimiser's variables and candidates for every route with every arm seed (a route not found is an inactive
  candidate), with the seeds and routes they come from: what `plan` optimises, and what a learned method may add to
  its own candidates (`planner.LearnedMethod(route_seeds=True)`)."""
  robot = config.trajopt.robot
  routes = base_paths(sdf_lib.passage_grid(problem.base_grid, problem.scene, robot), problem.start[:2],
                      problem.goal[:2], config, robot)
  seeds, reverses, active = [], [], []
  for p in range(config.num_base_paths):
    yaw, reverse = headings(routes.paths[p], problem.start[2], problem.goal[2])
    for seed in config.arm_seeds:
      q = arm_profile(seed, problem.start[3:], problem.goal[3:], config.path_points, robot)
      seeds.append(jnp.concatenate([routes.paths[p], yaw[:, None], q], axis=1))
      reverses.append(reverse)
      active.append(routes.valid[p])
  seeds = jnp.stack(seeds)
  params, candidates = jax.vmap(trajopt.initial_guess, (0, None, None, 0))(
      seeds, problem, config.trajopt, jnp.stack(reverses))
  return params, candidates.replace(active=jnp.stack(active)), seeds, routes


def plan(problem: trajopt.PlanningProblem, config: ClassicalConfig = ClassicalConfig()) -> ClassicalPlan:
  """Plans one problem: routes, arm seeds, one vmapped optimisation. Jit with `config` static; vmap over problems."""
  params, candidates, seeds, routes = route_candidates(problem, config)
  result = trajopt.optimize(problem, params, candidates, config.trajopt)
  return ClassicalPlan(result, candidates, seeds, routes)
