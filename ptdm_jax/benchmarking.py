"""Timing helpers shared by the benchmark modules: warm up, time with block_until_ready, record the device."""

from __future__ import annotations

import json
import os
import platform
import time
from typing import Any, Callable

import jax
import numpy as np


def device_name() -> str:
  """The accelerator's name (e.g. 'NVIDIA H100 80GB HBM3'), or the CPU's description."""
  device = jax.devices()[0]
  if device.platform == "cpu":
    return f"cpu ({platform.processor() or platform.machine()}, {os.cpu_count()} cores)"
  return getattr(device, "device_kind", str(device))


def device_tag() -> str:
  """A short file-name tag for the device: 'cpu', 'h100', 'h200', ..."""
  name = device_name().lower()
  for tag in ("h200", "h100", "a100", "l4", "t4"):
    if tag in name:
      return tag
  return "gpu" if jax.devices()[0].platform == "gpu" else "cpu"


def median_seconds(fn: Callable[[], Any], repeats: int = 5, warmup: int = 1) -> float:
  """Median wall time of `fn()` (its outputs blocked on) over `repeats` runs, after `warmup` runs."""
  for _ in range(warmup):
    jax.block_until_ready(fn())
  times = []
  for _ in range(repeats):
    begin = time.perf_counter()
    jax.block_until_ready(fn())
    times.append(time.perf_counter() - begin)
  return float(np.median(times))


def warm_up(planner, problems) -> int:
  """Plans one problem of each capacity bucket among `problems` (batch 1), so that timed planning after it
  never includes compilation; returns the number of buckets."""
  from ptdm_jax import scene as scene_lib
  first = {}
  for p in problems:
    first.setdefault(scene_lib.capacity_bucket(p.scene.counts()), p)
  for p in first.values():
    planner.plan([p.scene], [p.start], [p.goal])
  return len(first)


def write_result(name: str, payload: dict, directory: str = "results") -> str:
  """Writes results/<name>_<device tag>.json with the device and JAX version added; returns the path."""
  os.makedirs(directory, exist_ok=True)
  payload = {"device": device_name(), "jax": jax.__version__, **payload}
  path = os.path.join(directory, f"{name}_{device_tag()}.json")
  with open(path, "w") as f:
    json.dump(payload, f, indent=1)
  return path


def strict_success(problem, output) -> bool:
  """The planner's verdict re-checked by the MJX referee on every state (whole body, self-collision)."""
  from ptdm_jax import scene as scene_lib, validate  # MuJoCo is only needed here
  if not output.success:
    return False
  referee = validate.make_referee(scene_lib.capacity_bucket(problem.scene.counts()))
  scene = scene_lib.pad_scene(problem.scene, referee.capacity)
  scene_hit, self_hit = referee.check(scene, output.states, check_limits=False)
  return not (np.any(scene_hit) or np.any(self_hit))
