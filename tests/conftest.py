"""Test-session settings: a persistent compilation cache, so identical programs compiled by different
tests (or different jit wrappers of the same function) are compiled once per CI run."""

import os
import tempfile

import jax
import numpy as np
import pytest

from ptdm_jax import data as data_lib
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib

jax.config.update("jax_compilation_cache_dir",
                  os.environ.get("PTDM_JAX_CACHE", os.path.join(tempfile.gettempdir(), "ptdm_jax_test_cache")))
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


NUM_SAMPLES = 48


def synthetic_dataset(directory: str) -> None:
  """A small dataset of one-box rooms: straight base paths, joints interpolated (deterministic)."""
  rng = np.random.default_rng(0)
  scenes, starts, goals, paths = [], [], [], []
  for i in range(NUM_SAMPLES):
    box = ((rng.uniform(-3, 3), rng.uniform(-3, 3), 0.4), (0.6, 0.6, 0.8), 0.0)
    scenes.append(scene_lib.make_scene(boxes=scene_lib.room_walls() + [box], capacity=(6, 1, 1)))
    start = np.concatenate([rng.uniform(-3.5, 3.5, 2), rng.uniform(-np.pi, np.pi, 1), robot_lib.DDMOMA.tucked_joints])
    goal = np.concatenate([rng.uniform(-3.5, 3.5, 2), rng.uniform(-np.pi, np.pi, 1),
                           rng.uniform(-0.5, 0.5, 7)])
    s = np.linspace(0, 1, 64)[:, None]
    path = start * (1 - s) + goal * s
    # A sideways bend set by the goal's heading relative to the task direction: learnable from the inputs.
    alpha = np.arctan2(*(goal[1::-1] - start[1::-1]))
    bend = 0.3 * np.hypot(*(goal[:2] - start[:2])) * np.cos(goal[2] - alpha) * np.sin(np.pi * s[:, 0])
    path[:, :2] += bend[:, None] * np.array([-np.sin(alpha), np.cos(alpha)])
    starts.append(start), goals.append(goal), paths.append(path)
  shard = data_lib.Shard(jax.tree.map(np.asarray, scene_lib.stack_scenes(scenes)),
                         np.array(starts, np.float32), np.array(goals, np.float32), np.array(paths, np.float32),
                         np.ones(NUM_SAMPLES, np.float32), np.array(["synthetic"] * NUM_SAMPLES),
                         np.array([str(i) for i in range(NUM_SAMPLES)]))
  os.makedirs(directory, exist_ok=True)
  data_lib.write_shard(data_lib.shard_path(directory, 0), shard)


@pytest.fixture(scope="session")
def smoke_run(tmp_path_factory):
  """(config, workdir, summary) of a 60-step cuboids:smoke run on a synthetic dataset, shared by the tests."""
  from experiments import configs
  from ptdm_jax import train
  root = tmp_path_factory.mktemp("learned")
  synthetic_dataset(str(root / "data"))
  config = configs.get("cuboids:smoke")
  config.data.dir = str(root / "data")
  config.train.num_steps = 60
  config.train.checkpoint_every = 30
  config.train.eval_batch_size = 8
  workdir = str(root / "run")
  first = train.train_and_evaluate(config, workdir, progress=False)
  return config, workdir, first


@pytest.fixture(scope="session")
def smoke_ddpm_dir(smoke_run, tmp_path_factory):
  """A model folder of a short cuboids:smoke:ddpm run on the same synthetic dataset."""
  from experiments import configs
  from ptdm_jax import train
  config = configs.get("cuboids:smoke:ddpm")
  config.data.dir = smoke_run[0].data.dir
  config.train.num_steps = 20
  config.train.checkpoint_every = 20
  workdir = str(tmp_path_factory.mktemp("ddpm") / "run")
  train.train_and_evaluate(config, workdir, progress=False)
  return workdir
