"""Primitives: the shot frame and its invariances, standardisation, K-Means, the library and its file."""

import re

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from ptdm_jax import primitives
from ptdm_jax import robot

M = robot.PATH_WAYPOINTS


def _random_task(key, num_waypoints=M):
  """(path (M, 10), start, goal) with path[0] = start and path[-1] = goal."""
  k_ends, k_mid = jax.random.split(key)
  ends = robot.random_states(k_ends, 2)
  middle = robot.random_states(k_mid, num_waypoints - 2)
  path = jnp.concatenate([ends[:1], middle, ends[1:]])
  return path, ends[0], ends[1]


def _transform_task(path, start, goal, phi, scale, shift):
  """The task rotated by phi about the origin, scaled, then translated (headings turn by phi)."""
  c, s = np.cos(phi), np.sin(phi)
  rot = np.array([[c, -s], [s, c]])

  def move(states):
    states = np.array(states, dtype=np.float64).reshape(-1, 10)
    states[:, :2] = scale * states[:, :2] @ rot.T + shift
    states[:, 2] += phi
    return jnp.asarray(states, jnp.float32)

  return move(path), move(start)[0], move(goal)[0]


@pytest.mark.parametrize("seed", range(4))
def test_shoot_maps_start_and_goal_to_the_unit_segment(seed):
  path, start, goal = _random_task(jax.random.key(seed))
  shot = np.asarray(primitives.shoot(path, start, goal))
  assert shot.shape == (M, 11)
  np.testing.assert_allclose(shot[0, :2], [0.0, 0.0], atol=1e-6)
  np.testing.assert_allclose(shot[-1, :2], [1.0, 0.0], atol=1e-5)
  d = np.asarray(goal[:2], np.float64) - np.asarray(start[:2], np.float64)
  alpha = np.arctan2(d[1], d[0])
  for row, state in ((shot[0], start), (shot[-1], goal)):
    np.testing.assert_allclose(row[2:4], [np.cos(state[2] - alpha), np.sin(state[2] - alpha)], atol=1e-5)
    np.testing.assert_allclose(row[4:], np.asarray(state[3:]) / np.asarray(robot.DDMOMA.joint_limits),
                               atol=1e-6)
  # Every waypoint keeps its distance from the start, divided by L.
  dist = np.linalg.norm(np.asarray(path[:, :2], np.float64) - np.asarray(start[:2]), axis=1)
  np.testing.assert_allclose(np.linalg.norm(shot[:, :2], axis=1), dist / np.linalg.norm(d), rtol=1e-4, atol=1e-6)


@pytest.mark.parametrize("seed", range(4))
def test_unshoot_inverts_shoot(seed):
  path, start, goal = _random_task(jax.random.key(10 + seed))
  back = np.asarray(primitives.unshoot(primitives.shoot(path, start, goal), start, goal))
  path = np.asarray(path)
  np.testing.assert_allclose(back[:, :2], path[:, :2], atol=1e-5)
  np.testing.assert_allclose(np.cos(back[:, 2]), np.cos(path[:, 2]), atol=1e-5)
  np.testing.assert_allclose(np.sin(back[:, 2]), np.sin(path[:, 2]), atol=1e-5)
  np.testing.assert_allclose(back[:, 3:], path[:, 3:], atol=1e-5)


def test_unshoot_ignores_heading_vector_length_and_is_differentiable():
  path, start, goal = _random_task(jax.random.key(20))
  shot = primitives.shoot(path, start, goal)
  scaled = shot.at[:, 2:4].multiply(3.7)
  np.testing.assert_allclose(primitives.unshoot(scaled, start, goal), primitives.unshoot(shot, start, goal),
                             atol=1e-5)
  # d(world x, y of waypoint 5) / d(shot x of waypoint 5) = L (cos alpha, sin alpha).
  jac = jax.jacobian(lambda p: primitives.unshoot(p, start, goal)[5, :2])(shot)
  d = np.asarray(goal[:2] - start[:2], np.float64)
  np.testing.assert_allclose(jac[:, 5, 0], d, rtol=1e-5, atol=1e-5)
  assert np.all(np.isfinite(jax.grad(lambda p: jnp.sum(primitives.unshoot(p, start, goal)))(shot)))


