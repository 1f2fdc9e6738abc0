"""The OMPL fallback: a collision-free 10-D path that the optimiser turns into a feasible trajectory."""

import jax.numpy as jnp
import numpy as np
import pytest

from ptdm_jax import clearance, ompl_fallback, planner
from ptdm_jax import scene as scene_lib

pytestmark = pytest.mark.skipif(not ompl_fallback.AVAILABLE, reason="OMPL is not installed")
Q0 = [0.0] * 7


def _scene(boxes):
  return scene_lib.make_scene(boxes=scene_lib.room_walls() + boxes, capacity=(8, 1, 1))


def test_path_is_collision_free_and_optimised():
  scene = _scene([((0.0, 0.0, 0.6), (1.0, 2.0, 1.2), 0.0)])
  start, goal = np.array([-2.5, 0.0, 0.0] + Q0), np.array([2.5, 0.2, 0.0] + Q0)
  path = ompl_fallback.plan_path(scene, start, goal, time_limit=5.0)
  assert path is not None and path.shape == (64, 10)
  np.testing.assert_allclose(path[0], start, atol=1e-5)
  np.testing.assert_allclose(path[-1, :2], goal[:2], atol=1e-5)
  for state in path:
    assert min(float(v) for v in clearance.state_clearances(scene, jnp.asarray(state, jnp.float32))) >= 0.0
  p = planner.Planner("classical", fallback="ompl")
  problem = planner.prepare(scene, jnp.asarray(start, jnp.float32), jnp.asarray(goal, jnp.float32))
  solved, traj = p._ompl_plan(problem)
  assert solved and 6.0 < float(traj.duration) < 30.0


RING = [((2.5, 1.0, 0.8), (2.0, 0.1, 1.6), 0.0), ((2.5, -1.0, 0.8), (2.0, 0.1, 1.6), 0.0),
        ((1.5, 0.0, 0.8), (0.1, 2.0, 1.6), 0.0), ((3.5, 0.0, 0.8), (0.1, 2.0, 1.6), 0.0)]


def test_enclosed_goal_has_no_path():
  path = ompl_fallback.plan_path(_scene(RING), np.array([-2.5, 0.0, 0.0] + Q0), np.array([2.5, 0.0, 0.0] + Q0),
                                 time_limit=1.0)
  assert path is None


def test_failed_fallback_gives_both_reasons():
  p = planner.Planner("classical", fallback="ompl", fallback_time=1.0)
  (out,) = p.plan([_scene(RING)], [[-2.5, 0.0, 0.0] + Q0], [[2.5, 0.0, 0.0] + Q0])
  assert not out.success and out.info["expert"] == "classical"
  failure = out.info["failure"]
  assert failure.startswith("no base route") and failure.endswith("; the OMPL fallback: no path within 1 s")
