"""Surface point clouds: on the obstacles, inside the room, area-weighted, in the task frame."""

import jax
import jax.numpy as jnp
import numpy as np

from ptdm_jax import pointcloud
from ptdm_jax import scene as scene_lib


def _scene():
  return scene_lib.make_scene(
      boxes=scene_lib.room_walls() + [((1.0, 0.0, 0.5), (0.5, 0.7, 1.0), 0.3)],
      spheres=[((0.0, -2.0, 1.0), 0.4)],
      cylinders=[((-2.0, -1.0, 0.8), (0.4, 0.0, 1.0), 0.25, 2.2)],
      capacity=(6, 2, 2))


def test_points_lie_on_obstacles_inside_the_room():
  scene = _scene()
  points = jax.jit(pointcloud.sample_surface_points)(scene, jax.random.key(0))
  assert points.shape == (pointcloud.NUM_POINTS, 3)
  assert np.all(points >= np.asarray(scene.bounds_min) - 1e-6)
  assert np.all(points <= np.asarray(scene.bounds_max) + 1e-6)
  assert np.all(points[:, 2] > 0)
  d = jax.vmap(scene_lib.scene_sdf, (None, 0))(scene, points)
  # On the surface of the union, or on a primitive's face hidden inside another (wall corners).
  assert np.all(d <= 1e-5)
  assert np.mean(np.abs(d) < 1e-5) > 0.95


def test_area_weighting():
  # One box and one sphere of known areas: the share of points on each follows the areas.
  scene = scene_lib.make_scene(boxes=[((0.0, 0.0, 1.0), (1.0, 1.0, 1.0), 0.0)], spheres=[((3.0, 0.0, 0.8), 0.5)])
  points = pointcloud.sample_surface_points(scene, jax.random.key(1), 8192)
  on_sphere = np.mean(np.abs(np.linalg.norm(points - np.array([3.0, 0.0, 0.8]), axis=1) - 0.5) < 1e-5)
  assert abs(on_sphere - np.pi / (6.0 + np.pi)) < 0.02


def test_task_frame_puts_the_goal_on_plus_x():
  start = jnp.array([1.0, 2.0, 0.3] + [0.0] * 7)
  goal = jnp.array([-2.0, -1.0, 2.0] + [0.0] * 7)
  world = jnp.array([[1.0, 2.0, 0.5], [-2.0, -1.0, 0.0]])
  task = pointcloud.to_task_frame(world, start, goal)
  np.testing.assert_allclose(task[0], [0.0, 0.0, 0.5], atol=1e-6)
  np.testing.assert_allclose(task[1], [np.hypot(3.0, 3.0), 0.0, 0.0], atol=1e-5)
  cloud = pointcloud.task_point_cloud(_scene(), jax.random.key(2), start, goal)
  assert cloud.shape == (pointcloud.NUM_POINTS, 3)
  # Distances between points are preserved by the frame change.
  world_points = pointcloud.sample_surface_points(_scene(), jax.random.key(2))
  np.testing.assert_allclose(jnp.linalg.norm(cloud[:50] - cloud[50:100], axis=1),
                             jnp.linalg.norm(world_points[:50] - world_points[50:100], axis=1), atol=1e-5)


def test_empty_scene_gives_fixed_shape():
  points = pointcloud.sample_surface_points(scene_lib.make_scene(), jax.random.key(0), 128)
  assert points.shape == (128, 3) and np.all(np.isfinite(points))


def test_padding_does_not_change_the_points():
  """The same scene at its own capacity and padded to a larger one (empty slots of every kind, as a batch or the
  benchmark pads it) gives the same points."""
  scene = _scene()
  padded = scene_lib.pad_scene(scene, (16, 8, 32))
  sample = jax.jit(pointcloud.sample_surface_points, static_argnums=2)
  np.testing.assert_array_equal(sample(scene, jax.random.key(3), 512), sample(padded, jax.random.key(3), 512))