@pytest.mark.parametrize("phi, scale, shift", [(0.9, 2.5, (3.0, -1.0)), (-2.4, 0.3, (-7.5, 4.0))])
def test_shoot_is_invariant_to_rotation_translation_and_scale(phi, scale, shift):
  path, start, goal = _random_task(jax.random.key(30))
  moved = _transform_task(path, start, goal, phi, scale, np.asarray(shift))
  np.testing.assert_allclose(primitives.shoot(*moved), primitives.shoot(path, start, goal), atol=2e-5)


def test_normaliser_standardises_training_data():
  key = jax.random.key(40)
  scales = jax.random.uniform(key, (M, 11), minval=0.1, maxval=3.0)
  data = 2.0 + scales * jax.random.normal(jax.random.key(41), (500, M, 11))
  data = data.at[:, 0, :2].set(0.0).at[:, -1, :2].set(jnp.array([1.0, 0.0]))  # constant start/goal xy
  norm = primitives.fit_normaliser(data, min_std=1e-3)
  assert norm.mean.shape == norm.std.shape == (M, 11)
  z = np.asarray(primitives.standardise(norm, data))
  raw_std = np.asarray(data).std(axis=0)
  varying = raw_std > 1e-3
  assert not varying[0, :2].any() and not varying[-1, :2].any()
  np.testing.assert_allclose(z.mean(axis=0), 0.0, atol=1e-4)
  np.testing.assert_allclose(z.std(axis=0)[varying], 1.0, atol=1e-4)
  np.testing.assert_array_equal(np.asarray(norm.std)[~varying], np.float32(1e-3))
  back = primitives.unstandardise(norm, primitives.standardise(norm, data[:3]))
  np.testing.assert_allclose(back, data[:3], atol=1e-5)
  assert primitives.standardise(norm, data[0]).shape == (M, 11)


def test_kmeans_recovers_separated_blobs():
  centres = np.array([[0.0, 0.0], [5.0, 5.0], [-5.0, 4.0]])
  noise = 0.3 * np.random.default_rng(0).standard_normal((3, 400, 2))
  data = jnp.asarray((centres[:, None] + noise).reshape(-1, 2), jnp.float32)
  found = np.asarray(primitives.kmeans(jax.random.key(0), data, 3))
  assert found.shape == (3, 2)
  match = np.argmin(np.linalg.norm(centres[:, None] - found[None], axis=-1), axis=1)
  assert sorted(match.tolist()) == [0, 1, 2]
  np.testing.assert_allclose(found[match], centres, atol=0.05)


def test_kmeans_on_duplicate_heavy_data_stays_finite():
  distinct = np.array([[0.0, 0.0, 1.0], [3.0, 0.0, 1.0], [0.0, 2.0, -1.0]], np.float32)
  data = jnp.asarray(np.concatenate([np.repeat(distinct, 200, axis=0), distinct[:1] + 1e-3]))
  found = np.asarray(primitives.kmeans(jax.random.key(1), data, 6, num_iters=10))
  assert found.shape == (6, 3) and np.all(np.isfinite(found))
  # Every distinct value is (close to) some centroid.
  assert np.linalg.norm(distinct[:, None] - found[None], axis=-1).min(axis=1).max() < 2e-3


def _synthetic_shot_paths(rng, per_family=40):
  """Shot paths of curve families y = a sin(pi x) (arcs) and y = a sin(2 pi x) (S-bends), plus straight."""
  x = np.linspace(0.0, 1.0, M)
  families = [(0.0, 1)] + [(a, n) for a in (-0.35, -0.15, 0.15, 0.35) for n in (1, 2)]
  paths = []
  for amplitude, waves in families:
    for _ in range(per_family):
      a = amplitude * (1.0 + 0.05 * rng.standard_normal())
      y = a * np.sin(waves * np.pi * x) + 0.003 * rng.standard_normal(M)
      slope = a * waves * np.pi * np.cos(waves * np.pi * x)
      heading = np.arctan2(slope, 1.0)
      joints = rng.uniform(-0.5, 0.5, (M, 7))
      paths.append(np.column_stack([x, y, np.cos(heading), np.sin(heading), joints]))
  return np.asarray(paths, np.float32)


