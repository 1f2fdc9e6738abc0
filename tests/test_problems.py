"""Start/goal sampling, the exact state clearances, and the geodesic/connectivity fields."""

import heapq
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from envgen import families, problems
from ptdm_jax import clearance, geodesic, robot
from ptdm_jax import scene as scene_lib
from ptdm_jax import trajectory as traj_lib

BATCH = 4  # as in test_envgen, so the compiled generators are shared
CAPACITY = (76, 10, 25)  # one padded capacity for all families: one compiled sampler


def _keys(seed):
  return jax.random.split(jax.random.key(seed), BATCH)


def _padded_batch(batch):
  scenes = [scene_lib.pad_scene(jax.tree.map(lambda x: x[i], batch), CAPACITY) for i in range(BATCH)]
  return scene_lib.stack_scenes(scenes)


@pytest.fixture(scope="module")
def scenes():
  parts = [_padded_batch(families.generate_batch(_keys(0), families.family_config(name)))
           for name in families.FAMILIES]
  return jax.tree.map(lambda *xs: jnp.concatenate(xs), *parts)


_sample = jax.jit(problems.sample_problems)
_clearances = jax.jit(jax.vmap(problems.state_clearances))
_reachable = jax.jit(jax.vmap(problems.base_geodesic_distance))
_free = jax.jit(problems.state_is_free)


@pytest.fixture(scope="module")
def sampled(scenes):
  return _sample(jax.random.key(42), scenes)


@jax.jit
def _arm_clearance_by_hand(scene, state):
  """Min over spheres of (exact scene SDF at the centre - radius), computed primitive by primitive."""
  centres = robot.sphere_centres(state)
  radii = robot.sphere_radii()
  boxes, spheres, cylinders = jax.vmap(scene_lib.primitive_distances, (None, 0))(scene, centres)
  per_sphere = jnp.min(jnp.concatenate([boxes, spheres, cylinders], axis=1), axis=1)
  return jnp.min(per_sphere - radii)


@jax.jit
def _base_clearance(scene, state):
  return scene_lib.base_sdf(scene, state[:2], robot.DDMOMA.base_height)


def _one(scene):
  """A hand-made scene padded like the generated ones, so the compiled functions are reused."""
  return scene_lib.pad_scene(scene, CAPACITY)


def test_samples_are_valid_problems(scenes, sampled):
  start, goal, ok = map(np.asarray, sampled)
  assert ok.all()
  distance = np.linalg.norm(start[:, :2] - goal[:, :2], axis=1)
  assert np.all((distance >= 3.0) & (distance <= 8.0))
  limits = np.asarray(robot.DDMOMA.joint_limits)
  for states in (start, goal):
    assert np.all(np.abs(states[:, 3:]) <= limits) and np.all(np.abs(states[:, 2]) <= math.pi)
    assert np.all(np.abs(states[:, :2]) <= 5.0 - 0.4)
    c = _clearances(scenes, jnp.asarray(states))
    for name, value in c._asdict().items():
      assert np.all(np.asarray(value) >= 0.0), name
    assert np.all(np.minimum(np.asarray(c.base), np.asarray(c.arm)) >= problems.SAMPLE_MARGIN - 1e-6)
  for i in (0, 5, 10):  # one scene per family, by hand
    scene = jax.tree.map(lambda x: x[i], scenes)
    for state in (start[i], goal[i]):
      assert float(_arm_clearance_by_hand(scene, jnp.asarray(state))) >= 0.0
      assert float(_base_clearance(scene, jnp.asarray(state))) >= 0.4


def test_samples_are_reachable(scenes, sampled):
  start, goal, _ = sampled
  geodesic_m = np.asarray(_reachable(scenes, start, goal))
  euclid = np.linalg.norm(np.asarray(start[:, :2] - goal[:, :2]), axis=1)
  assert np.all(np.isfinite(geodesic_m))
  # Cells are 0.1 m: the grid path is no shorter than the straight line, up to the cell snapping.
  assert np.all(geodesic_m >= euclid - 0.15)


def test_sampling_is_reproducible(scenes, sampled):
  again = _sample(jax.random.key(42), scenes)
  for a, b in zip(sampled, again):
    np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
  other = _sample(jax.random.key(43), scenes)
  assert not np.array_equal(np.asarray(other[0]), np.asarray(sampled[0]))


def _split_room():
  """A floor-to-ceiling wall across x = 0 without a door: two disconnected halves."""
  return _one(scene_lib.make_scene(boxes=scene_lib.room_walls() + [((0.0, 0.0, 0.8), (0.2, 10.0, 1.6), 0.0)]))


