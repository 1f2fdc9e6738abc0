"""The network's inputs for one task, shared by training and planning so they can never drift apart.

Everything is expressed in the task frame (`pointcloud.task_frame_transform`): origin at the start base,
+x towards the goal. The keypoints come from FK of the task-frame states, so their heading features
are the true headings relative to the start->goal direction.
"""

from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from ptdm_jax import pointcloud
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib


class TaskInputs(NamedTuple):
  points: jax.Array  # (N, 3) obstacle surface points, task frame (m)
  keypoints: jax.Array  # (18, 4) KSE rows of start then goal, task frame
  boundary: jax.Array  # (2, 11) start and goal, path form with joints over their limits


def task_state(state: jax.Array, start: jax.Array, goal: jax.Array) -> jax.Array:
  """A world state (10,) expressed in the task frame of (start, goal)."""
  rotation, translation = pointcloud.task_frame_transform(start, goal)
  xy = rotation[:2, :2] @ (state[:2] - translation[:2])
  alpha = jnp.arctan2(goal[1] - start[1], goal[0] - start[0])
  return jnp.concatenate([xy, (state[2] - alpha)[None], state[3:]])


def boundary_row(state_task: jax.Array, robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> jax.Array:
  """(11,) path form `[x, y, cos, sin, q / limit]` of a task-frame state."""
  path_form = robot_lib.to_path_form(state_task)
  return path_form.at[4:].set(robot_lib.normalise_joints(path_form[4:], robot))


def task_inputs(scene: scene_lib.Scene, key: jax.Array, start: jax.Array, goal: jax.Array,
                num_points: int = pointcloud.NUM_POINTS) -> TaskInputs:
  """Point cloud (freshly sampled with `key`), keypoints and boundary rows of one task."""
  start_task, goal_task = task_state(start, start, goal), task_state(goal, start, goal)
  return TaskInputs(points=pointcloud.task_point_cloud(scene, key, start, goal, num_points),
                    keypoints=robot_lib.task_keypoints(start_task, goal_task),
                    boundary=jnp.stack([boundary_row(start_task), boundary_row(goal_task)]))
