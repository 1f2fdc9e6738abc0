"""Scene files ("ptdm-scene/1" JSON) and problem files (JSON Lines), lossless and strictly validated.

Scene file (design.md):
  {"format": "ptdm-scene/1", "bounds": {"min": [3], "max": [3]},
   "boxes": [{"center": [3], "size": [3], "yaw": a}], "spheres": [{"center": [3], "radius": r}],
   "cylinders": [{"center": [3], "radius": r, "height": h, "axis": [3]}],
   "meshes": [{"file": path, "pose": 4x4 | {"position": [3], "yaw": a}}]}   (meshes optional)
Only real (unmasked) primitives are written, in slot order. Floats are written with the shortest
decimal that reads back to the same float32, so write -> read gives bit-identical arrays for a scene
in canonical form (`envgen.placement.compact_scene`, which every generator returns).

Problems: one JSON object per line, `{"id": str, "scene": {...} | "scene_file": path, "start": [10],
"goal": [10]}`; unknown keys are kept in `Problem.extra` and otherwise ignored; a relative
`scene_file` resolves against the folder of the JSON Lines file.

Malformed input raises ValueError naming the field (`boxes[3].size`, `line 2: start`, ...).
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from typing import Any, NamedTuple

import jax
import jax.numpy as jnp
import numpy as np

from envgen import problems as problems_lib
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib
from ptdm_jax import sdf as sdf_lib

FORMAT = "ptdm-scene/1"
_FIELDS = ("boxes", "spheres", "cylinders")


class MeshEntry(NamedTuple):
  """A mesh referenced by a scene file: absolute path and (4, 4) float64 world-from-mesh pose."""

  file: str
  pose: np.ndarray


class SceneFile(NamedTuple):
  """What a scene file holds: the primitives as a Scene and the (not yet loaded) meshes."""

  scene: scene_lib.Scene
  meshes: list[MeshEntry]


# ---------------------------------------------------------------------------------------------
# Writing.

def _f32(value) -> float:
  """The shortest decimal that reads back to the same float32, as a Python float for json."""
  v = np.float32(value)
  short = float(str(v))
  return short if np.float32(short) == v else float(v)  # float(v) is exact: float64 holds any float32


def _vec(values) -> list[float]:
  return [_f32(v) for v in np.asarray(values).reshape(-1)]


def scene_to_dict(scene: scene_lib.Scene, meshes: list[dict] | None = None) -> dict[str, Any]:
  """The file form of one scene (host side). `meshes`: raw entries to carry along, written as given."""
  scene = jax.tree.map(np.asarray, scene)
  out: dict[str, Any] = {"format": FORMAT,
                         "bounds": {"min": _vec(scene.bounds_min), "max": _vec(scene.bounds_max)}}
  out["boxes"] = [{"center": _vec(c), "size": _vec(s), "yaw": _f32(y)}
                  for c, s, y, m in zip(scene.box_center, scene.box_size, scene.box_yaw, scene.box_mask) if m]
  out["spheres"] = [{"center": _vec(c), "radius": _f32(r)}
                    for c, r, m in zip(scene.sphere_center, scene.sphere_radius, scene.sphere_mask) if m]
  out["cylinders"] = [{"center": _vec(c), "radius": _f32(r), "height": _f32(h), "axis": _vec(a)}
                      for c, a, r, h, m in zip(scene.cylinder_center, scene.cylinder_axis, scene.cylinder_radius,
                                               scene.cylinder_height, scene.cylinder_mask) if m]
  if meshes:
    out["meshes"] = list(meshes)
  return out


def dumps_scene(data: dict[str, Any]) -> str:
  """JSON text of a scene dict with one primitive per line (NaN or infinity raise ValueError)."""
  parts = []
  for key, value in data.items():
    if isinstance(value, list) and value:
      body = ",\n".join("  " + json.dumps(v, allow_nan=False) for v in value)
      parts.append(f" {json.dumps(key)}: [\n{body}\n ]")
    else:
      parts.append(f" {json.dumps(key)}: {json.dumps(value, allow_nan=False)}")
  return "{\n" + ",\n".join(parts) + "\n}\n"


def write_scene(path: str | os.PathLike, scene: scene_lib.Scene, meshes: list[dict] | None = None) -> None:
  """Writes one scene as "ptdm-scene/1" JSON."""
  text = dumps_scene(scene_to_dict(scene, meshes))
  with open(path, "w") as f:
    f.write(text)


# ---------------------------------------------------------------------------------------------
# Reading and validation.

def _number(value, field: str) -> float:
  if isinstance(value, bool) or not isinstance(value, (int, float)):
    raise ValueError(f"{field}: expected a number, got {value!r}")
  if not math.isfinite(value):
    raise ValueError(f"{field}: must be finite, got {value!r}")
  return float(value)


def _vector(value, length: int, field: str) -> list[float]:
  if not isinstance(value, (list, tuple)) or len(value) != length:
    raise ValueError(f"{field}: expected a list of {length} numbers, got {value!r}")
  return [_number(v, f"{field}[{i}]") for i, v in enumerate(value)]


def _positive(value, field: str) -> float:
  number = _number(value, field)
  if number <= 0.0:
    raise ValueError(f"{field}: must be positive, got {number!r}")
  return number


def _entry(obj, field: str) -> dict:
  if not isinstance(obj, dict):
    raise ValueError(f"{field}: expected an object, got {obj!r}")
  return obj


def _require(obj: dict, key: str, field: str):
  if key not in obj:
    raise ValueError(f"{field}.{key}: missing")
  return obj[key]


def _list(data: dict, key: str) -> list:
  value = data.get(key, [])
  if not isinstance(value, list):
    raise ValueError(f"{key}: expected a list, got {type(value).__name__}")
  return value


def _unit_axis(axis: list[float], field: str) -> np.ndarray:
  """The axis as float32; normalised only when it is not already unit within float32 precision,
  so that an axis read back from a file keeps its exact bits."""
  a = np.asarray(axis, np.float64)
  norm = float(np.linalg.norm(a))
  if norm < 1e-9:
    raise ValueError(f"{field}: axis {axis} has zero length")
  if abs(norm - 1.0) > 1e-6:
    a = a / norm
  return a.astype(np.float32)


def _resolve_capacity(counts: tuple[int, int, int], capacity) -> tuple[int, int, int]:
  if capacity is None:
    return tuple(max(1, n) for n in counts)
  capacity = tuple(int(c) for c in capacity)
  if len(capacity) != 3:
    raise ValueError(f"capacity: expected (boxes, spheres, cylinders), got {capacity!r}")
  for name, n, cap in zip(_FIELDS, counts, capacity):
    if n > cap:
      raise ValueError(f"{name}: {n} given but the capacity is {cap}")
  return tuple(max(1, c) for c in capacity)


def _padded(rows: list, width: int | None, capacity: int, fill=0.0) -> np.ndarray:
  """(capacity, width) float32, or (capacity,) for width None: `rows` first, then `fill` (make_scene's padding)."""
  shape = (capacity,) if width is None else (capacity, width)
  out = np.empty(shape, np.float32)
  out[...] = np.asarray(fill, np.float32)
  if rows:
    out[:len(rows)] = np.asarray(rows, np.float32).reshape((len(rows),) + shape[1:])
  return out


def mesh_entries(data: dict, base_dir: str | os.PathLike = ".") -> list[MeshEntry]:
  """Validated "meshes" entries: files resolved against `base_dir` (not opened), poses as 4x4.

  A pose is a 4x4 row-major matrix (nested lists, last row [0, 0, 0, 1]) or {"position": [3], "yaw": a};
  a missing pose is the identity.
  """
  entries = []
  for i, raw in enumerate(_list(data, "meshes")):
    field = f"meshes[{i}]"
    raw = _entry(raw, field)
    file = _require(raw, "file", field)
    if not isinstance(file, str) or not file:
      raise ValueError(f"{field}.file: expected a path string, got {file!r}")
    pose = raw.get("pose")
    if pose is None:
      matrix = np.eye(4)
    elif isinstance(pose, dict):
      position = _vector(_require(pose, "position", f"{field}.pose"), 3, f"{field}.pose.position")
      yaw = _number(pose.get("yaw", 0.0), f"{field}.pose.yaw")
      matrix = np.eye(4)
      matrix[:2, :2] = [[math.cos(yaw), -math.sin(yaw)], [math.sin(yaw), math.cos(yaw)]]
      matrix[:3, 3] = position
    else:
      if not isinstance(pose, list) or len(pose) != 4:
        raise ValueError(f"{field}.pose: expected a 4x4 matrix or {{position, yaw}}, got {pose!r}")
      matrix = np.array([_vector(row, 4, f"{field}.pose[{r}]") for r, row in enumerate(pose)])
      if not np.allclose(matrix[3], [0.0, 0.0, 0.0, 1.0]):
        raise ValueError(f"{field}.pose: last row must be [0, 0, 0, 1], got {matrix[3].tolist()}")
    entries.append(MeshEntry(os.path.normpath(os.path.join(os.fspath(base_dir), file)), matrix))
  return entries


def scene_file_from_dict(data, capacity=None, base_dir: str | os.PathLike = ".") -> SceneFile:
  """Validates a decoded scene file and builds the padded Scene plus its mesh entries.

  capacity: (boxes, spheres, cylinders) slots to pad to, or None for the exact counts (at least one slot each).
  """
  data = _entry(data, "scene")
  if "format" not in data:
    raise ValueError(f"format: missing (expected {FORMAT!r})")
  if data["format"] != FORMAT:
    raise ValueError(f"format: unknown {data['format']!r} (expected {FORMAT!r})")
  bounds = _entry(data.get("bounds", {"min": list(scene_lib.ROOM_MIN), "max": list(scene_lib.ROOM_MAX)}), "bounds")
  bounds_min = _vector(_require(bounds, "min", "bounds"), 3, "bounds.min")
  bounds_max = _vector(_require(bounds, "max", "bounds"), 3, "bounds.max")
  if not all(lo < hi for lo, hi in zip(bounds_min, bounds_max)):
    raise ValueError(f"bounds: min {bounds_min} must be below max {bounds_max} on every axis")
  sdf_lib.check_room_fits(bounds_min, bounds_max)

  boxes, spheres, cylinders = [], [], []
  for i, raw in enumerate(_list(data, "boxes")):
    field = f"boxes[{i}]"
    raw = _entry(raw, field)
    center = _vector(_require(raw, "center", field), 3, f"{field}.center")
    size = _vector(_require(raw, "size", field), 3, f"{field}.size")
    for k, s in enumerate(size):
      _positive(s, f"{field}.size[{k}]")
    boxes.append((center, size, _number(raw.get("yaw", 0.0), f"{field}.yaw")))
  for i, raw in enumerate(_list(data, "spheres")):
    field = f"spheres[{i}]"
    raw = _entry(raw, field)
    spheres.append((_vector(_require(raw, "center", field), 3, f"{field}.center"),
                    _positive(_require(raw, "radius", field), f"{field}.radius")))
  for i, raw in enumerate(_list(data, "cylinders")):
    field = f"cylinders[{i}]"
    raw = _entry(raw, field)
    axis = _vector(_require(raw, "axis", field), 3, f"{field}.axis")
    cylinders.append((_vector(_require(raw, "center", field), 3, f"{field}.center"),
                      _unit_axis(axis, f"{field}.axis"),
                      _positive(_require(raw, "radius", field), f"{field}.radius"),
                      _positive(_require(raw, "height", field), f"{field}.height")))
  meshes = mesh_entries(data, base_dir)
  if not (boxes or spheres or cylinders or meshes):
    raise ValueError("scene: no boxes, spheres, cylinders or meshes")

  nb, ns, nc = _resolve_capacity((len(boxes), len(spheres), len(cylinders)), capacity)
  scene = scene_lib.Scene(
      box_center=_padded([b[0] for b in boxes], 3, nb), box_size=_padded([b[1] for b in boxes], 3, nb),
      box_yaw=_padded([b[2] for b in boxes], None, nb), box_mask=np.arange(nb) < len(boxes),
      sphere_center=_padded([s[0] for s in spheres], 3, ns),
      sphere_radius=_padded([s[1] for s in spheres], None, ns),
      sphere_mask=np.arange(ns) < len(spheres),
      cylinder_center=_padded([c[0] for c in cylinders], 3, nc),
      cylinder_axis=_padded([c[1] for c in cylinders], 3, nc, fill=(0.0, 0.0, 1.0)),
      cylinder_radius=_padded([c[2] for c in cylinders], None, nc),
      cylinder_height=_padded([c[3] for c in cylinders], None, nc),
      cylinder_mask=np.arange(nc) < len(cylinders),
      bounds_min=np.asarray(bounds_min, np.float32), bounds_max=np.asarray(bounds_max, np.float32))
  return SceneFile(jax.tree.map(jnp.asarray, scene), meshes)


def scene_from_dict(data, capacity=None, base_dir: str | os.PathLike = ".") -> scene_lib.Scene:
  """The primitives of a decoded scene file as a Scene; see `scene_file_from_dict`."""
  return scene_file_from_dict(data, capacity, base_dir).scene


def _load_json(path: str | os.PathLike):
  with open(path) as f:
    text = f.read()
  if not text.strip():
    raise ValueError(f"{path}: empty file")
  try:
    return json.loads(text)
  except json.JSONDecodeError as err:
    raise ValueError(f"{path}: not valid JSON ({err})") from err


def read_scene_file(path: str | os.PathLike, capacity=None) -> SceneFile:
  """Reads a scene file: Scene and mesh entries (mesh paths resolve against the file's folder)."""
  data = _load_json(path)
  try:
    return scene_file_from_dict(data, capacity, os.path.dirname(os.path.abspath(path)))
  except ValueError as err:
    raise ValueError(f"{path}: {err}") from err


def read_scene(path: str | os.PathLike, capacity=None) -> scene_lib.Scene:
  """Reads the primitives of a scene file as a Scene padded to `capacity` (None: the exact counts)."""
  return read_scene_file(path, capacity).scene


# ---------------------------------------------------------------------------------------------
# Problems.

@dataclasses.dataclass
class Problem:
  """One planning problem. States are float64 `[x, y, theta, q1..q7]`.

  scene_file: the path as written in the file (relative to its folder) when the scene is stored
  apart, else None (the scene is written inline). extra: keys the reader did not know, kept as read.
  """

  id: str
  scene: scene_lib.Scene
  start: np.ndarray
  goal: np.ndarray
  scene_file: str | None = None
  extra: dict = dataclasses.field(default_factory=dict)


_PROBLEM_KEYS = ("id", "scene", "scene_file", "start", "goal")


def _state_list(state) -> list[float]:
  # float() of a float32 or float64 is exact, and json writes the shortest repr that reads back exactly.
  return [float(v) for v in np.asarray(state).reshape(-1)]


def problem_to_dict(problem: Problem) -> dict[str, Any]:
  out = {"id": str(problem.id)}
  if problem.scene_file is not None:
    out["scene_file"] = problem.scene_file
  else:
    out["scene"] = scene_to_dict(problem.scene)
  out["start"] = _state_list(problem.start)
  out["goal"] = _state_list(problem.goal)
  out.update({k: v for k, v in problem.extra.items() if k not in _PROBLEM_KEYS})
  return out


def write_problems(path: str | os.PathLike, problems: list[Problem]) -> None:
  """Writes problems as JSON Lines. A problem with `scene_file` set refers to that file (which the
  caller writes, e.g. with `write_scene`, relative to this file's folder); others inline their scene."""
  with open(path, "w") as f:
    for problem in problems:
      f.write(json.dumps(problem_to_dict(problem), allow_nan=False) + "\n")


def problem_from_dict(data, base_dir: str | os.PathLike = ".", capacity=None, check: bool = True,
                      robot: robot_lib.RobotSpec = robot_lib.DDMOMA, scene_cache: dict | None = None) -> Problem:
  """Validates one decoded problem. With `check`, start and goal must be valid states (length, NaN,
  joint limits), inside the room and collision-free in the exact geometry (`problems.state_clearances`)."""
  data = _entry(data, "problem")
  if "id" not in data:
    raise ValueError("id: missing")
  pid = data["id"]
  if isinstance(pid, bool) or not isinstance(pid, (str, int)):
    raise ValueError(f"id: expected a string, got {pid!r}")
  has_scene, has_file = "scene" in data, "scene_file" in data
  if has_scene == has_file:
    raise ValueError("scene: give exactly one of 'scene' (inline) or 'scene_file' (a path)")
  scene_file = None
  if has_file:
    scene_file = data["scene_file"]
    if not isinstance(scene_file, str) or not scene_file:
      raise ValueError(f"scene_file: expected a path string, got {scene_file!r}")
    resolved = os.path.normpath(os.path.join(os.fspath(base_dir), scene_file))
    if not os.path.isfile(resolved):
      raise ValueError(f"scene_file: no such file {resolved!r}")
    cache = scene_cache if scene_cache is not None else {}
    if resolved not in cache:
      cache[resolved] = read_scene_file(resolved, capacity)
    parsed = cache[resolved]
  else:
    try:
      parsed = scene_file_from_dict(data["scene"], capacity, base_dir)
    except ValueError as err:
      raise ValueError(f"scene: {err}") from err
  if parsed.meshes:
    # The planners' exact acceptance test and the MJX referee see primitives only: planning through a
    # mesh they cannot see would return unchecked trajectories.
    raise ValueError(f"scene: {len(parsed.meshes)} mesh obstacle(s); the planners take primitive scenes only "
                     "(envgen.meshes builds grids and point clouds of mesh scenes for other uses)")
  scene = parsed.scene
  states = {}
  for name in ("start", "goal"):
    if name not in data:
      raise ValueError(f"{name}: missing")
    if check:
      states[name] = problems_lib.check_problem_state(scene, data[name], name, robot=robot)
    else:
      states[name] = robot_lib.check_state(data[name], name, robot)
  extra = {k: v for k, v in data.items() if k not in _PROBLEM_KEYS}
  return Problem(str(pid), scene, states["start"], states["goal"], scene_file, extra)


def read_problems(path: str | os.PathLike, capacity=None, check: bool = True,
                  robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> list[Problem]:
  """Reads a JSON Lines problem file (blank lines skipped). Errors name the line and the field.

  capacity: pad every scene to it (None: each scene's exact counts). Scenes stored in one shared
  file are read once.
  """
  base_dir = os.path.dirname(os.path.abspath(path))
  with open(path) as f:
    lines = f.read().splitlines()
  out, cache = [], {}
  for number, line in enumerate(lines, start=1):
    if not line.strip():
      continue
    try:
      data = json.loads(line)
    except json.JSONDecodeError as err:
      raise ValueError(f"{path}: line {number}: not valid JSON ({err})") from err
    try:
      out.append(problem_from_dict(data, base_dir, capacity, check, robot, cache))
    except ValueError as err:
      raise ValueError(f"{path}: line {number}: {err}") from err
  if not out:
    raise ValueError(f"{path}: empty file (no problems)")
  return out
