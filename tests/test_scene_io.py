"""Scene and problem files: exact round trips, strict validation, mesh scenes."""

import json
import math
import os
import warnings

import jax
import jax.numpy as jnp
import numpy as np
import pytest
import trimesh

from envgen import families, meshes, problems, scene_io
from ptdm_jax import geometry, sdf
from ptdm_jax import scene as scene_lib

BATCH = 4  # as in test_envgen, so the compiled generators are shared


def _generated(name, i=0):
  batch = families.generate_batch(jax.random.split(jax.random.key(0), BATCH), families.family_config(name))
  return jax.tree.map(lambda x: x[i], batch)


def _bit_identical(a, b):
  return all(x.dtype == y.dtype and x.shape == y.shape and np.array_equal(np.asarray(x), np.asarray(y))
             for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)))


@pytest.mark.parametrize("name", families.FAMILIES)
def test_scene_round_trip_is_bit_identical(tmp_path, name):
  scene = _generated(name)
  path = tmp_path / "scene.json"
  scene_io.write_scene(path, scene)
  data = json.loads(path.read_text())
  assert data["format"] == "ptdm-scene/1"
  assert [len(data[k]) for k in ("boxes", "spheres", "cylinders")] == list(scene.counts())  # real ones only
  back = scene_io.read_scene(path, capacity=scene.capacity)
  assert _bit_identical(scene, back)
  exact = scene_io.read_scene(path)  # exact counts (at least one slot each)
  assert exact.capacity == tuple(max(1, n) for n in scene.counts())
  assert _bit_identical(scene_lib.pad_scene(exact, scene.capacity), scene)
  with pytest.raises(ValueError, match="boxes: .* capacity"):
    scene_io.read_scene(path, capacity=(4, 100, 100))


def test_floats_are_short_and_exact():
  values = np.float32([0.1, 1.6, 1.0 / 3.0, 4.95, -np.pi, 1e-8, 12345.678])
  for v in values:
    assert np.float32(scene_io._f32(v)) == v
  assert scene_io._f32(np.float32(0.1)) == 0.1  # written as "0.1", not 0.10000000149011612


def _problem_state(scene, key):
  start, goal, ok = problems.sample_problem_jit(key, scene)
  assert bool(ok)
  return np.asarray(start), np.asarray(goal)


def test_problems_round_trip_inline_and_by_file(tmp_path):
  scene = _generated("mixed", 1)
  start, goal = _problem_state(scene, jax.random.key(5))
  (tmp_path / "scenes").mkdir()
  scene_io.write_scene(tmp_path / "scenes" / "room.json", scene)
  problem_list = [scene_io.Problem("inline-0", scene, start, goal, extra={"family": "mixed", "meta": {"k": 1}}),
                  scene_io.Problem("file-0", scene, goal, start, scene_file="scenes/room.json")]
  path = tmp_path / "problems.jsonl"
  scene_io.write_problems(path, problem_list)
  lines = path.read_text().splitlines()
  assert "scene" in json.loads(lines[0]) and json.loads(lines[1])["scene_file"] == "scenes/room.json"
  # Read from elsewhere: the relative scene_file resolves against the JSONL's folder.
  cwd = os.getcwd()
  os.chdir("/")
  try:
    read = scene_io.read_problems(path, capacity=scene.capacity)
  finally:
    os.chdir(cwd)
  assert [p.id for p in read] == ["inline-0", "file-0"]
  assert read[0].extra == {"family": "mixed", "meta": {"k": 1}} and read[1].scene_file == "scenes/room.json"
  for p in read:
    assert _bit_identical(p.scene, scene)
  np.testing.assert_array_equal(read[0].start.astype(np.float32), start)
  np.testing.assert_array_equal(read[1].start.astype(np.float32), goal)
  assert read[0].start.dtype == np.float64
  # Unknown keys are ignored by the reader.
  record = json.loads(lines[0])
  record["planner_hint"] = [1, 2, 3]
  path.write_text(json.dumps(record) + "\n")
  assert scene_io.read_problems(path)[0].extra["planner_hint"] == [1, 2, 3]


def _scene_data():
  return {"format": "ptdm-scene/1", "bounds": {"min": [-5, -5, 0], "max": [5, 5, 1.6]},
          "boxes": [{"center": [0.0, 0.0, 0.5], "size": [1.0, 1.0, 1.0], "yaw": 0.2}],
          "spheres": [{"center": [2.0, 2.0, 1.0], "radius": 0.4}],
          "cylinders": [{"center": [-2.0, 2.0, 0.8], "radius": 0.25, "height": 1.6, "axis": [0.0, 0.0, 1.0]}]}


def _set(path, value):
  def mutate(data):
    target = data
    for key in path[:-1]:
      target = target[key]
    if value is _DELETE:
      del target[path[-1]]
    else:
      target[path[-1]] = value
    return data
  return mutate


_DELETE = object()

