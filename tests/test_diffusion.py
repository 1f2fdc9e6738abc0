"""Noise schedule, forward noising and DDIM sampling: closed-form facts, an oracle and a learned toy."""

import chex
import flax.linen as nn
import jax
import jax.numpy as jnp
import numpy as np
import optax

from ptdm_jax import diffusion

SCHEDULE = diffusion.linear_schedule()
X0 = jnp.array([[0.5, -1.0], [2.0, 0.25], [-0.75, 1.5]])  # (3, 2): a tiny "trajectory"


def test_linear_schedule_facts():
  abar = np.asarray(SCHEDULE.alphas_cumprod)
  assert SCHEDULE.num_steps == 1200 and abar.shape == (1200,)
  assert np.all(np.diff(abar) < 0) and 0 < abar[-1] < abar[0] < 1
  np.testing.assert_allclose(abar[49], 0.985, atol=1e-3)
  np.testing.assert_allclose(np.sqrt(abar[49]), 0.9925, atol=1e-3)
  np.testing.assert_allclose(np.sqrt(1 - abar[49]), 0.1225, atol=2e-3)


def test_q_sample_statistics():
  t = 300
  noise = jax.random.normal(jax.random.key(0), (20000,) + X0.shape)
  x_t = jax.vmap(diffusion.q_sample, (None, None, None, 0))(SCHEDULE, X0, t, noise)
  abar = SCHEDULE.alphas_cumprod[t]
  np.testing.assert_allclose(x_t.mean(0), jnp.sqrt(abar) * X0, atol=0.02)
  np.testing.assert_allclose(x_t.std(0), jnp.full(X0.shape, jnp.sqrt(1 - abar)), rtol=0.03)


def test_ddim_step_deterministic_consistency_and_final_step():
  eps = jax.random.normal(jax.random.key(1), X0.shape)
  other = jax.random.normal(jax.random.key(2), X0.shape)
  step = jax.jit(diffusion.ddim_step)
  for t, t_prev in [(49, 24), (1199, 600), (24, 0)]:
    x_t = diffusion.q_sample(SCHEDULE, X0, t, eps)
    x_prev = step(SCHEDULE, x_t, X0, t, t_prev, 0.0, other)
    np.testing.assert_allclose(x_prev, diffusion.q_sample(SCHEDULE, X0, t_prev, eps), atol=1e-5)
  x0_pred = X0 + 0.3
  final = step(SCHEDULE, diffusion.q_sample(SCHEDULE, X0, 24, eps), x0_pred, 24, -1, 1.0, other)
  np.testing.assert_array_equal(final, x0_pred)


def test_timestep_helpers():
  assert diffusion.truncated_timesteps() == (49, 24)
  assert diffusion.truncated_timesteps(49, 3) == (49, 32, 16)
  full = diffusion.ddpm_timesteps()
  assert len(full) == 50 and full[0] == 1199 and all(a > b >= 0 for a, b in zip(full, full[1:]))
  t = diffusion.sample_train_t(jax.random.key(3), 49, (5000,))
  assert t.dtype == jnp.int32 and int(t.min()) == 0 and int(t.max()) == 49


def test_sample_with_oracle_recovers_x0_from_truncated_start():
  primitive = X0 + 0.2
  x_T = diffusion.ptdm_start(SCHEDULE, primitive, 49, jax.random.normal(jax.random.key(4), X0.shape))
  out = diffusion.sample(SCHEDULE, lambda x, t: X0, x_T, diffusion.truncated_timesteps(), jax.random.key(5),
                         0.1)
  np.testing.assert_allclose(out, X0, atol=1e-6)
  x_T = diffusion.gaussian_start(X0.shape, jax.random.key(6))
  out = diffusion.sample(SCHEDULE, lambda x, t: X0, x_T, diffusion.ddpm_timesteps(), jax.random.key(7), 1.0)
  np.testing.assert_allclose(out, X0, atol=1e-6)


def test_sample_is_one_trace_per_shape_and_steps_are_scanned():
  calls = []

  def oracle(x, t):
    calls.append(t)  # runs at trace time only: once per trace when the steps are a scan
    return jnp.zeros_like(x)

  @jax.jit
  @chex.assert_max_traces(n=2)
  def run(x_T, key):
    return jax.vmap(lambda x, k: diffusion.sample(SCHEDULE, oracle, x, (49, 32, 16), k, 0.1))(
        x_T, jax.random.split(key, x_T.shape[0]))

  for seed in range(3):
    run(jnp.full((4, 3, 2), float(seed)), jax.random.key(seed))
  assert len(calls) == 1
  run(jnp.ones((2, 3, 2)), jax.random.key(0))
  assert len(calls) == 2


class _Denoiser(nn.Module):
  """x0 from (x_t, condition, t / 50): a small MLP on one sample."""

  @nn.compact
  def __call__(self, x_t, c, t):
    h = jnp.concatenate([x_t, c, jnp.atleast_1d(t / 50.0)])
    for _ in range(2):
      h = nn.gelu(nn.Dense(64)(h))
    return nn.Dense(x_t.shape[-1])(h)


def _target(c):
  """(2,) mean of x0 given the (1,) condition, within about 4 noise scales of t = 49 of the prior."""
  return jnp.concatenate([0.5 * jnp.sin(2.5 * c), 0.4 * c])


def test_two_step_truncated_ddim_recovers_a_learned_conditional_distribution():
  model = _Denoiser()
  params = model.init(jax.random.key(0), jnp.zeros(2), jnp.zeros(1), 0.0)
  optimizer = optax.adam(3e-3)

  def loss(params, key):
    kc, kn, ke, kt = jax.random.split(key, 4)
    c = jax.random.uniform(kc, (256, 1), minval=-1, maxval=1)
    x0 = jax.vmap(_target)(c) + 0.02 * jax.random.normal(kn, (256, 2))
    t = diffusion.sample_train_t(kt, 49, (256,))
    x_t = jax.vmap(diffusion.q_sample, (None, 0, 0, 0))(SCHEDULE, x0, t, jax.random.normal(ke, x0.shape))
    pred = jax.vmap(model.apply, (None, 0, 0, 0))(params, x_t, c, t)
    return jnp.mean((pred - x0)**2)

  @jax.jit
  def train(params, key):
    def step(carry, key):
      params, opt_state = carry
      grads = jax.grad(loss)(params, key)
      updates, opt_state = optimizer.update(grads, opt_state)
      return (optax.apply_updates(params, updates), opt_state), None

    (params, _), _ = jax.lax.scan(step, (params, optimizer.init(params)), jax.random.split(key, 600))
    return params

  params = train(params, jax.random.key(1))

  c = jnp.linspace(-1, 1, 64)[:, None]
  truth = jax.vmap(_target)(c)
  prior = jnp.zeros(2)  # the population mean of x0 over c ~ U[-1, 1]

  @jax.jit
  def generate(key):
    def one(c, key):
      k_start, k_chain = jax.random.split(key)
      x_T = diffusion.ptdm_start(SCHEDULE, prior, 49, jax.random.normal(k_start, (2,)))
      denoise = lambda x, t: model.apply(params, x, c, t)
      return diffusion.sample(SCHEDULE, denoise, x_T, diffusion.truncated_timesteps(49, 2), k_chain, 0.1)
    return jax.vmap(one)(c, jax.random.split(key, c.shape[0]))

  samples = generate(jax.random.key(2))
  error = float(jnp.mean(jnp.abs(samples - truth)))
  prior_error = float(jnp.mean(jnp.abs(prior - truth)))
  assert error < 0.04 and error < 0.15 * prior_error, (error, prior_error)
