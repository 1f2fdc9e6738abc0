"""Exact signed distance and uniform surface sampling of the scene primitives, for one point.

Sign convention everywhere: positive outside an obstacle, negative inside, in metres.
Gradients are finite everywhere (norms are guarded at zero), so these are safe inside optimisers.
"""

from __future__ import annotations

import functools

import jax
import jax.numpy as jnp

# The planner's geometric float32 products (distances, frames, trajectory samples, the optimiser's dot products, the
# referee's) run in full float32; the network's are left at JAX's default. At that default an NVIDIA GPU may round
# a product's inputs to TF32 (10-bit mantissa: ~2 mm at 5 m), which made the optimiser's plans 7-11 % longer on an
# H200 than on a CPU, with fewer solved, as rounding those inputs on a CPU reproduced (results/tf32_s41). A CPU
# computes them in full float32 either way.
EXACT = jax.lax.Precision.HIGHEST
dot = functools.partial(jnp.dot, precision=EXACT)
matmul = functools.partial(jnp.matmul, precision=EXACT)


def safe_norm(v: jax.Array, axis: int = -1) -> jax.Array:
  """Euclidean norm whose gradient at the zero vector is zero instead of NaN."""
  squared = jnp.sum(v * v, axis=axis)
  positive = squared > 0.0
  return jnp.where(positive, jnp.sqrt(jnp.where(positive, squared, 1.0)), 0.0)


def yaw_matrix(yaw: jax.Array) -> jax.Array:
  """3x3 rotation about +z."""
  c, s = jnp.cos(yaw), jnp.sin(yaw)
  zero, one = jnp.zeros_like(c), jnp.ones_like(c)
  return jnp.array([[c, -s, zero], [s, c, zero], [zero, zero, one]])


def box_sdf(point: jax.Array, center: jax.Array, size: jax.Array, yaw: jax.Array) -> jax.Array:
  """Signed distance from `point` to a box of full edge lengths `size`, rotated by `yaw` about +z."""
  local = matmul(yaw_matrix(yaw).T, point - center)
  q = jnp.abs(local) - 0.5 * size
  outside = safe_norm(jnp.maximum(q, 0.0))
  inside = jnp.minimum(jnp.max(q), 0.0)
  return outside + inside


def rect_sdf(point_xy: jax.Array, center_xy: jax.Array, size_xy: jax.Array, yaw: jax.Array) -> jax.Array:
  """Signed distance in the plane from `point_xy` to a rectangle rotated by `yaw`."""
  c, s = jnp.cos(yaw), jnp.sin(yaw)
  d = point_xy - center_xy
  local = jnp.array([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
  q = jnp.abs(local) - 0.5 * size_xy
  return safe_norm(jnp.maximum(q, 0.0)) + jnp.minimum(jnp.max(q), 0.0)


def sphere_sdf(point: jax.Array, center: jax.Array, radius: jax.Array) -> jax.Array:
  """Signed distance from `point` to a ball."""
  return safe_norm(point - center) - radius


def cylinder_sdf(point: jax.Array, center: jax.Array, axis: jax.Array, radius: jax.Array,
                 height: jax.Array) -> jax.Array:
  """Signed distance to a finite capped cylinder: `center` is its middle, `axis` a unit vector, `height` full."""
  d = point - center
  along = dot(d, axis)
  radial = safe_norm(d - along * axis)
  q = jnp.array([radial - radius, jnp.abs(along) - 0.5 * height])
  return safe_norm(jnp.maximum(q, 0.0)) + jnp.minimum(jnp.max(q), 0.0)


def box_area(size: jax.Array) -> jax.Array:
  sx, sy, sz = size[0], size[1], size[2]
  return 2.0 * (sx * sy + sy * sz + sx * sz)


def sphere_area(radius: jax.Array) -> jax.Array:
  return 4.0 * jnp.pi * radius**2


def cylinder_area(radius: jax.Array, height: jax.Array) -> jax.Array:
  return 2.0 * jnp.pi * radius * (radius + height)


def orthonormal_basis(axis: jax.Array) -> tuple[jax.Array, jax.Array]:
  """Two unit vectors perpendicular to the unit vector `axis` and to each other."""
  helper = jnp.where(jnp.abs(axis[2]) < 0.9, jnp.array([0.0, 0.0, 1.0]), jnp.array([1.0, 0.0, 0.0]))
  u = jnp.cross(axis, helper)
  u = u / safe_norm(u)
  return u, jnp.cross(axis, u)


def sample_box_surface(key: jax.Array, center: jax.Array, size: jax.Array, yaw: jax.Array) -> jax.Array:
  """One point uniform on the surface of a yawed box."""
  k_face, k_uv = jax.random.split(key)
  sx, sy, sz = size[0], size[1], size[2]
  face_areas = jnp.array([sy * sz, sx * sz, sx * sy])
  axis = jax.random.categorical(k_face, jnp.log(face_areas + 1e-12))
  uvw = jax.random.uniform(k_uv, (3,), minval=-0.5, maxval=0.5)
  sign = jnp.where(uvw[0] > 0.0, 0.5, -0.5)  # the first uniform also picks the face's side
  local = jnp.where(jnp.arange(3) == axis, sign, _fresh_in_plane(uvw, axis)) * size
  return center + matmul(yaw_matrix(yaw), local)


def _fresh_in_plane(uvw: jax.Array, axis: jax.Array) -> jax.Array:
  # uvw[0] decided the side; the two in-face coordinates use uvw[1], uvw[2] placed on the free axes.
  free_first = jnp.where(axis == 0, 1, 0)
  free_second = jnp.where(axis == 2, 1, 2)
  out = jnp.zeros(3)
  return out.at[free_first].set(uvw[1]).at[free_second].set(uvw[2])


def sample_sphere_surface(key: jax.Array, center: jax.Array, radius: jax.Array) -> jax.Array:
  """One point uniform on a sphere."""
  direction = jax.random.normal(key, (3,))
  return center + radius * direction / safe_norm(direction)


def sample_cylinder_surface(key: jax.Array, center: jax.Array, axis: jax.Array, radius: jax.Array,
                            height: jax.Array) -> jax.Array:
  """One point uniform on a capped cylinder's surface (side and both caps)."""
  k_part, k_angle, k_t = jax.random.split(key, 3)
  side_area = 2.0 * jnp.pi * radius * height
  cap_area = 2.0 * jnp.pi * radius**2
  on_side = jax.random.uniform(k_part) * (side_area + cap_area) < side_area
  angle = jax.random.uniform(k_angle, minval=0.0, maxval=2.0 * jnp.pi)
  t = jax.random.uniform(k_t)
  u, v = orthonormal_basis(axis)
  radial_dir = jnp.cos(angle) * u + jnp.sin(angle) * v
  # Side: t sets the height along the axis. Caps: t sets the radius (sqrt for uniform area); the
  # angle's half picks the cap, and doubling the angle keeps it uniform within each half.
  side_point = center + radial_dir * radius + axis * (t - 0.5) * height
  cap_sign = jnp.where(angle < jnp.pi, 0.5, -0.5)
  cap_angle = 2.0 * angle
  cap_dir = jnp.cos(cap_angle) * u + jnp.sin(cap_angle) * v
  cap_point = center + cap_dir * radius * jnp.sqrt(t) + axis * cap_sign * height
  return jnp.where(on_side, side_point, cap_point)