SCENE_CASES = [
    ("missing format", _set(["format"], _DELETE), "format: missing"),
    ("unknown format", _set(["format"], "ptdm-scene/2"), "format: unknown"),
    ("short centre", _set(["boxes", 0, "center"], [0.0, 1.0]), r"boxes\[0\].center"),
    ("negative size", _set(["boxes", 0, "size", 1], -0.5), r"boxes\[0\].size\[1\]: must be positive"),
    ("NaN radius", _set(["spheres", 0, "radius"], float("nan")), r"spheres\[0\].radius: must be finite"),
    ("zero axis", _set(["cylinders", 0, "axis"], [0.0, 0.0, 0.0]), r"cylinders\[0\].axis: .* zero length"),
    ("missing height", _set(["cylinders", 0, "height"], _DELETE), r"cylinders\[0\].height: missing"),
    ("text radius", _set(["spheres", 0, "radius"], "big"), r"spheres\[0\].radius: expected a number"),
    ("boxes not a list", _set(["boxes"], {"center": [0, 0, 0]}), "boxes: expected a list"),
    ("inverted bounds", _set(["bounds", "max"], [5, 5, -1]), "bounds: min"),
    ("room too big", _set(["bounds", "max"], [7, 5, 1.6]), r"bounds: the room spans \[12.0, 10.0, 1.6\] m"),
    ("nothing in it", lambda d: {"format": "ptdm-scene/1"}, "scene: no boxes"),
    ("bad mesh pose", _set(["meshes"], [{"file": "a.obj", "pose": [[1, 0, 0]]}]), r"meshes\[0\].pose"),
]


@pytest.mark.parametrize("label, mutate, message", SCENE_CASES, ids=[c[0] for c in SCENE_CASES])
def test_malformed_scenes_name_the_field(tmp_path, label, mutate, message):
  path = tmp_path / "scene.json"
  path.write_text(json.dumps(mutate(_scene_data())))
  with pytest.raises(ValueError, match=message):
    scene_io.read_scene(path)


def test_empty_and_non_json_files(tmp_path):
  path = tmp_path / "scene.json"
  path.write_text("  \n")
  with pytest.raises(ValueError, match="empty file"):
    scene_io.read_scene(path)
  path.write_text("{\"format\": ")
  with pytest.raises(ValueError, match="not valid JSON"):
    scene_io.read_scene(path)
  lines = tmp_path / "p.jsonl"
  lines.write_text("\n\n")
  with pytest.raises(ValueError, match="empty file"):
    scene_io.read_problems(lines)
  lines.write_text("{oops}\n")
  with pytest.raises(ValueError, match="line 1: not valid JSON"):
    scene_io.read_problems(lines)


def _free_state(x=2.0, y=-2.0):
  return [x, y, 0.3, 0.0, 0.2, 0.0, 0.4, 0.0, 0.3, 0.0]


def _problem_line(**changes):
  record = {"id": "p", "scene": _scene_data(), "start": _free_state(), "goal": _free_state(-2.0, -3.0)}
  record.update(changes)
  return {k: v for k, v in record.items() if v is not _DELETE}


PROBLEM_CASES = [
    ("short start", dict(start=[0.0] * 9), "start: expected 10 numbers"),
    ("NaN goal", dict(goal=_free_state()[:9] + [float("nan")]), "goal: contains NaN"),
    ("joint limit", dict(start=_free_state()[:4] + [3.0] + _free_state()[5:]), "start: joint q2"),
    ("outside room", dict(goal=_free_state(6.0, 0.0)), "goal: base position .* outside the room"),
    ("in collision", dict(start=_free_state(0.3, 0.0)), "start: in collision: the base overlaps"),
    ("arm in sphere", dict(goal=_free_state(2.0, 2.3)), "goal: in collision"),
    ("missing goal", dict(goal=_DELETE), "goal: missing"),
    ("missing id", dict(id=_DELETE), "id: missing"),
    ("two scenes", dict(scene_file="x.json"), "scene: give exactly one"),
    ("no scene file", dict(scene=_DELETE, scene_file="nope.json"), "scene_file: no such file"),
    ("bad inline scene", dict(scene={"boxes": []}), "scene: format: missing"),
    ("mesh obstacle", dict(scene={**_scene_data(), "meshes": [{"file": "scan.glb"}]}),
     "scene: 1 mesh obstacle.* primitive scenes only"),
]


@pytest.mark.parametrize("label, changes, message", PROBLEM_CASES, ids=[c[0] for c in PROBLEM_CASES])
def test_malformed_problems_name_the_field(tmp_path, label, changes, message):
  path = tmp_path / "p.jsonl"
  good = json.dumps(_problem_line())
  path.write_text(good + "\n" + json.dumps(_problem_line(**changes)) + "\n")
  with pytest.raises(ValueError, match="line 2: " + message):
    scene_io.read_problems(path)


def test_a_valid_hand_written_problem_reads(tmp_path):
  path = tmp_path / "p.jsonl"
  path.write_text(json.dumps(_problem_line(family="handmade")) + "\n")
  (problem,) = scene_io.read_problems(path)
  assert problem.scene.counts() == (1, 1, 1) and problem.extra == {"family": "handmade"}


# ---------------------------------------------------------------------------------------------
# Meshes.