def _mean_l2(primitive_paths, shot_path):
  diff = primitive_paths[:, :, :4].astype(np.float64) - shot_path[None, :, :4]
  return np.linalg.norm(diff, axis=-1).mean(axis=-1)


def test_library_from_curve_families():
  rng = np.random.default_rng(2)
  data = _synthetic_shot_paths(rng)
  library = primitives.build_library(jax.random.key(3), jnp.asarray(data), num_primitives=32, num_iters=20)
  paths = np.asarray(library.paths)
  assert paths.shape == (32, M, 11) and np.all(np.isfinite(paths))
  np.testing.assert_allclose(paths[0, :, 0], np.linspace(0.0, 1.0, M), atol=1e-7)
  assert paths[0, 0, 0] == 0.0 and paths[0, -1, 0] == 1.0
  np.testing.assert_array_equal(paths[0, :, 1:4], np.tile([0.0, 1.0, 0.0], (M, 1)))
  np.testing.assert_allclose(paths[0, :, 4:], data[:, :, 4:].mean(axis=0), atol=1e-6)

  x = np.linspace(0.0, 1.0, M)
  straight = np.column_stack([x, 0 * x, 1 + 0 * x, 0 * x, rng.uniform(-1, 1, (M, 7))])
  assert int(primitives.assign(library, jnp.asarray(straight, jnp.float32))) == 0

  labels = np.asarray(primitives.assign_many(library, jnp.asarray(data), chunk_size=64))
  assert labels.shape == (len(data),) and labels.dtype == np.int32
  np.testing.assert_array_equal(labels, jax.vmap(lambda p: primitives.assign(library, p))(jnp.asarray(data)))
  for path, label in zip(data, labels):
    distances = _mean_l2(paths, path)
    assert distances[label] <= distances.min() + 1e-5
  # The clustered primitives cover every family: each member sits close to its primitive.
  member_distances = np.array([_mean_l2(paths, p)[l] for p, l in zip(data, labels)])
  assert member_distances.max() < 0.05


def test_save_load_round_trip(tmp_path):
  rng = np.random.default_rng(4)
  library = primitives.PrimitiveLibrary(paths=jnp.asarray(rng.standard_normal((32, M, 11)), jnp.float32))
  norm = primitives.Normaliser(mean=jnp.asarray(rng.standard_normal((M, 11)), jnp.float32),
                               std=jnp.asarray(rng.uniform(0.1, 2.0, (M, 11)), jnp.float32))
  path = str(tmp_path / "library.npz")
  primitives.save_library(path, library, norm)
  loaded, loaded_norm = primitives.load_library(path)
  np.testing.assert_array_equal(loaded.paths, library.paths)
  np.testing.assert_array_equal(loaded_norm.mean, norm.mean)
  np.testing.assert_array_equal(loaded_norm.std, norm.std)


def test_load_rejects_missing_and_malformed_files(tmp_path):
  missing = str(tmp_path / "absent.npz")
  with pytest.raises(ValueError, match=re.escape(missing)):
    primitives.load_library(missing)
  incomplete = str(tmp_path / "incomplete.npz")
  np.savez(incomplete, primitives=np.zeros((2, M, 11), np.float32), format=np.asarray(primitives.FORMAT))
  with pytest.raises(ValueError, match=re.escape(incomplete)):
    primitives.load_library(incomplete)
  garbage = tmp_path / "garbage.npz"
  garbage.write_bytes(b"not an archive")
  with pytest.raises(ValueError, match=re.escape(str(garbage))):
    primitives.load_library(str(garbage))
