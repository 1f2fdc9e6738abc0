"""Scene families: determinism, fixed capacities, the reference rules per family, indoor navigability."""

import dataclasses
import math

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from envgen import families, indoor, placement, problems
from ptdm_jax import geodesic, geometry
from ptdm_jax import scene as scene_lib

# Every test module uses batches of this size so the compiled generators are shared.
BATCH = 4
WALL_INNER = 4.95  # the room walls' inner faces (|x|, |y|)


def _keys(seed: int):
  return jax.random.split(jax.random.key(seed), BATCH)


@pytest.fixture(scope="module")
def scenes():
  return {name: families.generate_batch(_keys(0), families.family_config(name)) for name in families.FAMILIES}


def _leaves_equal(a, b):
  return all(x.dtype == y.dtype and np.array_equal(np.asarray(x), np.asarray(y))
             for x, y in zip(jax.tree.leaves(a), jax.tree.leaves(b)))


def _one(batch, i):
  return jax.tree.map(lambda x: np.asarray(x[i]), batch)


def test_registry_lists_valid_names_and_configs_round_trip():
  assert families.FAMILIES == ("cuboids", "indoor", "mixed")
  with pytest.raises(ValueError, match="cuboids, indoor, mixed"):
    families.family_config("replica")
  for name in families.FAMILIES:
    config = families.family_config(name)
    assert config.name == name
    as_dict = families.to_config_dict(config)
    assert families.from_config_dict(as_dict) == config
    as_dict.num_candidates = 3
    assert families.from_config_dict(as_dict).num_candidates == 3


@pytest.mark.parametrize("name", families.FAMILIES)
def test_a_room_larger_than_the_grids_is_refused(name):
  """The planners' grids have a fixed shape: a family config with larger bounds must fail, not be cut off."""
  config = dataclasses.replace(families.family_config(name), bounds_max=(7.0, 5.0, 1.6))
  with pytest.raises(ValueError, match=r"spans \[12.0, 10.0, 1.6\] m"):
    families.generate(jax.random.key(0), config)


def test_numeric_knobs_are_traced_and_counts_static():
  """Changing a range reuses the compiled generator; it still takes effect."""
  config = families.family_config("mixed")
  keys = _keys(0)
  families.generate_batch(keys, config)
  before = families.generate_batch._cache_size()
  variant = dataclasses.replace(config, sphere_radius=0.3, max_tilt=0.1)
  scene = families.generate_batch(keys, variant)
  assert families.generate_batch._cache_size() == before
  np.testing.assert_allclose(scene.sphere_radius, 0.3)
  assert float(jnp.min(scene.cylinder_axis[..., 2])) >= math.cos(0.1) - 1e-6


@pytest.mark.parametrize("name", families.FAMILIES)
def test_same_seed_is_bit_identical_and_seeds_differ(scenes, name):
  config = families.family_config(name)
  again = families.generate_batch(_keys(0), config)
  assert _leaves_equal(scenes[name], again)
  other = families.generate_batch(_keys(1), config)
  assert not np.array_equal(np.asarray(other.box_center), np.asarray(scenes[name].box_center))
  # Within a batch, different keys give different scenes.
  assert not np.array_equal(np.asarray(again.box_center[0]), np.asarray(again.box_center[1]))


@pytest.mark.parametrize("name, capacity", [("cuboids", (54, 1, 1)), ("mixed", (14, 10, 25)),
                                            ("indoor", indoor.capacity(indoor.IndoorConfig()))])
def test_capacities_are_fixed_and_walls_come_first(scenes, name, capacity):
  batch = scenes[name]
  assert batch.capacity == capacity
  assert batch.box_center.shape == (BATCH, capacity[0], 3) and batch.cylinder_axis.shape == (BATCH, capacity[2], 3)
  walls = scene_lib.room_walls()
  np.testing.assert_array_equal(batch.box_center[:, :4], np.broadcast_to(np.float32([w[0] for w in walls]),
                                                                         (BATCH, 4, 3)))
  np.testing.assert_array_equal(batch.box_size[:, :4], np.broadcast_to(np.float32([w[1] for w in walls]),
                                                                       (BATCH, 4, 3)))
  assert np.all(batch.box_mask[:, :4])
  # Canonical form: real primitives first, padding zeroed.
  for mask in (batch.box_mask, batch.sphere_mask, batch.cylinder_mask):
    mask = np.asarray(mask)
    assert np.all(np.diff(mask.astype(int), axis=1) <= 0)
  assert np.all(np.asarray(batch.box_size)[~np.asarray(batch.box_mask)] == 0.0)


def _corners(center, size, yaw):
  """(4, 2) counter-clockwise footprint corners."""
  c, s = math.cos(yaw), math.sin(yaw)
  local = np.array([[-1, -1], [1, -1], [1, 1], [-1, 1]]) * 0.5 * np.asarray(size[:2], np.float64)
  return local @ np.array([[c, s], [-s, c]]) + np.asarray(center[:2], np.float64)


