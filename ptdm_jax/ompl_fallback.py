"""Sampling-based fallback: OMPL's RRT-Connect in the full 10-D state space seeds the same optimiser.

Used when the classical frontend's routes and arm seeds all fail (a narrow passage that needs the arm
and base to move together, say). OMPL plans a holonomic geometric path, checked state by state on the
exact scene geometry; the optimiser then makes it nonholonomic and dynamically feasible. OMPL comes with
the package (pyproject.toml); on a platform without its wheel the fallback reports itself unavailable.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from ptdm_jax import clearance
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib
from ptdm_jax import trajectory as traj_lib

try:
  from ompl import base as ob
  from ompl import geometric as og
  from ompl import util as ou
  AVAILABLE = True
except ImportError:  # the fallback is optional
  AVAILABLE = False

# OMPL's samplers draw their seeds from one process-wide generator, which takes a seed only before its first
# use (and ignores 0): seeded once here, the samples repeat from run to run (where a time limit cuts a search
# can still differ).
SEED = 1
if AVAILABLE:
  ou.RNG.setSeed(SEED)

_free = jax.jit(lambda scene, state: jnp.min(jnp.stack(list(clearance.state_clearances(scene, state)))))


def plan_path(scene: scene_lib.Scene, start: np.ndarray, goal: np.ndarray, time_limit: float = 2.0,
              num_points: int = robot_lib.PATH_WAYPOINTS,
              robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> np.ndarray | None:
  """(num_points, 10) collision-free geometric path from start to goal, or None if none was found in time.

  The path is uniform in xy arc length; yaw in the returned path is OMPL's (callers replace it by the
  route's tangents for a nonholonomic seed).
  """
  if not AVAILABLE:
    raise RuntimeError("ompl: the OMPL Python package is not installed (pip install ompl)")
  ou.setLogLevel(ou.LOG_WARN)
  space = ob.RealVectorStateSpace(robot_lib.STATE_DIM)
  bounds = ob.RealVectorBounds(robot_lib.STATE_DIM)
  lo, hi = np.asarray(scene.bounds_min), np.asarray(scene.bounds_max)
  limits = np.asarray(robot.joint_limits)
  low = [lo[0] + robot.base_radius, lo[1] + robot.base_radius, -2 * np.pi] + list(-limits)
  high = [hi[0] - robot.base_radius, hi[1] - robot.base_radius, 2 * np.pi] + list(limits)
  for i in range(robot_lib.STATE_DIM):
    bounds.setLow(i, float(low[i]))
    bounds.setHigh(i, float(high[i]))
  space.setBounds(bounds)
  setup = og.SimpleSetup(space)

  def valid(state) -> bool:
    values = jnp.array([state[i] for i in range(robot_lib.STATE_DIM)], jnp.float32)
    return bool(_free(scene, values) >= 0.0)

  setup.setStateValidityChecker(valid)
  # Check motions every ~2 cm of the space's extent-scaled distance.
  setup.getSpaceInformation().setStateValidityCheckingResolution(0.002)
  start_state, goal_state = space.allocState(), space.allocState()
  goal = np.array(goal, np.float64)
  goal[2] = start[2] + np.remainder(goal[2] - start[2] + np.pi, 2 * np.pi) - np.pi  # nearest heading branch
  for i in range(robot_lib.STATE_DIM):
    start_state[i], goal_state[i] = float(start[i]), float(goal[i])
  setup.setStartAndGoalStates(start_state, goal_state)
  setup.setPlanner(og.RRTConnect(setup.getSpaceInformation()))
  if not setup.solve(time_limit) or not setup.haveExactSolutionPath():
    return None
  setup.simplifySolution()
  path = setup.getSolutionPath()
  path.interpolate(4 * num_points)
  states = np.array([[path.getState(k)[i] for i in range(robot_lib.STATE_DIM)] for k in range(path.getStateCount())])
  return np.asarray(traj_lib.resample_by_arc_length(jnp.asarray(states), num_points))