def test_start_and_goal_share_a_region_and_blocked_rooms_fail():
  split = _split_room()
  blocked = _one(scene_lib.make_scene(boxes=scene_lib.room_walls() + [((0.0, 0.0, 0.5), (9.9, 9.9, 1.0), 0.0)]))
  batch = scene_lib.stack_scenes([split] * 11 + [blocked])  # the fixture's batch shape: no recompile
  start, goal, ok = map(np.asarray, _sample(jax.random.key(3), batch))
  assert ok[:11].all() and not ok[11]
  assert np.all(np.sign(start[:11, 0]) == np.sign(goal[:11, 0]))


def test_clearances_of_hand_made_states():
  empty = _one(scene_lib.make_scene(boxes=scene_lib.room_walls() + [((2.0, 0.0, 0.5), (0.4, 0.4, 1.0), 0.0)]))
  clearances = problems.state_clearances_jit
  upright = jnp.zeros(10)
  c = clearances(empty, upright)
  assert min(c) >= 0.0 and _free(empty, upright)
  np.testing.assert_allclose(c.base, 1.8 - 0.4, atol=1e-5)  # the box's near face is 1.8 m away
  np.testing.assert_allclose(c.self, 0.0035, atol=1e-6)  # spheres 5 and 7 straddle joint 4 at a fixed gap
  on_box = upright.at[0].set(1.7)
  assert clearances(empty, on_box).base < 0
  # Joint 2 at its limit tips the arm over: spheres drop below the chassis top / the floor.
  tipped = upright.at[4].set(2.26).at[6].set(2.355)
  c = clearances(empty, tipped)
  assert min(c.chassis, c.room) < 0 and not _free(empty, tipped)
  # Base beside the east wall, arm horizontal towards it (the mount frame is yawed by -45 deg).
  into_wall = jnp.array([4.5, 0.0, math.pi / 4, 0.0, 1.57, 0, 0, 0, 0, 0], jnp.float32)
  c = clearances(empty, into_wall)
  assert c.base > 0 and c.arm < 0


def test_clearances_match_brute_force_on_random_states():
  scene = _split_room()
  states = jax.jit(robot.random_states, static_argnums=1)(jax.random.key(0), 256)
  c, centres = jax.jit(jax.vmap(lambda s: (problems.state_clearances(scene, s), robot.sphere_centres(s))))(states)
  centres = np.asarray(centres, np.float64)
  radii = np.asarray(robot.DDMOMA.sphere_radius)
  n = len(radii)
  pairs = [(i, j) for i in range(n) for j in range(i + 2, n)]
  self_gap = np.min(np.stack([np.linalg.norm(centres[:, i] - centres[:, j], axis=1) - radii[i] - radii[j]
                              for i, j in pairs]), axis=0)
  np.testing.assert_allclose(c.self, self_gap, atol=1e-5)
  assert np.any(self_gap < 0) and np.any(self_gap > 0)
  # Reference chassis rule: sphere k >= 3 collides iff z - r < 0.171 while its xy is within 0.4 + r.
  states_np = np.asarray(states, np.float64)
  k = slice(3, None)
  low = centres[:, k, 2] - radii[k] < 0.155 + 0.016
  near = np.linalg.norm(centres[:, k, :2] - states_np[:, None, :2], axis=2) < 0.4 + radii[k]
  np.testing.assert_array_equal(np.asarray(c.chassis) < 0, np.any(low & near, axis=1))
  floor = np.min(centres[:, :, 2] - radii, axis=1)
  assert np.all(np.asarray(c.room) <= floor + 1e-5)


def test_geodesic_distance_and_components():
  distance_fn = jax.jit(geodesic.geodesic_distance)
  components = jax.jit(geodesic.connected_components)
  free = np.ones((12, 12), bool)
  free[6, :10] = False  # a wall with a gap at j = 10, 11
  free = jnp.asarray(free)
  d = distance_fn(free, jnp.array([0, 0]))
  np.testing.assert_allclose(d[5, 0], 5.0)
  np.testing.assert_allclose(d[3, 3], 3.0 * math.sqrt(2.0), rtol=1e-6)
  assert np.isinf(d[6, 0])
  # Around the wall through the gap: finite, and longer than straight through.
  assert 12.0 < float(d[7, 0]) < np.inf
  labels = components(free)
  assert len(np.unique(np.asarray(labels)[np.asarray(free)])) == 1
  # Close the gap: two components, and the far side is unreachable.
  closed = free.at[6, 10:].set(False)
  assert np.isinf(distance_fn(closed, jnp.array([0, 0]))[7, 0])
  labels = np.asarray(components(closed))
  assert len(np.unique(labels[np.asarray(closed)])) == 2
  # No corner cutting: two free cells touching only diagonally between blocked cells are apart.
  diagonal = jnp.asarray(np.array([[1, 0], [0, 1]], bool))
  assert np.isinf(distance_fn(diagonal, jnp.array([0, 0]))[1, 1])
  assert components(diagonal)[0, 0] != components(diagonal)[1, 1]
  # A blocked source reaches nothing; distances scale with the resolution.
  assert np.all(np.isinf(distance_fn(closed, jnp.array([6, 0]))))
  np.testing.assert_allclose(distance_fn(free, jnp.array([0, 0]), 0.1)[5, 0], 0.5, rtol=1e-6)


