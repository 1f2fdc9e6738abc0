"""Analytic SDFs against distances built by construction (points placed at known distances)."""

import jax
import jax.numpy as jnp
import numpy as np

from ptdm_jax import geometry

RNG = np.random.default_rng(0)


def _unit(v):
  return v / np.linalg.norm(v, axis=-1, keepdims=True)


def _yaw(a):
  c, s = np.cos(a), np.sin(a)
  return np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])


def test_box_sdf_outside_and_inside():
  with jax.enable_x64(True):
    center, size, yaw = np.array([0.4, -1.0, 0.5]), np.array([0.6, 0.3, 1.0]), 0.7
    half = size / 2
    n = 600
    # Outside: a surface point plus d times a vector of the normal cone there (faces, edges, corners).
    surface = RNG.uniform(-half, half, (n, 3))
    which = RNG.integers(0, 3, (n, 3)) - 1  # -1, 0, +1 per axis: which faces the point sits on
    which[np.all(which == 0, axis=1), 0] = 1
    surface = np.where(which != 0, which * half, surface)
    direction = _unit(np.abs(RNG.normal(size=(n, 3))) * which)
    d = RNG.uniform(0.01, 1.0, n)
    local = surface + direction * d[:, None]
    world = center + local @ _yaw(yaw).T
    got = jax.vmap(geometry.box_sdf, (0, None, None, None))(world, center, size, yaw)
    np.testing.assert_allclose(got, d, atol=1e-5)
    # Inside: minus the distance to the nearest of the six face planes.
    local_in = RNG.uniform(-half * 0.999, half * 0.999, (n, 3))
    expected_in = -np.min(np.concatenate([half - local_in, local_in + half], axis=1), axis=1)
    got_in = jax.vmap(geometry.box_sdf, (0, None, None, None))(center + local_in @ _yaw(yaw).T, center, size, yaw)
    np.testing.assert_allclose(got_in, expected_in, atol=1e-5)
    # The planar rectangle agrees with the box's footprint.
    xy = RNG.uniform(-2, 2, (n, 2)) + center[:2]
    rect = jax.vmap(geometry.rect_sdf, (0, None, None, None))(xy, center[:2], size[:2], yaw)
    box_mid = jax.vmap(geometry.box_sdf, (0, None, None, None))(
        np.concatenate([xy, np.full((n, 1), center[2])], 1), center, size, yaw)
    np.testing.assert_allclose(rect, box_mid, atol=1e-6)


def test_sphere_sdf():
  with jax.enable_x64(True):
    center, radius = np.array([1.0, 2.0, 0.8]), 0.4
    d = RNG.uniform(-0.39, 1.0, 500)
    points = center + _unit(RNG.normal(size=(500, 3))) * (radius + d)[:, None]
    got = jax.vmap(geometry.sphere_sdf, (0, None, None))(points, center, radius)
    np.testing.assert_allclose(got, d, atol=1e-5)


def test_tilted_cylinder_sdf_in_every_region():
  with jax.enable_x64(True):
    center, radius, height = np.array([-1.0, 0.5, 0.8]), 0.25, 2.0
    axis = _unit(np.array([0.5, -0.3, 0.8]))
    helper = np.array([1.0, 0.0, 0.0])
    u = _unit(np.cross(axis, helper))
    v = np.cross(axis, u)
    n = 400
    phi = RNG.uniform(0, 2 * np.pi, n)
    radial = np.cos(phi)[:, None] * u + np.sin(phi)[:, None] * v
    sign = np.where(RNG.uniform(size=n) < 0.5, -1.0, 1.0)[:, None]
    d = RNG.uniform(0.01, 1.0, n)
    # Side region: on the mantle, pushed out radially.
    h = RNG.uniform(-height / 2, height / 2, n)[:, None]
    side = center + axis * h + radial * (radius + d)[:, None]
    # Cap region: over a cap, pushed out along the axis.
    rho = RNG.uniform(0, radius, n)[:, None]
    cap = center + sign * axis * (height / 2 + d[:, None]) + radial * rho
    # Rim region: off the circular edge, in a direction between radial and axial.
    psi = RNG.uniform(0, np.pi / 2, n)[:, None]
    rim = (center + sign * axis * height / 2 + radial * radius
           + d[:, None] * (np.cos(psi) * radial + np.sin(psi) * sign * axis))
    f = jax.vmap(geometry.cylinder_sdf, (0, None, None, None, None))
    for points in (side, cap, rim):
      np.testing.assert_allclose(f(points, center, axis, radius, height), d, atol=1e-5)
    # Inside: minus the smaller of the radial and axial depths.
    rho_in = RNG.uniform(0, radius * 0.999, n)
    h_in = RNG.uniform(-height / 2 * 0.999, height / 2 * 0.999, n)
    inside = center + axis * h_in[:, None] + radial * rho_in[:, None]
    expected = -np.minimum(radius - rho_in, height / 2 - np.abs(h_in))
    np.testing.assert_allclose(f(inside, center, axis, radius, height), expected, atol=1e-5)


def test_gradients_finite_at_degenerate_points():
  # The centre of a sphere, a cylinder's axis and a box's centre make naive norms divide by zero.
  center = jnp.array([0.0, 0.0, 0.5])
  axis = jnp.array([0.0, 0.0, 1.0])
  grads = [
      jax.grad(geometry.sphere_sdf)(center, center, 0.3),
      jax.grad(geometry.cylinder_sdf)(center, center, axis, 0.25, 1.0),
      jax.grad(geometry.cylinder_sdf)(center + jnp.array([0.0, 0.0, 2.0]), center, axis, 0.25, 1.0),
      jax.grad(geometry.box_sdf)(center, center, jnp.ones(3), 0.3),
  ]
  for g in grads:
    assert np.all(np.isfinite(g))


def test_surface_samples_lie_on_the_surface():
  keys = jax.random.split(jax.random.key(0), 2000)
  center, size, yaw = jnp.array([0.0, 1.0, 0.4]), jnp.array([0.8, 0.3, 0.5]), 0.4
  box_points = jax.vmap(geometry.sample_box_surface, (0, None, None, None))(keys, center, size, yaw)
  box_d = jax.vmap(geometry.box_sdf, (0, None, None, None))(box_points, center, size, yaw)
  assert np.max(np.abs(box_d)) < 1e-5
  axis = jnp.array([0.6, 0.0, 0.8])
  cyl_points = jax.vmap(geometry.sample_cylinder_surface, (0, None, None, None, None))(keys, center, axis, 0.25, 1.5)
  cyl_d = jax.vmap(geometry.cylinder_sdf, (0, None, None, None, None))(cyl_points, center, axis, 0.25, 1.5)
  assert np.max(np.abs(cyl_d)) < 1e-5
  # Uniform over area: the share of points on the caps matches their share of the area.
  along = np.abs((cyl_points - center) @ np.asarray(axis))
  cap_share = np.mean(along > 0.75 - 1e-4)
  expected = 2 * np.pi * 0.25**2 / (2 * np.pi * 0.25 * (0.25 + 1.5))
  assert abs(cap_share - expected) < 0.03
  # Faces: the share of points on the two largest faces (x-y faces? here 0.8 x 0.5) matches area.
  local = (box_points - center) @ geometry.yaw_matrix(yaw)
  on_y_faces = np.mean(np.abs(np.abs(local[:, 1]) - 0.15) < 1e-5)
  expected_y = 2 * 0.8 * 0.5 / float(geometry.box_area(size))
  assert abs(on_y_faces - expected_y) < 0.03