BOX_EXTENTS = (1.0, 0.6, 0.8)
BOX_POSITION = (1.0, 2.0, 0.4)
BOX_YAW = 0.5


def _mesh_scene(tmp_path, pose):
  trimesh.creation.box(extents=BOX_EXTENTS).export(tmp_path / "box.obj")
  data = {"format": "ptdm-scene/1",
          "boxes": [{"center": [-2.0, 0.0, 0.5], "size": [0.2, 6.0, 1.0], "yaw": 0.0}],
          "meshes": [{"file": "box.obj", "pose": pose}]}
  path = tmp_path / "mesh_scene.json"
  path.write_text(json.dumps(data))
  return path


def test_mesh_scene_distances_match_the_exact_box(tmp_path):
  path = _mesh_scene(tmp_path, {"position": list(BOX_POSITION), "yaw": BOX_YAW})
  with warnings.catch_warnings():
    warnings.simplefilter("error")  # a watertight box must not warn
    scene, mesh = meshes.read_scene_with_meshes(path)
  assert scene.counts() == (1, 0, 0) and mesh.is_watertight
  grid = meshes.mesh_sdf_grid(mesh, scene.bounds_min)
  assert grid.values.shape == sdf.DEFAULT_SHAPE
  np.testing.assert_allclose(grid.origin, np.asarray(scene.bounds_min) + 0.05)
  centres = sdf.cell_centres(scene.bounds_min, sdf.DEFAULT_SHAPE, sdf.DEFAULT_RESOLUTION).reshape(-1, 3)
  exact = jax.jit(jax.vmap(geometry.box_sdf, (0, None, None, None)))(
      centres, jnp.asarray(BOX_POSITION), jnp.asarray(BOX_EXTENTS), jnp.asarray(BOX_YAW))
  values = np.asarray(grid.values).reshape(-1)
  np.testing.assert_allclose(values, np.asarray(exact), atol=1e-4)  # well within a voxel (0.1 m)
  assert values.min() < -0.2 and np.all((values < 0) == (np.asarray(exact) < 0))
  # Off-grid points: positive outside, negative inside.
  d = np.asarray(meshes.signed_distances(mesh, np.array([[1.0, 2.0, 0.4], [1.0, 2.0, 1.3], [4.0, -4.0, 0.5]])))
  assert d[0] < -0.25 and d[1] == pytest.approx(0.5, abs=1e-5) and d[2] > 3.0
  # Together with the primitives: the elementwise minimum, and the base field sees the mesh too.
  both = meshes.scene_sdf_grid(scene, mesh)
  primitives = jax.jit(sdf.build_sdf_grid)(scene)
  np.testing.assert_array_equal(both.values, np.minimum(np.asarray(primitives.values), np.asarray(grid.values)))
  base = meshes.scene_base_grid(scene, mesh)
  i, j = np.asarray((np.array(BOX_POSITION[:2]) - np.asarray(scene.bounds_min[:2])) / 0.1, int)
  assert base.values[i, j] < 0 and base.values[80, 20] > 1.0


def test_mesh_pose_forms_agree_and_points_lie_on_surfaces(tmp_path):
  c, s = math.cos(BOX_YAW), math.sin(BOX_YAW)
  matrix = [[c, -s, 0, BOX_POSITION[0]], [s, c, 0, BOX_POSITION[1]], [0, 0, 1, BOX_POSITION[2]], [0, 0, 0, 1]]
  _, by_matrix = meshes.read_scene_with_meshes(_mesh_scene(tmp_path, matrix))
  scene, by_yaw = meshes.read_scene_with_meshes(_mesh_scene(tmp_path, {"position": list(BOX_POSITION),
                                                                       "yaw": BOX_YAW}))
  np.testing.assert_allclose(by_matrix.vertices, by_yaw.vertices, atol=1e-9)
  points = meshes.scene_surface_points(scene, by_yaw, jax.random.key(0), 1024)
  assert points.shape == (1024, 3)
  again = meshes.scene_surface_points(scene, by_yaw, jax.random.key(0), 1024)
  np.testing.assert_array_equal(points, again)
  on_mesh = np.abs(np.asarray(meshes.signed_distances(by_yaw, points))) < 1e-4
  on_box = np.abs(np.asarray(jax.jit(jax.vmap(scene_lib.scene_sdf, (None, 0)))(scene, points))) < 1e-4
  assert np.all(on_mesh | on_box)
  # Area-weighted split: the mesh has 3.76 m^2 of the 3.76 + 14.8 m^2 total (the wall's floor face
  # is dropped later, so allow slack).
  assert 0.12 < on_mesh.mean() < 0.35


def test_missing_mesh_file_names_the_field(tmp_path):
  path = tmp_path / "scene.json"
  path.write_text(json.dumps({"format": "ptdm-scene/1", "meshes": [{"file": "gone.glb"}]}))
  with pytest.raises(ValueError, match=r"meshes\[0\].file: no such file"):
    meshes.read_scene_with_meshes(path)
  assert scene_io.read_scene(path).counts() == (0, 0, 0)  # primitives alone read fine
