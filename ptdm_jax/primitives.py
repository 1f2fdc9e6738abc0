"""Motion primitives: the shot frame of a path, per-waypoint standardisation, K-Means and the library.

The shot frame of a task (start, goal) puts the start base at (0, 0) and the goal base at (1, 0): xy are
rotated about the start by -alpha (alpha the direction from start to goal) and divided by the task length
L; headings become theta - alpha (as cos, sin) and joints are divided by their limits. A shot path is
(M, 11) rows `[x, y, cos, sin, q_norm(7)]`, M = 64 waypoints.

The library holds K shot paths: primitive 0 is the straight line, the others are K-Means centroids of the
training paths' base channels `[x, y, cos, sin]`, each carrying its members' mean joints.
"""

from __future__ import annotations

import functools
import zipfile

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from ptdm_jax import data as data_lib
from ptdm_jax import robot as robot_lib

NUM_PRIMITIVES = 32
BASE_DIMS = 4  # [x, y, cos, sin]: the channels primitives are clustered and matched on
MIN_TASK_LENGTH = 1e-6  # m; floor of L so coincident start and goal bases stay finite
FORMAT = "ptdm-primitives/1"


def _task_frame(start: jax.Array, goal: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
  """(cos alpha, sin alpha, L) of a task: direction and floored length from start xy to goal xy."""
  direction = goal[:2] - start[:2]
  alpha = jnp.arctan2(direction[1], direction[0])
  length = jnp.maximum(jnp.sqrt(jnp.sum(direction * direction)), MIN_TASK_LENGTH)
  return jnp.cos(alpha), jnp.sin(alpha), length


def shoot(path: jax.Array, start: jax.Array, goal: jax.Array,
          robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> jax.Array:
  """(M, 10) world states -> (M, 11) shot-frame rows `[x, y, cos, sin, q_norm]` of the task (start, goal)."""
  c, s, length = _task_frame(start, goal)
  rel = path[:, :2] - start[:2]
  x = (c * rel[:, 0] + s * rel[:, 1]) / length
  y = (-s * rel[:, 0] + c * rel[:, 1]) / length
  heading = path[:, 2]
  cos_h = jnp.cos(heading) * c + jnp.sin(heading) * s  # cos(theta - alpha)
  sin_h = jnp.sin(heading) * c - jnp.cos(heading) * s  # sin(theta - alpha)
  base = jnp.stack([x, y, cos_h, sin_h], axis=1)
  return jnp.concatenate([base, robot_lib.normalise_joints(path[:, 3:], robot)], axis=1)


def unshoot(path_shot: jax.Array, start: jax.Array, goal: jax.Array,
            robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> jax.Array:
  """(M, 11) shot-frame rows -> (M, 10) world states; inverse of `shoot`, theta in (-pi, pi].

  The (cos, sin) columns need not be unit length: the heading is their atan2, rotated back by alpha.
  """
  c, s, length = _task_frame(start, goal)
  x = start[0] + length * (c * path_shot[:, 0] - s * path_shot[:, 1])
  y = start[1] + length * (s * path_shot[:, 0] + c * path_shot[:, 1])
  cos_h, sin_h = path_shot[:, 2], path_shot[:, 3]
  heading = jnp.arctan2(sin_h * c + cos_h * s, cos_h * c - sin_h * s)
  return jnp.concatenate([jnp.stack([x, y, heading], axis=1),
                          robot_lib.denormalise_joints(path_shot[:, 4:], robot)], axis=1)


@struct.dataclass
class Normaliser:
  """Per-waypoint, per-dimension statistics of shot paths."""

  mean: jax.Array  # (M, 11)
  std: jax.Array  # (M, 11), >= the fit's min_std


def fit_normaliser(shot_paths: jax.Array, min_std: float = 1e-3) -> Normaliser:
  """Mean and std over the N axis of (N, M, 11) shot paths; std floored at `min_std` (constant rows)."""
  mean = jnp.mean(shot_paths, axis=0)
  std = jnp.sqrt(jnp.mean(jnp.square(shot_paths - mean), axis=0))
  return Normaliser(mean=mean, std=jnp.maximum(std, min_std))


def standardise(normaliser: Normaliser, x: jax.Array) -> jax.Array:
  """(..., M, 11) shot paths -> zero-mean, unit-std coordinates."""
  return (x - normaliser.mean) / normaliser.std


def unstandardise(normaliser: Normaliser, x: jax.Array) -> jax.Array:
  """Inverse of `standardise`, (..., M, 11)."""
  return x * normaliser.std + normaliser.mean


def _squared_distances(points: jax.Array, centroids: jax.Array) -> jax.Array:
  """(N, k) squared Euclidean distances via one matmul, without an (N, k, D) tensor."""
  cross = jnp.matmul(points, centroids.T, precision=jax.lax.Precision.HIGHEST)
  d2 = jnp.sum(points * points, axis=1)[:, None] - 2.0 * cross + jnp.sum(centroids * centroids, axis=1)[None]
  return jnp.maximum(d2, 0.0)


def _kmeans_plus_plus(key: jax.Array, data: jax.Array, num_clusters: int) -> jax.Array:
  """(k, D) seeds: the first uniform, each next one drawn with probability ~ squared distance to the seeds."""
  num_points = data.shape[0]
  keys = jax.random.split(key, num_clusters)
  first = data[jax.random.randint(keys[0], (), 0, num_points)]
  centroids = jnp.zeros((num_clusters, data.shape[1]), data.dtype).at[0].set(first)
  nearest = jnp.sum(jnp.square(data - first), axis=1)

  def step(i, carry):
    centroids, nearest = carry
    # All points on a seed (duplicates): draw uniformly instead of from an all -inf distribution.
    logits = jnp.where(jnp.sum(nearest) > 0.0, jnp.log(nearest), 0.0)
    chosen = data[jax.random.categorical(keys[i], logits)]
    return centroids.at[i].set(chosen), jnp.minimum(nearest, jnp.sum(jnp.square(data - chosen), axis=1))

  centroids, _ = jax.lax.fori_loop(1, num_clusters, step, (centroids, nearest))
  return centroids


def _nearest_centroid(data: jax.Array, centroids: jax.Array) -> tuple[jax.Array, jax.Array]:
  """(labels (N,) int32, squared distance to that centroid (N,))."""
  d2 = _squared_distances(data, centroids)
  labels = jnp.argmin(d2, axis=1).astype(jnp.int32)
  return labels, jnp.take_along_axis(d2, labels[:, None], axis=1)[:, 0]


@functools.partial(jax.jit, static_argnames=("num_clusters", "num_iters"))
def kmeans(key: jax.Array, data: jax.Array, num_clusters: int, num_iters: int = 50) -> jax.Array:
  """(k, D) centroids of (N, D) data, N >= k: k-means++ seeding, then `num_iters` Lloyd iterations.

  A cluster left empty is re-seeded at the point farthest from the centroid it is assigned to (the j-th
  empty cluster takes the j-th farthest point, so they stay distinct). The data are centred first so the
  matmul distances keep their precision.
  """
  if data.shape[0] < num_clusters:
    raise ValueError(f"kmeans: {data.shape[0]} points for {num_clusters} clusters")
  offset = jnp.mean(data, axis=0)
  centred = data - offset

  def lloyd(_, centroids):
    labels, d2 = _nearest_centroid(centred, centroids)
    sums = jax.ops.segment_sum(centred, labels, num_segments=num_clusters)
    counts = jax.ops.segment_sum(jnp.ones_like(d2), labels, num_segments=num_clusters)
    means = sums / jnp.maximum(counts, 1.0)[:, None]
    empty = counts == 0
    _, farthest = jax.lax.top_k(d2, num_clusters)
    rank = jnp.cumsum(empty) - 1
    reseeded = centred[farthest[jnp.clip(rank, 0, num_clusters - 1)]]
    return jnp.where(empty[:, None], reseeded, means)

  centroids = jax.lax.fori_loop(0, num_iters, lloyd, _kmeans_plus_plus(key, centred, num_clusters))
  return centroids + offset


@struct.dataclass
class PrimitiveLibrary:
  """K primitive paths in the shot frame (not standardised); index 0 is the straight line."""

  paths: jax.Array  # (K, M, 11)


def straight_line(mean_joints: jax.Array) -> jax.Array:
  """(M, 11) shot path from (0, 0) to (1, 0) heading +x, with the given (M, 7) normalised joints."""
  num = mean_joints.shape[0]
  x = jnp.linspace(0.0, 1.0, num, dtype=mean_joints.dtype)
  zeros, ones = jnp.zeros_like(x), jnp.ones_like(x)
  return jnp.concatenate([jnp.stack([x, zeros, ones, zeros], axis=1), mean_joints], axis=1)


@functools.partial(jax.jit, static_argnames=("num_primitives", "num_iters"))
def build_library(key: jax.Array, shot_paths: jax.Array, num_primitives: int = NUM_PRIMITIVES,
                  num_iters: int = 50) -> PrimitiveLibrary:
  """Library of (N, M, 11) shot paths: the straight line, then K-Means centroids of the base channels.

  The `num_primitives - 1` centroids cluster the flattened (M * 4) `[x, y, cos, sin]` channels; each takes
  the mean joints of its members, or the data's mean joints if it has none.
  """
  num, num_waypoints = shot_paths.shape[:2]
  base = shot_paths[:, :, :BASE_DIMS].reshape(num, -1)
  joints = shot_paths[:, :, BASE_DIMS:].reshape(num, -1)
  num_clusters = num_primitives - 1
  centroids = kmeans(key, base, num_clusters, num_iters)
  labels, _ = _nearest_centroid(base, centroids)
  counts = jax.ops.segment_sum(jnp.ones(num, joints.dtype), labels, num_segments=num_clusters)
  member_joints = (jax.ops.segment_sum(joints, labels, num_segments=num_clusters)
                   / jnp.maximum(counts, 1.0)[:, None])
  mean_joints = jnp.mean(joints, axis=0)
  cluster_joints = jnp.where((counts > 0)[:, None], member_joints, mean_joints[None])
  clustered = jnp.concatenate([centroids.reshape(num_clusters, num_waypoints, BASE_DIMS),
                               cluster_joints.reshape(num_clusters, num_waypoints, -1)], axis=2)
  line = straight_line(mean_joints.reshape(num_waypoints, -1))
  return PrimitiveLibrary(paths=jnp.concatenate([line[None], clustered]))


def primitive_distances(library: PrimitiveLibrary, shot_path: jax.Array) -> jax.Array:
  """(K,) mean over waypoints of the Euclidean distance of `[x, y, cos, sin]` from one (M, 11) shot path."""
  diff = library.paths[:, :, :BASE_DIMS] - shot_path[None, :, :BASE_DIMS]
  return jnp.mean(jnp.sqrt(jnp.sum(diff * diff, axis=-1)), axis=-1)


def assign(library: PrimitiveLibrary, shot_path: jax.Array) -> jax.Array:
  """int32 index of the primitive nearest to one (M, 11) shot path (see `primitive_distances`)."""
  return jnp.argmin(primitive_distances(library, shot_path)).astype(jnp.int32)


@functools.partial(jax.jit, static_argnames="chunk_size")
def assign_many(library: PrimitiveLibrary, shot_paths: jax.Array, chunk_size: int = 4096) -> jax.Array:
  """(N,) int32 labels of (N, M, 11) shot paths, vmapped over chunks of `chunk_size` to bound memory."""
  return jax.lax.map(lambda p: assign(library, p), shot_paths, batch_size=chunk_size)


def save_library(path: str, library: PrimitiveLibrary, normaliser: Normaliser) -> None:
  """Writes the library and normaliser to one `.npz` atomically (temporary file, then rename)."""
  arrays = dict(primitives=np.asarray(library.paths), mean=np.asarray(normaliser.mean),
                std=np.asarray(normaliser.std), format=np.asarray(FORMAT))
  data_lib.atomic_savez(path, arrays)


def load_library(path: str) -> tuple[PrimitiveLibrary, Normaliser]:
  """Reads a `save_library` file; raises ValueError naming `path` if it is missing or malformed."""
  try:
    with np.load(path, allow_pickle=False) as data:
      arrays = {k: data[k] for k in data.files}
  except (OSError, ValueError, zipfile.BadZipFile) as err:
    raise ValueError(f"{path}: not a readable primitive library ({err})") from err
  missing = [k for k in ("format", "primitives", "mean", "std") if k not in arrays]
  if missing:
    raise ValueError(f"{path}: missing array {missing[0]!r}")
  if str(arrays["format"]) != FORMAT:
    raise ValueError(f"{path}: format {str(arrays['format'])!r}, expected {FORMAT!r}")
  primitives, mean, std = arrays["primitives"], arrays["mean"], arrays["std"]
  if (primitives.ndim != 3 or primitives.shape[2] != robot_lib.PATH_STATE_DIM
      or mean.shape != primitives.shape[1:] or std.shape != mean.shape):
    raise ValueError(f"{path}: inconsistent shapes primitives {primitives.shape}, mean {mean.shape}, "
                     f"std {std.shape}")
  return (PrimitiveLibrary(paths=jnp.asarray(primitives)),
          Normaliser(mean=jnp.asarray(mean), std=jnp.asarray(std)))
