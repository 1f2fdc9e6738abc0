"""Timing helpers shared by the benchmark modules: warm up, time with block_until_ready, record the device."""

from __future__ import annotations

import json
import os
import platform
import subprocess
import time
from typing import Any, Callable

import jax
import numpy as np

from ptdm_jax import scene as scene_lib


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


def _plan_batch(planner, problems):
  return planner.plan([p.scene for p in problems], [p.start for p in problems], [p.goal for p in problems])


def warm_up(planner, batches) -> int:
  """Plans one batch of each capacity bucket among `batches` (lists of problems), so that timed planning
  after it never includes compilation (a classical fallback's included); returns the number of buckets."""
  first = {}
  for b in batches:
    first.setdefault(scene_lib.common_capacity([p.scene for p in b], planner.min_capacity), b)  # as `plan` pads
  for b in first.values():
    for p in (planner, planner.backup) if planner.backup else (planner,):
      _plan_batch(p, b)
      p.compile_later_work([q.scene for q in b], [q.start for q in b], [q.goal for q in b])
      p.compile_confirmation([q.scene for q in b])
  return len(first)


def batched_rate(planner, problems, batch: int) -> float:
  """Plans per second when planning `batch` problems per call (the last chunk padded), after compilation."""
  chunks = [problems[i:i + batch] for i in range(0, len(problems), batch)]
  chunks = [c + [c[0]] * (batch - len(c)) for c in chunks]
  warm_up(planner, chunks)
  total_ms = sum(o.plan_time_ms for c in chunks for o in _plan_batch(planner, c))
  return len(chunks) * batch / (total_ms / 1e3)


def _source_commit() -> str | None:
  """The PTDM_JAX_COMMIT environment variable where set (the GPU machine's copy, whose git metadata, if any, can be
  stale: session 27's recorded the session's first commit); else the checkout's short commit hash, with '+changes'
  when the tracked source differs from it; else None."""
  if os.environ.get("PTDM_JAX_COMMIT"):
    return os.environ["PTDM_JAX_COMMIT"]
  root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
  try:
    run = lambda *args: subprocess.run(["git", "-C", root, *args], capture_output=True, text=True, check=True,
                                       timeout=10).stdout.strip()
    if os.path.realpath(run("rev-parse", "--show-toplevel")) == os.path.realpath(root):  # not an enclosing repo's
      changed = run("status", "--porcelain", "--", "ptdm_jax", "envgen", "experiments")
      return run("rev-parse", "--short", "HEAD") + ("+changes" if changed else "")
  except (OSError, subprocess.SubprocessError):
    pass
  return None


# Read once, at import: a long benchmark records the code it started with, not a commit made while it ran.
SOURCE_COMMIT = _source_commit()


def write_result(name: str, payload: dict, directory: str = "results") -> str:
  """Writes results/<name>_<device tag>.json with the device, JAX version and commit added; returns the path."""
  os.makedirs(directory, exist_ok=True)
  payload = {"device": device_name(), "jax": jax.__version__, "commit": SOURCE_COMMIT, **payload}
  path = os.path.join(directory, f"{name}_{device_tag()}.json")
  with open(path, "w") as f:
    json.dump(payload, f, indent=1)
  return path


def strict_success(problem, output, min_capacity: tuple[int, int, int] = (1, 1, 1)) -> bool:
  """The planner's verdict re-checked by the MJX referee on every state (whole body, self-collision), its scene
  padded to at least `min_capacity` slots (one referee, compiled once, for a family's problems)."""
  from ptdm_jax import validate  # MuJoCo is only needed here
  if not output.success:
    return False
  referee = validate.make_referee(scene_lib.common_capacity([problem.scene], min_capacity))
  scene = scene_lib.pad_scene(problem.scene, referee.capacity)
  scene_hit, self_hit = referee.check(scene, output.states, check_limits=False)
  return not (np.any(scene_hit) or np.any(self_hit))
