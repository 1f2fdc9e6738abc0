"""Benchmark metrics against brute force: swept voxels, D.S. of path sets and their prefixes, P.R."""

import numpy as np
import pytest

from ptdm_jax import metrics
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib

SCENE = scene_lib.make_scene(boxes=scene_lib.room_walls())  # a 10 x 10 x 1.6 m room
TUCKED = list(robot_lib.DDMOMA.tucked_joints)


def _path(x0, y0, yaw, bend):
  """(4, 10) states along a short line, the arm's first joint turning by `bend`."""
  states = np.array([[x0 + 0.3 * k, y0, yaw] + TUCKED for k in range(4)], np.float32)
  states[:, 3] += np.linspace(0.0, bend, 4)
  return states


def _brute_force_volume(path):
  """Every voxel centre of the room tested against every collision sphere of every state."""
  lo, hi = np.asarray(SCENE.bounds_min), np.asarray(SCENE.bounds_max)
  shape = np.ceil((hi - lo) / metrics.VOXEL).astype(int)
  axes = [lo[i] + (np.arange(shape[i]) + 0.5) * metrics.VOXEL for i in range(3)]
  grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, 3)
  radii = np.asarray(robot_lib.sphere_radii())
  inside = np.zeros(len(grid), bool)
  for state in path:
    for centre, radius in zip(np.asarray(robot_lib.sphere_centres(state)), radii):
      inside |= np.linalg.norm(grid - centre, axis=-1) <= radius
  return inside.reshape(shape)


def _expected_ds(volumes):
  union = np.any(volumes, axis=0).sum()
  return 1.0 - np.mean([v.sum() / union for v in volumes])


PATHS = np.stack([_path(-2.0, 0.0, 0.0, 0.0), _path(-1.8, 0.3, 0.4, 1.0), _path(2.0, -3.0, 1.2, -0.8)])


def test_swept_voxels_match_brute_force():
  volumes = [_brute_force_volume(p) for p in PATHS]
  shape = volumes[0].shape
  for path, expected in zip(PATHS, volumes):
    got = np.asarray(metrics.swept_voxels(path, SCENE.bounds_min, shape))
    # A voxel centre within float rounding of a sphere's surface may fall either way.
    assert np.sum(got != expected) <= 2 and expected.sum() > 20


def test_diversity_scores_of_prefixes():
  volumes = np.stack([_brute_force_volume(p) for p in PATHS])
  scores = metrics.diversity_scores(PATHS, SCENE, [1, 2, 3])
  assert scores[1] == 0.0  # one path: its own union
  for n in (2, 3):
    assert scores[n] == pytest.approx(_expected_ds(volumes[:n]), abs=1e-3)
  assert 0.0 < scores[2] < scores[3] < 1.0  # overlapping, then a disjoint third path
  assert metrics.diversity_score(PATHS[:2], SCENE) == scores[2]
  assert metrics.diversity_score(np.stack([PATHS[0]] * 3), SCENE) == 0.0
  with pytest.raises(ValueError, match="counts"):
    metrics.diversity_scores(PATHS, SCENE, [4])


def test_planning_ratio_counts_only_problems_both_solved():
  ours = np.array([10.0, np.nan, 6.0, 9.0])
  classical = np.array([8.0, 5.0, np.nan, 12.0])
  assert metrics.planning_ratio(ours, classical) == pytest.approx((10 / 8 + 9 / 12) / 2)
  assert metrics.planning_ratio(np.array([np.nan]), np.array([1.0])) is None
