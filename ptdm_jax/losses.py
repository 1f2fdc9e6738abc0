"""Training losses of the learned planner, each written for one sample (vmap for batches).

Paths here are in the shot frame of `primitives.shoot` ((64, 11): start at (0, 0), goal at (1, 0),
headings as cos/sin, joints over their limits), except the safe loss, which needs world states.
"""

from __future__ import annotations

import jax
import jax.numpy as jnp

from ptdm_jax import geometry
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib
from ptdm_jax import trajopt


def focal_loss(logits: jax.Array, label: jax.Array, gamma: float = 2.0) -> jax.Array:
  """-(1 - p)^gamma log p of the true class (Lin et al.); logits (K,), integer label."""
  log_p = jax.nn.log_softmax(logits)[label]
  return -((1.0 - jnp.exp(log_p)) ** gamma) * log_p


def safe_loss(scene: scene_lib.Scene, states: jax.Array, arm_factor: float = trajopt.TrajOptConfig.arm_clearance_factor,
              base_factor: float = trajopt.TrajOptConfig.base_clearance_factor,
              robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> jax.Array:
  """Sum over collision points of ReLU(threshold - exact SDF), averaged over the path's states (N, 10).

  Thresholds are those of the optimiser: each arm sphere's radius x `arm_factor` against the 3-D field, the
  base radius x `base_factor` against the planar base field.
  """
  radii = robot_lib.sphere_radii(robot)

  centres = robot_lib.sphere_centres(states, robot)  # (N, 12, 3), FK over the whole path at once
  arm = jax.vmap(scene_lib.scene_sdf, (None, 0))(scene, centres.reshape(-1, 3)).reshape(centres.shape[:-1])
  base = jax.vmap(scene_lib.base_sdf, (None, 0, None))(scene, states[:, :2], robot.base_height)
  per_state = (jnp.sum(jax.nn.relu(arm_factor * radii - arm), axis=-1)
               + jax.nn.relu(base_factor * robot.base_radius - base))
  return jnp.mean(per_state)


def _steps(path: jax.Array) -> tuple[jax.Array, jax.Array, jax.Array]:
  """Per-segment base distance, heading change (chord of (cos, sin)) and joint travel of a shot path."""
  diff = jnp.diff(path, axis=0)
  return (geometry.safe_norm(diff[:, :2]), geometry.safe_norm(diff[:, 2:4]),
          jnp.sum(jnp.abs(diff[:, 4:]), axis=-1))


def smooth_loss(path: jax.Array, target: jax.Array) -> jax.Array:
  """Sum over {base distance, heading change, joint travel} of ReLU(predicted total - expert total)."""
  return sum(jax.nn.relu(jnp.sum(p) - jnp.sum(t)) for p, t in zip(_steps(path), _steps(target)))


def uniform_loss(path: jax.Array, target: jax.Array) -> jax.Array:
  """Std of the predicted segment lengths over the expert's mean segment length (expert paths are uniform)."""
  step, expert_step = _steps(path)[0], _steps(target)[0]
  return jnp.std(step) / (jnp.mean(expert_step) + 1e-6)