def _clip(subject, clip):
  """Sutherland-Hodgman: the part of convex polygon `subject` inside convex CCW polygon `clip`."""
  out = list(subject)
  for i in range(len(clip)):
    a, b = clip[i], clip[(i + 1) % len(clip)]
    side = lambda p: (b[0] - a[0]) * (p[1] - a[1]) - (b[1] - a[1]) * (p[0] - a[0])
    points, out = out, []
    for j in range(len(points)):
      p, q = points[j], points[(j + 1) % len(points)]
      sp, sq = side(p), side(q)
      if sp >= 0:
        out.append(p)
      if sp * sq < 0:
        out.append(p + (q - p) * (sp / (sp - sq)))
    if not out:
      return []
  return out


def _area(polygon):
  if len(polygon) < 3:
    return 0.0
  p = np.asarray(polygon)
  return 0.5 * abs(np.dot(p[:, 0], np.roll(p[:, 1], -1)) - np.dot(p[:, 1], np.roll(p[:, 0], -1)))


def _boxes(scene):
  m = scene.box_mask
  return scene.box_center[m], scene.box_size[m], scene.box_yaw[m]


@pytest.mark.parametrize("name", ["cuboids", "mixed"])
def test_cuboids_never_overlap(scenes, name):
  """Exact pairwise check by polygon clipping (independent of the generator's separating-axis test)."""
  for i in range(BATCH):
    centers, sizes, yaws = _boxes(_one(scenes[name], i))
    corners = [_corners(c, s, y) for c, s, y in zip(centers, sizes, yaws)]
    radius = 0.5 * np.linalg.norm(sizes[:, :2], axis=1)
    z0, z1 = centers[:, 2] - 0.5 * sizes[:, 2], centers[:, 2] + 0.5 * sizes[:, 2]
    for a in range(4, len(centers)):  # the walls (0..3) are checked by the bounds test
      for b in range(4, a):
        if np.linalg.norm(centers[a, :2] - centers[b, :2]) > radius[a] + radius[b]:
          continue
        if min(z1[a], z1[b]) - max(z0[a], z0[b]) <= 1e-6:
          continue
        assert _area(_clip(corners[a], corners[b])) < 1e-9, (name, i, a, b)


@pytest.mark.parametrize("name, grounded, floating", [("cuboids", 20, 30), ("mixed", 5, 5)])
def test_cuboid_sizes_and_bounds(scenes, name, grounded, floating):
  for i in range(BATCH):
    centers, sizes, yaws = _boxes(_one(scenes[name], i))
    centers, sizes, yaws = centers[4:], sizes[4:], yaws[4:]
    assert len(centers) == grounded + floating  # all placed: the room is far from full
    bottom = centers[:, 2] - 0.5 * sizes[:, 2]
    on_floor = np.abs(bottom) < 1e-6
    assert on_floor.sum() == grounded
    g, f = sizes[on_floor], sizes[~on_floor]
    assert np.all((g[:, :2] >= 0.2) & (g[:, :2] <= 0.8)) and np.all((g[:, 2] >= 0.4) & (g[:, 2] <= 1.5))
    assert np.all((f >= 0.3) & (f <= 0.6))
    assert np.all((bottom[~on_floor] >= 0.4 - 1e-6) & (bottom[~on_floor] <= 0.8 + 1e-6))
    assert np.all(np.abs(yaws) <= math.pi) and np.std(yaws) > 0.5
    corners = np.stack([_corners(c, s, y) for c, s, y in zip(centers, sizes, yaws)])
    assert np.all(np.abs(corners) <= WALL_INNER + 1e-5)
    assert np.all(centers[:, 2] + 0.5 * sizes[:, 2] <= 1.6)


def test_mixed_spheres_and_tilted_cylinders(scenes):
  batch = scenes["mixed"]
  for i in range(BATCH):
    scene = _one(batch, i)
    assert scene.counts() == (14, 10, 25)
    np.testing.assert_allclose(scene.sphere_radius, 0.4)
    assert np.all((scene.sphere_center[:, 2] >= 0.4) & (scene.sphere_center[:, 2] <= 1.6))
    assert np.all(np.abs(scene.sphere_center[:, :2]) <= WALL_INNER - 0.4 + 1e-5)
    np.testing.assert_allclose(scene.cylinder_radius, 0.25)
    axis = scene.cylinder_axis
    np.testing.assert_allclose(np.linalg.norm(axis, axis=1), 1.0, atol=1e-6)
    assert np.all(axis[:, 2] >= math.cos(math.radians(45.0)) - 1e-6)
    assert np.max(np.degrees(np.arccos(axis[:, 2]))) > 20.0  # actually tilted, not all upright
    # Floor to ceiling: the horizontal cross-sections at the floor and at the ceiling are whole
    # ellipses (semi-axes r / cos(tilt) along the tilt, r across it), inside the cylinder and the walls.
    angles = np.linspace(0.0, 2.0 * np.pi, 64, endpoint=False)
    for c, a, r, h in zip(scene.cylinder_center, axis, scene.cylinder_radius, scene.cylinder_height):
      horizontal = a[:2] / max(np.linalg.norm(a[:2]), 1e-9)
      across = np.array([-horizontal[1], horizontal[0]])
      for z in (0.0, 1.6):
        on_axis = c + a * (z - c[2]) / a[2]
        ring = (np.cos(angles)[:, None] * horizontal * r / a[2] + np.sin(angles)[:, None] * across * r) * 0.999
        ring = np.concatenate([on_axis[:2] + ring, np.full((64, 1), z)], axis=1)
        inside = jax.vmap(geometry.cylinder_sdf, (0, None, None, None, None))(jnp.asarray(ring), c, a, r, h)
        assert float(jnp.max(inside)) <= 1e-5
        assert np.all(np.abs(ring[:, :2]) <= WALL_INNER + 1e-5)


