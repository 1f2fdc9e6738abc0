"""Scene SDF union, grid sampling + trilinear lookup, the planar base field."""

import jax
import jax.numpy as jnp
import numpy as np
from jax.test_util import check_grads

from ptdm_jax import geometry, sdf
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib


def _scene():
  return scene_lib.make_scene(
      boxes=scene_lib.room_walls() + [((1.0, 0.0, 0.5), (0.5, 0.7, 1.0), 0.3),  # grounded
                                      ((-1.5, 2.0, 0.9), (0.4, 0.4, 0.4), 1.0)],  # floating, above the base
      spheres=[((0.0, -2.0, 1.0), 0.4), ((2.5, 2.5, 0.3), 0.4)],
      cylinders=[((-2.0, -1.0, 0.8), (0.4, 0.0, 1.0), 0.25, 1.9)],
      capacity=(8, 3, 2))


def test_union_is_the_minimum_over_primitives_and_ignores_padding():
  scene = _scene()
  points = jax.random.uniform(jax.random.key(0), (300, 3), minval=jnp.array([-5, -5, 0.0]),
                              maxval=jnp.array([5, 5, 1.6]))
  got = jax.vmap(scene_lib.scene_sdf, (None, 0))(scene, points)
  nb, ns, nc = scene.counts()
  per_primitive = [jax.vmap(geometry.box_sdf, (0, None, None, None))(points, scene.box_center[i], scene.box_size[i],
                                                                     scene.box_yaw[i]) for i in range(nb)]
  per_primitive += [jax.vmap(geometry.sphere_sdf, (0, None, None))(points, scene.sphere_center[i],
                                                                   scene.sphere_radius[i]) for i in range(ns)]
  per_primitive += [jax.vmap(geometry.cylinder_sdf, (0, None, None, None, None))(
      points, scene.cylinder_center[i], scene.cylinder_axis[i], scene.cylinder_radius[i],
      scene.cylinder_height[i]) for i in range(nc)]
  np.testing.assert_allclose(got, np.min(np.stack(per_primitive), axis=0), atol=1e-6)
  # Positive outside: the room's middle region far from everything is positive, a box centre negative.
  assert scene_lib.scene_sdf(scene, jnp.array([3.0, -3.0, 1.3])) > 0
  assert scene_lib.scene_sdf(scene, jnp.array([1.0, 0.0, 0.5])) < 0
  empty = scene_lib.make_scene()
  assert float(scene_lib.scene_sdf(empty, jnp.zeros(3))) == scene_lib.FAR


def test_grid_lookup_within_half_a_voxel_diagonal():
  scene = _scene()
  grid = jax.jit(sdf.build_sdf_grid)(scene)
  assert grid.values.shape == sdf.DEFAULT_SHAPE
  lo = np.asarray(scene.bounds_min) + 0.05
  hi = np.asarray(scene.bounds_max) - 0.05
  points = jax.random.uniform(jax.random.key(1), (5000, 3), minval=lo, maxval=hi)
  exact = jax.vmap(scene_lib.scene_sdf, (None, 0))(scene, points)
  looked_up = sdf.lookup_many(grid, points)
  half_diagonal = 0.5 * np.sqrt(3) * sdf.DEFAULT_RESOLUTION
  assert np.max(np.abs(looked_up - exact)) <= half_diagonal
  # At cell centres the lookup returns the stored value.
  centres = sdf.cell_centres(scene.bounds_min, sdf.DEFAULT_SHAPE, sdf.DEFAULT_RESOLUTION)
  np.testing.assert_allclose(sdf.lookup(grid, centres[10, 20, 5]), grid.values[10, 20, 5], atol=1e-5)


