"""Expert dataset shards: one `.npz` file per generated chunk, plus an `index.json` of them.

A shard holds S samples of one family, every array with a leading sample axis:
  scene fields (the padded `Scene` pytree, names prefixed `scene.`), start (S, 10), goal (S, 10),
  path (S, 64, 10) states uniform in xy arc length, duration (S,) seconds, expert (S,) str,
  problem_id (S,) str.
Point clouds are not stored: they are re-sampled from the scene parameters when training.
Shards are written to a temporary file and renamed, so a shard on disk is always complete.
"""

from __future__ import annotations

import dataclasses
import glob
import json
import os
import tempfile

import jax
import numpy as np

from ptdm_jax import scene as scene_lib

SHARD_PATTERN = "shard-{:05d}.npz"
INDEX_FILE = "index.json"
_SCENE_PREFIX = "scene."


@dataclasses.dataclass
class Shard:
  scenes: scene_lib.Scene  # batched, leading axis S
  start: np.ndarray
  goal: np.ndarray
  path: np.ndarray
  duration: np.ndarray
  expert: np.ndarray
  problem_id: np.ndarray

  def __len__(self) -> int:
    return int(self.start.shape[0])


def shard_path(directory: str, index: int) -> str:
  return os.path.join(directory, SHARD_PATTERN.format(index))


def write_shard(path: str, shard: Shard) -> None:
  """Writes a shard atomically (temporary file in the same folder, then rename)."""
  arrays = {_SCENE_PREFIX + f.name: np.asarray(getattr(shard.scenes, f.name))
            for f in dataclasses.fields(shard.scenes)}
  arrays.update(start=shard.start, goal=shard.goal, path=shard.path, duration=shard.duration,
                expert=np.asarray(shard.expert, dtype=str), problem_id=np.asarray(shard.problem_id, dtype=str))
  atomic_savez(path, arrays)


def atomic_savez(path: str, arrays: dict) -> None:
  """`np.savez` to a temporary file in the same folder, then rename: readers never see a partial file."""
  fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(path)), prefix=".tmp-", suffix=".npz")
  try:
    with os.fdopen(fd, "wb") as f:
      np.savez(f, **arrays)
    os.replace(tmp, path)
  except BaseException:
    if os.path.exists(tmp):
      os.remove(tmp)
    raise


def read_shard(path: str) -> Shard:
  """Reads a shard; raises ValueError naming the file and field if it is incomplete."""
  try:
    with np.load(path, allow_pickle=False) as data:
      arrays = {k: data[k] for k in data.files}
  except (OSError, ValueError) as err:
    raise ValueError(f"{path}: not a readable shard ({err})") from err
  scene_fields = [f.name for f in dataclasses.fields(scene_lib.Scene)]
  missing = [k for k in [_SCENE_PREFIX + n for n in scene_fields] + ["start", "goal", "path", "duration"]
             if k not in arrays]
  if missing:
    raise ValueError(f"{path}: missing field {missing[0]!r}")
  scenes = scene_lib.Scene(**{n: arrays[_SCENE_PREFIX + n] for n in scene_fields})
  return Shard(scenes, arrays["start"], arrays["goal"], arrays["path"], arrays["duration"],
               arrays.get("expert", np.array([""] * len(arrays["start"]))),
               arrays.get("problem_id", np.array([""] * len(arrays["start"]))))


def shard_files(directory: str) -> list[str]:
  return sorted(glob.glob(os.path.join(directory, SHARD_PATTERN.replace("{:05d}", "[0-9]" * 5))))


def write_index(directory: str, extra: dict | None = None) -> dict:
  """Writes `index.json`: every shard's file name and sample count, and their total."""
  entries = []
  for path in shard_files(directory):
    with np.load(path, allow_pickle=False) as data:
      entries.append({"file": os.path.basename(path), "samples": int(data["start"].shape[0])})
  index = {"format": "ptdm-dataset/1", "shards": entries, "samples": sum(e["samples"] for e in entries)}
  index.update(extra or {})
  fd, tmp = tempfile.mkstemp(dir=directory, prefix=".tmp-", suffix=".json")
  with os.fdopen(fd, "w") as f:
    json.dump(index, f, indent=1)
  os.replace(tmp, os.path.join(directory, INDEX_FILE))
  return index


def load_dataset(directory: str) -> Shard:
  """All shards of a folder concatenated into one host-side Shard."""
  files = shard_files(directory)
  if not files:
    raise ValueError(f"{directory}: no dataset shards ({SHARD_PATTERN.format(0)}, ...) found")
  shards = [read_shard(p) for p in files]
  cat = lambda *xs: np.concatenate(xs)
  return Shard(jax.tree.map(cat, *[s.scenes for s in shards]), *[cat(*[getattr(s, f) for s in shards])
                                                                 for f in ("start", "goal", "path", "duration",
                                                                           "expert", "problem_id")])
