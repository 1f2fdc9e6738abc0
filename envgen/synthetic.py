"""A synthetic dataset for tests and tiny demonstration models (not expert data).

One-box rooms; each path drives straight from start to goal, bent sideways by an amount set by the goal's
heading relative to the start->goal direction (so a network can learn it from its inputs), with the
joints interpolated. Deterministic in `seed`; cheap enough to write on any CPU in a second.
"""

from __future__ import annotations

import os

import jax
import numpy as np

from ptdm_jax import data as data_lib
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib

NUM_SAMPLES = 48


def synthetic_dataset(directory: str, num_samples: int = NUM_SAMPLES, seed: int = 0) -> str:
  """Writes the dataset as one shard into `directory`; returns `directory`."""
  rng = np.random.default_rng(seed)
  s = np.linspace(0.0, 1.0, robot_lib.PATH_WAYPOINTS)[:, None]
  scenes, starts, goals, paths = [], [], [], []
  for _ in range(num_samples):
    box = ((rng.uniform(-3, 3), rng.uniform(-3, 3), 0.4), (0.6, 0.6, 0.8), 0.0)
    scenes.append(scene_lib.make_scene(boxes=scene_lib.room_walls() + [box], capacity=(6, 1, 1)))
    start = np.concatenate([rng.uniform(-3.5, 3.5, 2), rng.uniform(-np.pi, np.pi, 1),
                            robot_lib.DDMOMA.tucked_joints])
    goal = np.concatenate([rng.uniform(-3.5, 3.5, 2), rng.uniform(-np.pi, np.pi, 1), rng.uniform(-0.5, 0.5, 7)])
    path = start * (1 - s) + goal * s
    alpha = np.arctan2(goal[1] - start[1], goal[0] - start[0])
    bend = 0.3 * np.hypot(*(goal[:2] - start[:2])) * np.cos(goal[2] - alpha) * np.sin(np.pi * s[:, 0])
    path[:, :2] += bend[:, None] * np.array([-np.sin(alpha), np.cos(alpha)])
    starts.append(start), goals.append(goal), paths.append(path)
  shard = data_lib.Shard(jax.tree.map(np.asarray, scene_lib.stack_scenes(scenes)),
                         np.array(starts, np.float32), np.array(goals, np.float32), np.array(paths, np.float32),
                         np.ones(num_samples, np.float32), np.array(["synthetic"] * num_samples),
                         np.array([str(i) for i in range(num_samples)]))
  os.makedirs(directory, exist_ok=True)
  data_lib.write_shard(data_lib.shard_path(directory, 0), shard)
  return directory
