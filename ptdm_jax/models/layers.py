"""Transformer building blocks shared by the encoders and the denoiser (Flax linen, batched inputs)."""

from __future__ import annotations

import jax.numpy as jnp
import numpy as np
from flax import linen as nn


def sinusoidal_embedding(positions: jnp.ndarray, dim: int, max_period: float = 10_000.0) -> jnp.ndarray:
  """(..., dim) sin/cos features of integer or real `positions` (...), as in the transformer paper."""
  half = dim // 2
  freqs = jnp.exp(-np.log(max_period) * jnp.arange(half, dtype=jnp.float32) / half)
  angles = jnp.asarray(positions, jnp.float32)[..., None] * freqs
  return jnp.concatenate([jnp.sin(angles), jnp.cos(angles)], axis=-1)


class Mlp(nn.Module):
  """Dense -> GELU -> ... -> Dense, hidden widths `features[:-1]`, output width `features[-1]`."""
  features: tuple[int, ...]
  dropout: float = 0.0

  @nn.compact
  def __call__(self, x, train: bool = False):
    for width in self.features[:-1]:
      x = nn.gelu(nn.Dense(width)(x))
      x = nn.Dropout(self.dropout, deterministic=not train)(x)
    return nn.Dense(self.features[-1])(x)


class Attention(nn.Module):
  """Pre-norm residual attention of `x` (..., N, d) to `context` (..., M, d) (itself when None)."""
  num_heads: int
  dropout: float = 0.0

  @nn.compact
  def __call__(self, x, context=None, train: bool = False):
    h = nn.LayerNorm()(x)
    kv = h if context is None else nn.LayerNorm()(context)
    h = nn.MultiHeadDotProductAttention(num_heads=self.num_heads, dropout_rate=self.dropout,
                                        deterministic=not train)(h, kv)
    return x + h


class Block(nn.Module):
  """Transformer block: attention (self, or cross to `context`) then a 4x MLP, both pre-norm residual."""
  num_heads: int
  dropout: float = 0.0

  @nn.compact
  def __call__(self, x, context=None, train: bool = False):
    x = Attention(self.num_heads, self.dropout)(x, context, train)
    d = x.shape[-1]
    return x + Mlp((4 * d, d), self.dropout)(nn.LayerNorm()(x), train)
