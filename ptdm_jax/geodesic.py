"""Connectivity and geodesic distance over a 2-D occupancy grid (the base's free cells).

Moves are 8-connected without corner cutting: a diagonal step is allowed only when both cells it
passes between are free, so a path never squeezes through the shared corner of two blocked cells.
Both fields are computed by relaxation inside `lax.while_loop` until nothing changes, so they are
jittable and vmappable (a batch runs until its slowest member converges).
"""

from __future__ import annotations

import math

import jax
import jax.numpy as jnp

from ptdm_jax import sdf as sdf_lib

# (di, dj) of the 8 neighbours; the first four are the orthogonal ones.
_ORTHOGONAL = ((1, 0), (-1, 0), (0, 1), (0, -1))
_DIAGONAL = ((1, 1), (1, -1), (-1, 1), (-1, -1))
_UNREACHED_LABEL = jnp.iinfo(jnp.int32).max
# Relaxation sweeps per test for convergence. A field takes ~100-200 sweeps in a 10 m room at 0.1 m cells, and on a
# GPU each test of a while loop is a round trip to the host, where an inner loop of known length needs none. Sweeps
# past convergence change nothing, so the field is the same, for at most 8 idle sweeps instead of 1. (The sweeps
# unrolled instead ran 3x slower on a CPU: XLA fused them into one another.)
_SWEEPS_PER_TEST = 8


def _shift(values: jax.Array, di: int, dj: int, fill) -> jax.Array:
  """`out[i, j] = values[i + di, j + dj]`, with `fill` where that falls outside the grid."""
  nx, ny = values.shape
  padded = jnp.pad(values, 1, constant_values=fill)
  return padded[1 + di:1 + di + nx, 1 + dj:1 + dj + ny]


def _neighbour_moves(free_mask: jax.Array) -> list[tuple[int, int, jax.Array, float]]:
  """(di, dj, allowed (nx, ny) bool, step length in cells) for each of the 8 moves into cell (i, j)."""
  moves = []
  for di, dj in _ORTHOGONAL:
    moves.append((di, dj, free_mask & _shift(free_mask, di, dj, False), 1.0))
  for di, dj in _DIAGONAL:
    corners_free = _shift(free_mask, di, 0, False) & _shift(free_mask, 0, dj, False)
    moves.append((di, dj, free_mask & _shift(free_mask, di, dj, False) & corners_free, math.sqrt(2.0)))
  return moves


def geodesic_distance(free_mask: jax.Array, source_cell: jax.Array, resolution: float = 1.0) -> jax.Array:
  """Shortest 8-connected path length from `source_cell` to every cell through free cells.

  Args:
    free_mask: (nx, ny) bool, True where the base may stand.
    source_cell: (2,) int, the (i, j) index of the source cell.
    resolution: the cell edge; distances come out in its units (cells by default, metres for 0.1).
  Returns:
    (nx, ny) float32 distances; `inf` for blocked or unreachable cells (everywhere if the source is blocked).
  """
  free_mask = jnp.asarray(free_mask, bool)
  source_cell = jnp.asarray(source_cell, jnp.int32)
  moves = _neighbour_moves(free_mask)
  is_source = jnp.zeros(free_mask.shape, bool).at[source_cell[0], source_cell[1]].set(True)
  init = jnp.where(is_source & free_mask, 0.0, jnp.inf).astype(jnp.float32)

  def relax(distance):
    best = distance
    for di, dj, allowed, step in moves:
      best = jnp.minimum(best, jnp.where(allowed, _shift(distance, di, dj, jnp.inf) + step, jnp.inf))
    return best

  def body(carry):
    distance, _ = carry
    before = jax.lax.fori_loop(0, _SWEEPS_PER_TEST - 1, lambda _, d: relax(d), distance)
    new = relax(before)
    return new, jnp.any(new < before)

  distance, _ = jax.lax.while_loop(lambda c: c[1], body, (init, jnp.asarray(True)))
  return distance * resolution


def connected_components(free_mask: jax.Array) -> jax.Array:
  """Labels of the 8-connected (no corner cutting) components of the free cells.

  Args:
    free_mask: (nx, ny) bool.
  Returns:
    (nx, ny) int32: each free cell gets the smallest flat index (i * ny + j) of its component, so two
    cells are connected iff their labels are equal; blocked cells get int32 max.
  """
  free_mask = jnp.asarray(free_mask, bool)
  nx, ny = free_mask.shape
  moves = _neighbour_moves(free_mask)
  flat_index = jnp.arange(nx * ny, dtype=jnp.int32).reshape(nx, ny)
  init = jnp.where(free_mask, flat_index, _UNREACHED_LABEL)

  def body(carry):
    labels, _ = carry
    new = labels
    for di, dj, allowed, _ in moves:
      new = jnp.minimum(new, jnp.where(allowed, _shift(labels, di, dj, _UNREACHED_LABEL), _UNREACHED_LABEL))
    # Pointer jumping: a label is the index of a cell of the same component, so that cell's label is
    # also valid and no larger; following it shortens convergence from the diameter to about its log.
    jumped = new.reshape(-1)[jnp.where(free_mask, new, 0).reshape(-1)].reshape(nx, ny)
    new = jnp.where(free_mask, jnp.minimum(new, jumped), _UNREACHED_LABEL)
    return new, jnp.any(new != labels)

  labels, _ = jax.lax.while_loop(lambda c: c[1], body, (init, jnp.asarray(True)))
  return labels


def cell_of(grid: sdf_lib.SdfGrid, point_xy: jax.Array) -> jax.Array:
  """(2,) int32 index of the planar grid cell containing `point_xy`, clamped to the grid."""
  shape = jnp.asarray(grid.values.shape)
  index = jnp.round((point_xy - grid.origin) / grid.resolution).astype(jnp.int32)
  return jnp.clip(index, 0, shape - 1)