@jax.jit
@jax.vmap
def _doorway_paths(key, scene):
  """Per doorway: the base clearance at its middle, whether cells 0.8 m either side are free, and the
  geodesic distance (m) between them."""
  centres, normals, present = indoor.doorways(key, families.family_config("indoor"))
  grid, free = problems.base_free_mask(scene)

  def one(centre, normal):
    a = geodesic.cell_of(grid, centre + 0.8 * normal)
    b = geodesic.cell_of(grid, centre - 0.8 * normal)
    distance = geodesic.geodesic_distance(free, a, grid.resolution)
    return scene_lib.base_sdf(scene, centre, 0.155), free[a[0], a[1]] & free[b[0], b[1]], distance[b[0], b[1]]

  return jax.vmap(one)(centres, normals) + (present,)


@jax.jit
@jax.vmap
def _largest_region_fraction(scene):
  _, free = problems.base_free_mask(scene)
  labels = geodesic.connected_components(free)
  sizes = jnp.zeros(free.size).at[jnp.where(free, labels, 0).reshape(-1)].add(free.reshape(-1))
  return jnp.max(sizes) / jnp.sum(free)


def test_indoor_pieces_lamps_and_walls(scenes):
  batch = scenes["indoor"]
  for i in range(BATCH):
    scene = _one(batch, i)
    nb, ns, nc = scene.counts()
    assert nb >= 4 + 8 and ns >= 1  # walls, some furniture, at least one lamp
    assert np.all(np.abs(scene.box_center[scene.box_mask, :2]) <= 5.0 + 1e-5)
    # Lamps: a shade sphere under a cord that reaches the ceiling.
    m = scene.cylinder_mask
    cords = np.isclose(scene.cylinder_radius[m], indoor.LAMP["cord"])
    tops = scene.cylinder_center[m, 2] + 0.5 * scene.cylinder_height[m]
    np.testing.assert_allclose(tops[cords], 1.6, atol=1e-5)
    assert cords.sum() == ns
    assert np.all(scene.sphere_center[scene.sphere_mask, 2] - scene.sphere_radius[scene.sphere_mask] > 0.155)


def test_indoor_doorways_are_passable(scenes):
  keys = jnp.concatenate([_keys(0), _keys(7)])
  config = families.family_config("indoor")
  batch = jax.tree.map(lambda a, b: jnp.concatenate([a, b]), scenes["indoor"],
                       families.generate_batch(_keys(7), config))
  clearance, ends_free, distance, present = map(np.asarray, _doorway_paths(keys, batch))
  assert present.sum() >= 4  # the keys used do produce doorways
  # The door's middle lies in the wall's gap with room for the base; both sides are free and the
  # shortest path between them goes straight through the doorway (1.6 m), not around.
  assert np.all(clearance[present] >= 0.4)
  assert np.all(ends_free[present])
  assert np.all(distance[present] < 2.0)


def test_indoor_free_space_is_one_region(scenes):
  """Furniture keeps a passage wider than the base: nearly all free cells form one component."""
  assert np.all(np.asarray(_largest_region_fraction(scenes["indoor"])) >= 0.97)


def test_placement_separation_is_exact_for_rectangles():
  sep = placement.rect_separation
  half = jnp.array([0.5, 0.25])
  # Axis-aligned, 0.2 apart along x.
  np.testing.assert_allclose(sep(jnp.zeros(2), half, 0.0, jnp.array([1.2, 0.0]), half, 0.0), 0.2, atol=1e-6)
  # Rotated by 90 deg the second one's half-width along x is 0.25.
  np.testing.assert_allclose(sep(jnp.zeros(2), half, 0.0, jnp.array([1.0, 0.0]), half, jnp.pi / 2), 0.25,
                             atol=1e-6)
  # Overlapping -> negative; a diamond whose tip just misses a square's corner -> positive.
  assert sep(jnp.zeros(2), half, 0.0, jnp.array([0.5, 0.2]), half, 0.7) < 0
  square = jnp.array([0.5, 0.5])
  gap = 0.01
  tip = 0.5 * math.sqrt(2.0)
  assert sep(jnp.zeros(2), square, 0.0, jnp.array([0.5 + tip + gap, 0.0]), square, jnp.pi / 4) > 0
