"""Diffusion over trajectories: a linear noise schedule, forward noising and DDIM sampling.

The denoiser is x0-parameterised: it predicts the clean sample from a noisy one. PTDM trains it on
samples noised at t ~ U{0..49} and, at inference, starts the chain from a motion primitive noised to
t = 49 (`ptdm_start`), then takes a few DDIM steps (`truncated_timesteps`). The vanilla DDPM baseline
starts from pure Gaussian noise (`gaussian_start`) and walks the whole schedule (`ddpm_timesteps`).
"""

from __future__ import annotations

from typing import Callable

import flax.struct
import jax
import jax.numpy as jnp
import numpy as np


@flax.struct.dataclass
class Schedule:
  """Noise schedule: `betas` and `alphas_cumprod` (abar_t = prod_{s<=t} (1 - beta_s)), both (T,)."""

  betas: jax.Array
  alphas_cumprod: jax.Array

  @property
  def num_steps(self) -> int:
    return self.betas.shape[0]


def linear_schedule(num_steps: int = 1200, beta_start: float = 1e-4, beta_end: float = 0.01) -> Schedule:
  """Betas spaced linearly from `beta_start` to `beta_end` over `num_steps` steps."""
  betas = jnp.linspace(beta_start, beta_end, num_steps, dtype=jnp.float32)
  return Schedule(betas=betas, alphas_cumprod=jnp.cumprod(1.0 - betas))


def q_sample(schedule: Schedule, x0: jax.Array, t: jax.Array, noise: jax.Array) -> jax.Array:
  """x_t = sqrt(abar_t) x0 + sqrt(1 - abar_t) noise; x0 and noise of one shape, t an int scalar."""
  abar = schedule.alphas_cumprod[t]
  return jnp.sqrt(abar) * x0 + jnp.sqrt(1.0 - abar) * noise


def ddim_step(schedule: Schedule, x_t: jax.Array, x0_pred: jax.Array, t: jax.Array, t_prev: jax.Array,
              eta: float, noise: jax.Array) -> jax.Array:
  """One DDIM update of x_t (any shape) from step t to t_prev given the x0 prediction.

  eta = 0 is deterministic DDIM, eta = 1 matches DDPM's posterior variance. t_prev < 0 (the final
  step) returns x0_pred. t and t_prev may be traced int scalars.
  """
  abar_t = schedule.alphas_cumprod[t]
  abar_prev = jnp.where(t_prev >= 0, schedule.alphas_cumprod[jnp.maximum(t_prev, 0)], 1.0)
  eps = (x_t - jnp.sqrt(abar_t) * x0_pred) / jnp.sqrt(1.0 - abar_t)
  sigma = eta * jnp.sqrt((1.0 - abar_prev) / (1.0 - abar_t)) * jnp.sqrt(1.0 - abar_t / abar_prev)
  direction = jnp.sqrt(jnp.maximum(1.0 - abar_prev - sigma**2, 0.0))
  x_prev = jnp.sqrt(abar_prev) * x0_pred + direction * eps + sigma * noise
  return jnp.where(t_prev < 0, x0_pred, x_prev)


def sample(schedule: Schedule, denoise_fn: Callable[[jax.Array, jax.Array], jax.Array], x_T: jax.Array,
           timesteps: tuple[int, ...], key: jax.Array, eta: float = 0.0) -> jax.Array:
  """DDIM chain from x_T at timesteps[0] down the static decreasing `timesteps`; returns x0 (x_T's shape).

  At each t, `denoise_fn(x_t, t)` (one sample, int32 scalar t) predicts x0 and the chain moves to the
  next timestep, returning the last prediction after the final one.
  """
  ts = jnp.asarray(timesteps, jnp.int32)
  ts_prev = jnp.asarray(tuple(timesteps[1:]) + (-1,), jnp.int32)
  keys = jax.random.split(key, len(timesteps))

  def step(x_t, inputs):
    t, t_prev, step_key = inputs
    x0_pred = denoise_fn(x_t, t)
    noise = jax.random.normal(step_key, x_t.shape, x_t.dtype)
    return ddim_step(schedule, x_t, x0_pred, t, t_prev, eta, noise), None

  x0, _ = jax.lax.scan(step, x_T, (ts, ts_prev, keys))
  return x0


def truncated_timesteps(start: int = 49, num_steps: int = 2) -> tuple[int, ...]:
  """`num_steps` ints evenly spaced from `start` down towards -1 (excluded): (49, 24) for 2 steps."""
  return tuple(int(t) for t in np.round(np.linspace(start, -1, num_steps + 1))[:-1])


def ddpm_timesteps(num_train_steps: int = 1200, num_steps: int = 50) -> tuple[int, ...]:
  """`num_steps` ints evenly spaced from num_train_steps - 1 down: the full-chain baseline's steps."""
  return truncated_timesteps(num_train_steps - 1, num_steps)


def ptdm_start(schedule: Schedule, primitive: jax.Array, t_start: int, noise: jax.Array) -> jax.Array:
  """Truncated-diffusion start: the motion primitive noised to t_start (primitive's shape)."""
  return q_sample(schedule, primitive, t_start, noise)


def gaussian_start(shape: tuple[int, ...], key: jax.Array) -> jax.Array:
  """Pure Gaussian noise of `shape`: the vanilla DDPM start."""
  return jax.random.normal(key, shape)


def sample_train_t(key: jax.Array, max_t: int = 49, shape: tuple[int, ...] = ()) -> jax.Array:
  """Training timesteps drawn uniformly from {0, ..., max_t}, int32 of `shape`."""
  return jax.random.randint(key, shape, 0, max_t + 1, dtype=jnp.int32)