def test_geodesic_distance_is_dijkstras(monkeypatch):
  """The relaxed field against Dijkstra's algorithm (heapq) on a grid of random blocks: 8 moves, no corner cutting,
  unreachable cells at infinity; and identical to the field tested for convergence after every sweep."""
  free = np.random.default_rng(3).random((41, 29)) > 0.3
  source = (20, 14)
  free[source] = True
  best = np.full(free.shape, np.inf)
  best[source] = 0.0
  heap = [(0.0, source)]
  while heap:
    d, (i, j) = heapq.heappop(heap)
    if d > best[i, j]:
      continue
    for di, dj in [(1, 0), (-1, 0), (0, 1), (0, -1), (1, 1), (1, -1), (-1, 1), (-1, -1)]:
      a, b = i + di, j + dj
      if not (0 <= a < free.shape[0] and 0 <= b < free.shape[1] and free[a, b]):
        continue
      if di and dj and not (free[i + di, j] and free[i, j + dj]):
        continue
      if d + math.hypot(di, dj) < best[a, b]:
        best[a, b] = d + math.hypot(di, dj)
        heapq.heappush(heap, (best[a, b], (a, b)))
  field = np.asarray(jax.jit(geodesic.geodesic_distance)(free, np.array(source)))
  assert np.array_equal(np.isinf(field), np.isinf(best)) and np.sum(np.isfinite(best)) > 300
  np.testing.assert_allclose(field[np.isfinite(best)], best[np.isfinite(best)], rtol=1e-5)
  monkeypatch.setattr(geodesic, "_SWEEPS_PER_TEST", 1)
  np.testing.assert_array_equal(jax.jit(geodesic.geodesic_distance)(free, np.array(source)), field)


def test_path_distances_on_the_nearest_boxes_match_every_box():
  # 60 pillars in a 10 x 6 lattice, and a drive across the room with the arm out: each chunk of 8 states (0.5 m)
  # has a few pillars near it, more than the 16 that are kept only in the whole path. 61 states: the last chunk
  # is filled up.
  pillars = [((x, y, 0.5), (0.2, 0.2, 1.0), 0.3) for x in np.linspace(-4.0, 4.0, 10) for y in np.linspace(-2.5, 2.5, 6)]
  scene = _one(scene_lib.make_scene(boxes=pillars))
  start = jnp.array([-4.5, -0.45, 0.0, 0.0, 1.2, 0, 0.5, 0, 0, 0], jnp.float32)
  states = start + jnp.linspace(0.0, 1.0, 61)[:, None] * jnp.zeros(10).at[0].set(9.0).at[3].set(2.0)
  centres = jax.jit(jax.vmap(robot.sphere_centres))(states)
  exact_base, exact_arm = map(np.asarray, jax.jit(clearance.exact_scene_distances)(scene, states, centres))
  distances = jax.jit(clearance.path_scene_distances, static_argnums=3)
  base, arm = map(np.asarray, distances(scene, states, centres, 8))
  np.testing.assert_allclose(base, exact_base, atol=1e-5)
  np.testing.assert_allclose(arm, exact_arm, atol=1e-5)
  assert exact_arm.min() < 0.1 < exact_arm.max()  # it passes close by some pillars and far from others
  # One chunk of all the states: 16 pillars are too few; the values are lower bounds, exact below the nearest left out.
  base, arm = map(np.asarray, distances(scene, states, centres, 64))
  assert np.all(arm <= exact_arm + 1e-5) and np.any(arm < exact_arm - 0.1)
  near = exact_arm < 0.05
  np.testing.assert_allclose(arm[near], exact_arm[near], atol=1e-5)
  # The path's clearances: the minima of every state's, their scene part from the nearest boxes, measured in blocks
  # of 16 states up to the count (61: four blocks, the last filled up; 16: the first block only).
  path = jax.jit(clearance.path_clearances, static_argnames=("block", "chunk"))
  filled = jnp.asarray(traj_lib.repeat_last(np.asarray(states), 64))
  for count in (61, 16):
    whole = jax.tree.map(jnp.min, _clearances(jax.tree.map(lambda x: jnp.stack([x] * count), scene), states[:count]))
    np.testing.assert_allclose(np.array(path(scene, filled, count, block=16, chunk=8)), np.array(whole), atol=1e-5)
