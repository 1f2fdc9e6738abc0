"""A serialised point transformer for fixed-size point clouds (the core of Point Transformer V3).

PTv3's insight is that attention over *patches of points consecutive along a space-filling curve* is
as good as neighbourhood search and far cheaper. With a fixed number of points that is all static
shapes: sort the points by their Z-order code, reshape into (patches, patch_size), attend inside each
patch, then pool `stride` consecutive points into one. Stages alternate the curve's axis order (xyz,
yxz) so that patch borders move, as PTv3's shuffled orders do. The conditional positional encoding
(a sparse convolution in PTv3) is an MLP of the coordinates here, which needs no voxel hashing.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import linen as nn

from ptdm_jax.models import layers

_BITS = 10  # per axis: a 30-bit Morton code fits int32


def _spread_bits(v: jax.Array) -> jax.Array:
  """Inserts two zero bits between each of the low 10 bits of `v` (int32)."""
  v = (v | (v << 16)) & 0x030000FF
  v = (v | (v << 8)) & 0x0300F00F
  v = (v | (v << 4)) & 0x030C30C3
  return (v | (v << 2)) & 0x09249249


def morton_codes(points: jax.Array, grid_size: float, axes: tuple[int, int, int] = (0, 1, 2)) -> jax.Array:
  """(N,) int32 Z-order codes of (N, 3) points quantised to `grid_size` cells, axes interleaved in `axes` order."""
  cells = jnp.floor((points - jnp.min(points, axis=0)) / grid_size).astype(jnp.int32)
  cells = jnp.clip(cells, 0, 2**_BITS - 1)
  a, b, c = (_spread_bits(cells[:, i]) for i in axes)
  return (a << 2) | (b << 1) | c


class PointEncoder(nn.Module):
  """(B, N, 3) points (+ optional (B, N, F) features) -> (B, N / prod(strides), d) tokens and their xyz.

  `stages` lists (patch_size, stride) pairs; N must be divisible by every patch size and the product
  of strides along the way. A final full self-attention block mixes the pooled tokens.
  """
  d_model: int
  num_heads: int
  stages: tuple[tuple[int, int], ...]
  grid_size: float = 0.05  # Z-order cell in input units (0.25 m of world after network.POSITION_SCALE)
  depth: int = 1  # blocks per stage
  dropout: float = 0.0

  @nn.compact
  def __call__(self, points, features=None, train: bool = False):
    batch, num, _ = points.shape
    inputs = points if features is None else jnp.concatenate([points, features], axis=-1)
    x = layers.Mlp((self.d_model, self.d_model))(inputs)
    xyz = points
    grid = self.grid_size
    for stage, (patch, stride) in enumerate(self.stages):
      if num % patch or num % stride:
        raise ValueError(f"point encoder: {num} points at stage {stage} are not divisible by patch {patch} "
                         f"and stride {stride}")
      axes = (0, 1, 2) if stage % 2 == 0 else (1, 0, 2)
      order = jax.vmap(lambda p: jnp.argsort(morton_codes(p, grid, axes)))(xyz)
      x = jnp.take_along_axis(x, order[..., None], axis=1)
      xyz = jnp.take_along_axis(xyz, order[..., None], axis=1)
      x = x + layers.Mlp((self.d_model, self.d_model))(xyz)  # positional encoding
      x = x.reshape(batch, num // patch, patch, self.d_model)
      for _ in range(self.depth):
        x = layers.Block(self.num_heads, self.dropout)(x, train=train)
      x = x.reshape(batch, num // stride, stride, self.d_model)
      x = nn.Dense(self.d_model)(jnp.concatenate([jnp.mean(x, axis=2), jnp.max(x, axis=2)], axis=-1))
      xyz = jnp.mean(xyz.reshape(batch, num // stride, stride, 3), axis=2)
      num //= stride
      grid *= stride ** (1 / 3)  # pooled points are sparser: coarser cells keep codes meaningful
    x = x + layers.Mlp((self.d_model, self.d_model))(xyz)
    x = layers.Block(self.num_heads, self.dropout)(x, train=train)
    return nn.LayerNorm()(x), xyz
