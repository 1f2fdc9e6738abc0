"""The PTDM network: task encoder (three variants), primitive head and the DiT-style x0 denoiser.

Inputs, all in the task frame (origin at the start base, +x towards the goal; metres):
  points (B, N, 3) obstacle surface points; keypoints (B, 18, 4) the start's and goal's KSE rows
  [x, y, z, feature]; boundary (B, 2, 11) start and goal in path form [x, y, cos, sin, q / limit].
Encoders (`encoder`):
  "kse"        proposed: point encoder and keypoint MLP (+ sinusoidal order code, + boundary MLP),
               self-attention in each stream, then cross-attention both ways.
  "pspace"     keypoints appended to the point cloud (one-hot order feature), one point encoder.
  "attention"  no KSE: boundary-state MLP tokens cross-attend with the point tokens.
The condition is a (B, M, d) token set; `classify` pools it into primitive logits, `denoise` predicts
the clean standardised path x0 (B, 64, 11) from a noised one at diffusion step t.
"""

from __future__ import annotations

import jax.numpy as jnp
from flax import linen as nn

from ptdm_jax import robot as robot_lib
from ptdm_jax.models import layers
from ptdm_jax.models.point_encoder import PointEncoder

ENCODERS = ("kse", "pspace", "attention")
NUM_TASK_KEYPOINTS = 2 * robot_lib.NUM_KEYPOINTS
# Rooms are ~10 m across: coordinates enter the network scaled to about [-1, 1].
POSITION_SCALE = 0.2


def init_inputs(num_points: int) -> tuple[jnp.ndarray, ...]:
  """Zero inputs of batch one for `PTDMNetwork.init`: points, keypoints, boundary rows, x_t and t."""
  return (jnp.zeros((1, num_points, 3)), jnp.zeros((1, NUM_TASK_KEYPOINTS, robot_lib.KEYPOINT_DIM)),
          jnp.zeros((1, 2, robot_lib.PATH_STATE_DIM)),
          jnp.zeros((1, robot_lib.PATH_WAYPOINTS, robot_lib.PATH_STATE_DIM)), jnp.zeros((1,), jnp.int32))


class DiTBlock(nn.Module):
  """Denoiser layer: adaLN-zero self-attention and MLP conditioned on `c`, plus cross-attention to tokens."""
  num_heads: int
  dropout: float = 0.0

  @nn.compact
  def __call__(self, x, c, tokens, train: bool = False):
    d = x.shape[-1]
    shift1, scale1, gate1, shift2, scale2, gate2 = jnp.split(
        nn.Dense(6 * d, kernel_init=nn.initializers.zeros)(nn.silu(c))[:, None], 6, axis=-1)
    h = nn.LayerNorm(use_scale=False, use_bias=False)(x) * (1 + scale1) + shift1
    h = nn.MultiHeadDotProductAttention(num_heads=self.num_heads, dropout_rate=self.dropout,
                                        deterministic=not train)(h, h)
    x = x + gate1 * h
    x = layers.Attention(self.num_heads, self.dropout)(x, tokens, train)
    h = nn.LayerNorm(use_scale=False, use_bias=False)(x) * (1 + scale2) + shift2
    return x + gate2 * layers.Mlp((4 * d, d), self.dropout)(h, train)