def test_lookup_derivatives_match_finite_differences_in_both_modes():
  """The lookup's own derivative rule (value and slope from the same corners) against finite differences, forward
  and reverse, in the point and in the grid's values; inside cells, where multilinear interpolation is smooth."""
  grid = sdf.build_sdf_grid(_scene())
  base = sdf.build_base_grid(_scene())
  for g, point in ((grid, jnp.array([1.03, -0.84, 0.47])), (base, jnp.array([-1.46, 2.13]))):
    check_grads(lambda p: sdf.lookup(g, p), (point,), order=1, modes=("fwd", "rev"), eps=1e-3, atol=1e-2, rtol=1e-2)
    # Linear in the values: the gradient there holds the interpolation weights, which sum to one.
    weights = jax.grad(lambda v: sdf.lookup(g.replace(values=v), point))(g.values)
    assert np.count_nonzero(weights) == 2 ** point.shape[0]
    np.testing.assert_allclose(float(jnp.sum(weights)), 1.0, atol=1e-6)


def test_lookup_gradient_is_finite_and_points_away_from_obstacles():
  grid = sdf.build_sdf_grid(_scene())
  point = jnp.array([1.0, -0.8, 0.5])  # just beside the grounded box, on its -y side
  g = jax.grad(sdf.lookup, argnums=1)(grid, point)
  assert np.all(np.isfinite(g)) and g[1] < 0
  outside_room = jax.grad(sdf.lookup, argnums=1)(grid, jnp.array([7.0, 7.0, 3.0]))
  assert np.all(np.isfinite(outside_room))


def test_base_field_counts_only_obstacles_the_base_can_hit():
  scene = _scene()
  field = lambda xy: float(scene_lib.base_sdf(scene, jnp.asarray(xy), 0.155))
  # Next to the grounded box the planar field equals the footprint distance.
  expected = float(geometry.rect_sdf(jnp.array([2.0, 0.0]), jnp.array([1.0, 0.0]), jnp.array([0.5, 0.7]), 0.3))
  assert abs(field([2.0, 0.0]) - expected) < 1e-6
  # Under the floating box (bottom at 0.7) the base is free: the field sees neither it nor the high sphere.
  assert field([-1.5, 2.0]) > 1.0
  assert field([0.0, -2.0]) > 1.0
  # The low sphere (centre 0.3, radius 0.4) cuts the slab in a disc of radius sqrt(0.4^2 - 0.145^2).
  disc = np.sqrt(0.4**2 - (0.3 - 0.155) ** 2)
  assert abs(field([2.5 + disc + 0.2, 2.5]) - 0.2) < 1e-5
  # The tilted cylinder: conservative (never above the planar distance at the floor).
  near_cylinder = jnp.array([-1.3, -1.0])
  floor_point = jnp.array([-1.3, -1.0, 0.0])
  assert field(near_cylinder) <= float(scene_lib.scene_sdf(scene, floor_point)) + 1e-6
  grid = sdf.build_base_grid(scene)
  assert grid.values.shape == sdf.DEFAULT_SHAPE[:2]
  np.testing.assert_allclose(sdf.lookup(grid, jnp.array([2.05, 0.05])), field([2.05, 0.05]), atol=1e-5)


def test_base_grid_equals_the_planar_field_at_the_cell_centres():
  """The grid's column-split construction against `scene.base_sdf` evaluated point by point (every 7th centre), on
  a scene of each family (tilted cylinders, low spheres, floating boxes), also at the arm column's slab height."""
  from envgen import families
  planar = jax.jit(sdf._planar_grid, static_argnums=(2, 3, 4))
  for seed, family in enumerate(("cuboids", "mixed", "indoor")):
    scene = jax.jit(families.generate, static_argnums=1)(jax.random.key(seed), families.family_config(family))
    grid = jax.jit(sdf.build_base_grid)(scene)
    centres = sdf.cell_centres(scene.bounds_min[:2], grid.values.shape, sdf.DEFAULT_RESOLUTION).reshape(-1, 2)[::7]
    for slab, values in ((robot_lib.DDMOMA.base_height, grid.values),
                         (robot_lib.DDMOMA.column_top, planar(scene, scene.bounds_min[:2], grid.values.shape,
                                                              sdf.DEFAULT_RESOLUTION, robot_lib.DDMOMA.column_top))):
      exact = jax.jit(jax.vmap(scene_lib.base_sdf, (None, 0, None)), static_argnums=2)(scene, centres, slab)
      np.testing.assert_allclose(values.reshape(-1)[::7], exact, atol=1e-5, err_msg=f"{family} at slab {slab}")


