"""Runs experiments.benchmark with the planner's geometric products done another way, for a same-call A/B.

  PYTHONPATH=. python3 results/gpu_s42/precision.py highest|default|broadcast -- <benchmark arguments>

highest    what the code does: every geometric product a dot_general at `ptdm_jax.geometry.EXACT` (HIGHEST)
default    what a GPU did before session 41's mend: those products at the default precision (TF32 on an H100/H200)
broadcast  no dot_general at all: each product an elementwise multiply and a sum, which is float32 on any device and
           which XLA can fuse with its neighbours (a GPU runs a dot_general as a kernel of its own)
"""
import sys
import types

import jax
import jax.numpy as jnp

from ptdm_jax import geometry, robot, trajectory


def broadcast_dot_general(lhs, rhs, dimension_numbers, precision=None, preferred_element_type=None, **unused):
  """lax.dot_general as a broadcast multiply and a sum over the contracted axes (same output layout)."""
  (lc, rc), (lb, rb) = dimension_numbers
  lf = [d for d in range(lhs.ndim) if d not in (*lc, *lb)]
  rf = [d for d in range(rhs.ndim) if d not in (*rc, *rb)]
  nb, nlf, nrf = len(lb), len(lf), len(rf)
  left = jnp.transpose(lhs, (*lb, *lf, *lc))
  right = jnp.transpose(rhs, (*rb, *rf, *rc))
  left = left.reshape(left.shape[:nb + nlf] + (1,) * nrf + left.shape[nb + nlf:])
  right = right.reshape(right.shape[:nb] + (1,) * nlf + right.shape[nb:])
  return jnp.sum(left * right, axis=tuple(range(nb + nlf + nrf, left.ndim)))


def broadcast_dot(a, b, **unused):
  """jnp.dot (and matmul of at most 2-D operands) without a dot_general."""
  return broadcast_dot_general(a, b, (((a.ndim - 1,), (max(b.ndim - 2, 0),)), ((), ())))


class _BroadcastEinsum(types.ModuleType):
  """jax.numpy with einsum contracting by broadcast, for the planner modules' own `jnp`."""

  def __getattr__(self, name):
    return getattr(jnp, name)

  @staticmethod
  def einsum(spec, *operands, **kwargs):
    return jnp.einsum(spec, *operands, _dot_general=broadcast_dot_general, **kwargs)


def use(name: str) -> None:
  if name == "broadcast":
    geometry.dot = geometry.matmul = broadcast_dot
    robot.jnp = trajectory.jnp = _BroadcastEinsum("jnp")
    return
  geometry.EXACT = {"highest": jax.lax.Precision.HIGHEST, "default": jax.lax.Precision.DEFAULT}[name]
  geometry.dot = lambda *a, **k: jnp.dot(*a, precision=geometry.EXACT, **k)  # bound at import: rebind
  geometry.matmul = lambda *a, **k: jnp.matmul(*a, precision=geometry.EXACT, **k)


if __name__ == "__main__":
  name, separator, *rest = sys.argv[1:]
  assert separator == "--", "usage: precision.py highest|default|broadcast -- <benchmark arguments>"
  use(name)
  from experiments import benchmark
  sys.exit(benchmark.main(rest))