class PTDMNetwork(nn.Module):
  """See the module docstring; `__call__` runs every part once (for `init`)."""
  encoder: str = "kse"
  d_model: int = 128
  num_heads: int = 8
  point_stages: tuple[tuple[int, int], ...] = ((64, 8), (64, 8))
  fusion_layers: int = 1
  denoiser_layers: int = 2
  num_primitives: int = 32
  path_length: int = robot_lib.PATH_WAYPOINTS
  path_dim: int = robot_lib.PATH_STATE_DIM
  dropout: float = 0.1

  def setup(self):
    if self.encoder not in ENCODERS:
      raise ValueError(f"encoder: {self.encoder!r} is not one of {ENCODERS}")
    d = self.d_model
    self.point_encoder = PointEncoder(d, self.num_heads, self.point_stages, dropout=self.dropout)
    self.keypoint_mlp = layers.Mlp((16, 64, 256, d))
    self.boundary_mlp = layers.Mlp((d, d))
    self.boundary_type = self.param("boundary_type", nn.initializers.normal(0.02), (2, d))
    self.task_self = [layers.Block(self.num_heads, self.dropout) for _ in range(self.fusion_layers)]
    self.point_self = [layers.Block(self.num_heads, self.dropout) for _ in range(self.fusion_layers)]
    self.task_from_points = [layers.Block(self.num_heads, self.dropout) for _ in range(self.fusion_layers)]
    self.points_from_task = [layers.Block(self.num_heads, self.dropout) for _ in range(self.fusion_layers)]
    self.primitive_head = layers.Mlp((d, d, self.num_primitives))
    self.path_in = nn.Dense(d)
    self.path_position = self.param("path_position", nn.initializers.normal(0.02), (self.path_length, d))
    self.time_mlp = layers.Mlp((d, d))
    self.pooled_condition = nn.Dense(d)
    self.dit = [DiTBlock(self.num_heads, self.dropout) for _ in range(self.denoiser_layers)]
    self.out_norm = nn.LayerNorm(use_scale=False, use_bias=False)
    self.out_modulation = nn.Dense(2 * d, kernel_init=nn.initializers.zeros)
    self.path_out = nn.Dense(self.path_dim)

  def _boundary_tokens(self, boundary):
    return self.boundary_mlp(boundary) + self.boundary_type

  def _keypoint_tokens(self, keypoints):
    scaled = keypoints.at[..., :3].multiply(POSITION_SCALE)
    order = layers.sinusoidal_embedding(jnp.arange(keypoints.shape[-2]), self.d_model)
    return self.keypoint_mlp(scaled) + order

  def _fuse(self, task, points, train):
    for task_self, point_self, t_from_p, p_from_t in zip(self.task_self, self.point_self,
                                                         self.task_from_points, self.points_from_task):
      task, points = task_self(task, train=train), point_self(points, train=train)
      task, points = t_from_p(task, points, train), p_from_t(points, task, train)
    return jnp.concatenate([task, points], axis=-2)

  def _encode_kse(self, points, keypoints, boundary, train):
    point_tokens, _ = self.point_encoder(points * POSITION_SCALE, train=train)
    task = jnp.concatenate([self._keypoint_tokens(keypoints), self._boundary_tokens(boundary)], axis=-2)
    return self._fuse(task, point_tokens, train)

  def _encode_attention(self, points, keypoints, boundary, train):
    point_tokens, _ = self.point_encoder(points * POSITION_SCALE, train=train)
    return self._fuse(self._boundary_tokens(boundary), point_tokens, train)

  def _encode_pspace(self, points, keypoints, boundary, train):
    # The keypoints replace the cloud's last 18 points, so the encoder keeps its fixed point count.
    batch, num, _ = points.shape
    k = keypoints.shape[-2]
    order = jnp.broadcast_to(jnp.eye(k), (batch, k, k))
    cloud_features = jnp.zeros((batch, num - k, k + 2))
    keypoint_features = jnp.concatenate([jnp.ones((batch, k, 1)), keypoints[..., 3:], order], axis=-1)
    xyz = jnp.concatenate([points[:, :num - k], keypoints[..., :3]], axis=1) * POSITION_SCALE
    features = jnp.concatenate([cloud_features, keypoint_features], axis=1)
    tokens, _ = self.point_encoder(xyz, features, train=train)
    return tokens

  def encode(self, points, keypoints, boundary, train: bool = False):
    """(B, M, d) condition tokens."""
    encode = {"kse": self._encode_kse, "pspace": self._encode_pspace, "attention": self._encode_attention}
    return encode[self.encoder](points, keypoints, boundary, train)

  def classify(self, condition):
    """(B, K) primitive logits."""
    return self.primitive_head(jnp.mean(condition, axis=-2))

  def denoise(self, x_t, t, condition, train: bool = False):
    """x0 prediction (B, L, D) from noised paths x_t (B, L, D) at integer steps t (B,)."""
    c = self.time_mlp(layers.sinusoidal_embedding(t, self.d_model))
    c = c + self.pooled_condition(jnp.mean(condition, axis=-2))
    x = self.path_in(x_t) + self.path_position
    for block in self.dit:
      x = block(x, c, condition, train)
    shift, scale = jnp.split(self.out_modulation(nn.silu(c))[:, None], 2, axis=-1)
    return self.path_out(self.out_norm(x) * (1 + scale) + shift)

  def __call__(self, points, keypoints, boundary, x_t, t, train: bool = False):
    condition = self.encode(points, keypoints, boundary, train)
    return self.classify(condition), self.denoise(x_t, t, condition, train)
