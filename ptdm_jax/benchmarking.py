"""Timing helpers shared by the benchmark modules: warm up, time with block_until_ready, record the device."""

from __future__ import annotations

import json
import os
import platform
import subprocess
import sys
import time
from typing import Any, Callable

import jax
import numpy as np
from tqdm import tqdm

from ptdm_jax import robot as robot_lib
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
  with open(path + ".tmp", "w") as f:  # then renamed: a run stopped mid-write leaves the last whole file
    json.dump(payload, f, indent=1)
  os.replace(path + ".tmp", path)
  return path


def strict_success(problem, output, min_capacity: tuple[int, int, int] = (1, 1, 1)) -> bool:
  """The planner's verdict re-checked by the MJX referee on every state (whole body, self-collision), its scene
  padded to at least `min_capacity` slots (one referee, compiled once, for a family's problems)."""
  return bool(strict_successes([problem], [output], min_capacity)[0])


def strict_successes(problems, outputs, min_capacity: tuple[int, int, int] = (1, 1, 1),
                     plans_per_call: int = 64, desc: str | None = None) -> np.ndarray:
  """`strict_success` of many plans, `plans_per_call` of them (states and scenes) in each referee call, so that
  they fill the referee's fixed-size chunks instead of each plan's length padding its own; `desc`: show a
  progress bar so named."""
  from ptdm_jax import validate  # MuJoCo is only needed here
  if len(problems) != len(outputs):
    raise ValueError(f"{len(problems)} problems but {len(outputs)} outputs")
  verdict = np.array([bool(o.success) for o in outputs], dtype=bool)
  todo = np.nonzero(verdict)[0]
  if not todo.size:
    return verdict
  referee = validate.make_referee(scene_lib.common_capacity([problems[i].scene for i in todo], min_capacity))
  bar = tqdm(total=todo.size, desc=desc, unit="plan", file=sys.stderr, leave=False, disable=desc is None)
  for start in range(0, todo.size, plans_per_call):
    group = todo[start:start + plans_per_call]
    lengths = [len(outputs[i].states) for i in group]
    if min(lengths) == 0:
      raise ValueError(f"outputs[{group[lengths.index(0)]}]: a successful plan without states")
    states = np.zeros((len(group), max(lengths), robot_lib.STATE_DIM), np.float32)
    for row, (i, n) in enumerate(zip(group, lengths)):
      states[row, :n] = outputs[i].states
    where = np.arange(states.shape[1]) < np.array(lengths)[:, None]  # not the padded tails
    scenes = scene_lib.stack_scenes([scene_lib.pad_scene(problems[i].scene, referee.capacity) for i in group])
    scene_hit, self_hit = referee.check(scenes, states, check_limits=False, where=where)
    verdict[group] = ~(scene_hit.any(axis=1) | self_hit.any(axis=1))
    bar.update(group.size)
  bar.close()
  return verdict
