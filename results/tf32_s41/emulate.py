"""Runs a command-line module (experiments.benchmark, ...) with the float32 matrix products of the optimiser's modules
(`jnp.einsum` and `jnp.dot` in ptdm_jax.trajectory, .robot and .trajopt: the trajectory's sampling, the self-collision
pairs, the L-BFGS recursion and the multiplier term) taking operands rounded to TensorFloat-32 (10 mantissa bits,
round to nearest even), as an NVIDIA GPU may compute float32 products at JAX's default precision: a CPU stand-in for
the H100/H200's numerics. Derivatives: each product's tangent is the exact product of the tangent with the other
operand rounded (the backward pass's products are not rounded again). Products inside custom derivative rules (the
grid lookups'), the network's and the MJX referee's stay exact: a rounding of a tangent could not be transposed.

  PYTHONPATH=. python results/tf32_s41/emulate.py [--off] experiments.benchmark --families mixed ...

--off runs the module unchanged in the same way (the A of an A/B).
"""

import functools
import runpy
import sys

import jax
import jax.numpy as jnp
from jax._src.lax import lax as lax_internal

_exact = lax_internal.dot_general


def to_tf32(x: jax.Array) -> jax.Array:
  """float32 x rounded to 10 mantissa bits (round to nearest, ties to even); primal values only."""
  bits = jax.lax.bitcast_convert_type(x, jnp.uint32)
  bits = (bits + jnp.uint32(0x0FFF) + ((bits >> 13) & jnp.uint32(1))) & jnp.uint32(0xFFFFE000)
  return jax.lax.bitcast_convert_type(bits, jnp.float32)


def tf32_dot_general(lhs, rhs, *args, **kwargs):
  lhs, rhs = jnp.asarray(lhs), jnp.asarray(rhs)
  if lhs.dtype != jnp.float32 or rhs.dtype != jnp.float32:
    return _exact(lhs, rhs, *args, **kwargs)
  product = lambda a, b: _exact(a, b, *args, **kwargs)

  @jax.custom_jvp
  def rounded(a, b):
    return product(to_tf32(a), to_tf32(b))

  @rounded.defjvp
  def rounded_jvp(primals, tangents):
    (a, b), (ta, tb) = primals, tangents
    return rounded(a, b), product(ta, to_tf32(b)) + product(to_tf32(a), tb)

  return rounded(lhs, rhs)


class _Tf32Numpy:
  """jax.numpy with einsum and (vector) dot rounding their operands; everything else delegated."""

  einsum = staticmethod(functools.partial(jnp.einsum, _dot_general=tf32_dot_general))  # einsum binds its own

  @staticmethod
  def dot(a, b):
    a, b = jnp.asarray(a), jnp.asarray(b)
    if a.ndim != 1 or b.ndim != 1:
      raise NotImplementedError(f"dot of shapes {a.shape} and {b.shape}: only vectors are emulated")
    return jnp.einsum("i,i->", a, b, _dot_general=tf32_dot_general)

  def __getattr__(self, name):
    return getattr(jnp, name)


def main():
  args = sys.argv[1:]
  if args[0] == "--off":
    args = args[1:]
  else:
    from ptdm_jax import robot, trajectory, trajopt
    for module in (robot, trajectory, trajopt):
      module.jnp = _Tf32Numpy()
    print("tf32 emulation on: the optimiser's float32 einsum / dot operands rounded to 10 mantissa bits",
          file=sys.stderr)
  sys.argv = [args[0]] + args[1:]
  runpy.run_module(args[0], run_name="__main__", alter_sys=True)


if __name__ == "__main__":
  main()