def test_passage_grid_blocks_the_way_under_the_arm_column():
  # A box floating between the base's top (0.155 m) and the arm column's (0.49 m) clears the base cylinder but not
  # the spheres that no joint can move: the passage grid must not let the base under it, while the base grid (the
  # base cylinder alone) does. One above the column may be driven under.
  spec = robot_lib.DDMOMA
  low, high = (0.3, 0.6)
  scene = scene_lib.make_scene(boxes=[((-1.0, 0.0, low + 0.2), (0.6, 0.6, 0.4), 0.0),
                                      ((1.5, 0.0, high + 0.2), (0.6, 0.6, 0.4), 0.0),
                                      ((0.0, -2.5, 0.5), (1.0, 0.5, 1.0), 0.0)])  # grounded
  base = sdf.build_base_grid(scene)
  grid = sdf.passage_grid(base, scene)
  under_low, under_high = jnp.array([-1.0, 0.0]), jnp.array([1.5, 0.0])
  assert float(sdf.lookup(base, under_low)) > 1.0
  assert float(sdf.lookup(grid, under_low)) < spec.base_radius
  assert float(sdf.lookup(grid, under_high)) > spec.base_radius
  # Independent check: with the base under the low box, the column spheres hit it at any yaw and joints.
  joints = jax.random.uniform(jax.random.key(1), (64, 8), minval=-1.0, maxval=1.0)
  states = jnp.concatenate([jnp.broadcast_to(under_low, (64, 2)), np.pi * joints[:, :1],
                            joints[:, 1:] * jnp.asarray(spec.joint_limits)], 1)
  centres = jax.vmap(robot_lib.sphere_centres)(states)[:, :3]
  clearance = jax.vmap(jax.vmap(scene_lib.scene_sdf, (None, 0)), (None, 0))(scene, centres)
  assert np.all(np.min(np.asarray(clearance) - np.asarray(robot_lib.sphere_radii())[:3], axis=1) < 0)
  # Next to the grounded box, with the column clear, the field is the footprint distance as before (0.65 m).
  np.testing.assert_allclose(sdf.lookup(grid, jnp.array([0.05, -1.6])), 0.65, atol=1e-5)


def test_batched_grids_match_single():
  scenes = scene_lib.stack_scenes([_scene(), _scene().replace(box_yaw=_scene().box_yaw + 0.5)])
  batched = jax.jit(jax.vmap(sdf.build_sdf_grid))(scenes)
  single = sdf.build_sdf_grid(scene_lib.index_scene(scenes, 1))
  np.testing.assert_allclose(batched.values[1], single.values, atol=1e-6)
  assert not np.allclose(batched.values[0], batched.values[1])


def test_grid_values_are_the_exact_sdf_at_cell_centres():
  # The grid combines column and layer terms per primitive; the exact SDF is evaluated point by point.
  scene = _scene().replace(cylinder_axis=jnp.array([[0.6, 0.0, 0.8], [0.0, 0.0, 1.0]]))  # a tilted cylinder
  shape, resolution = (20, 20, 8), 0.5
  grid = sdf.build_sdf_grid(scene, shape, resolution)
  centres = sdf.cell_centres(scene.bounds_min, shape, resolution).reshape(-1, 3)
  exact = jax.vmap(scene_lib.scene_sdf, (None, 0))(scene, centres).reshape(shape)
  np.testing.assert_allclose(grid.values, exact, atol=2e-6)
  np.testing.assert_allclose(grid.origin, np.asarray(scene.bounds_min) + 0.25)
