"""Robot model: reference heights, keypoints from FK, conversions, gradients, input checks.

MuJoCo parity of the FK lives in test_mjcf.py.
"""

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from ptdm_jax import robot

# Sphere heights at q = 0 listed in the robot's reference sheet (independent of the code's constants).
REFERENCE_SPHERE_Z = [0.22, 0.31, 0.4115, 0.484, 0.564, 0.6675, 0.726, 0.796, 0.8775, 0.9515, 1.0215, 1.1215]
REFERENCE_Y_JOINT_HEIGHTS_ABOVE_MOUNT = [0.2405, 0.4965, 0.7065]
REFERENCE_FLANGE_ABOVE_MOUNT = 0.8505


def test_reference_geometry_at_zero():
  points = robot.forward_kinematics(jnp.zeros(10))
  centres = np.asarray(points.sphere_centres)
  np.testing.assert_allclose(centres[:, 2], REFERENCE_SPHERE_Z, atol=1e-6)
  np.testing.assert_allclose(centres[:, :2], np.tile([0.0, 0.115], (12, 1)), atol=1e-6)
  mount_z = float(points.mount_position[2])
  joints_z = np.asarray(points.joint_positions)[:, 2] - mount_z
  np.testing.assert_allclose(joints_z[[1, 3, 5]], REFERENCE_Y_JOINT_HEIGHTS_ABOVE_MOUNT, atol=1e-6)
  np.testing.assert_allclose(joints_z[6], REFERENCE_FLANGE_ABOVE_MOUNT, atol=1e-6)


def test_base_pose_moves_the_arm_rigidly():
  key = jax.random.key(0)
  q = robot.random_states(key, 1)[0, 3:]
  at_origin = robot.sphere_centres(jnp.concatenate([jnp.zeros(3), q]))
  x, y, theta = 1.3, -2.0, 0.7
  moved = robot.sphere_centres(jnp.concatenate([jnp.array([x, y, theta]), q]))
  c, s = np.cos(theta), np.sin(theta)
  expected = np.asarray(at_origin) @ np.array([[c, s, 0], [-s, c, 0], [0, 0, 1]]) + [x, y, 0]
  np.testing.assert_allclose(moved, expected, atol=1e-5)


def test_keypoints_are_fk_joints_with_features():
  states = robot.random_states(jax.random.key(1), 64)
  kse = jax.vmap(robot.keypoints)(states)
  points = jax.vmap(robot.forward_kinematics)(states)
  assert kse.shape == (64, robot.NUM_KEYPOINTS, 4)
  np.testing.assert_allclose(kse[:, 2:, :3], points.joint_positions, atol=1e-6)
  np.testing.assert_allclose(kse[:, 1, :3], points.mount_position, atol=1e-6)
  np.testing.assert_allclose(kse[:, 0, :2], states[:, :2], atol=1e-6)
  np.testing.assert_allclose(kse[:, 0, 2], 0.0)
  np.testing.assert_allclose(kse[:, 0, 3], np.cos(states[:, 2]), atol=1e-6)
  np.testing.assert_allclose(kse[:, 1, 3], np.sin(states[:, 2]), atol=1e-6)
  limits = np.asarray(robot.DDMOMA.joint_limits)
  np.testing.assert_allclose(kse[:, 2:, 3], (2 * states[:, 3:] - limits - (-limits)) / (2 * limits), atol=1e-6)
  task = robot.task_keypoints(states[0], states[1])
  np.testing.assert_allclose(task, np.concatenate([kse[0], kse[1]]), atol=1e-6)


def test_self_clearance_pair_gaps_are_surface_distances():
  """The one-product pair differences of `self_clearances` against a plain loop over the pairs."""
  limits = np.asarray(robot.DDMOMA.joint_limits)
  rng = np.random.default_rng(4)
  pairs = robot.DDMOMA.self_collision_pairs
  radii = np.asarray(robot.sphere_radii())
  for _ in range(20):
    state = np.concatenate([rng.uniform(-3, 3, 2), rng.uniform(-np.pi, np.pi, 1), rng.uniform(-limits, limits)])
    gaps, chassis = robot.self_clearances(jnp.asarray(state, jnp.float32))
    centres = np.asarray(robot.sphere_centres(jnp.asarray(state, jnp.float32)), np.float64)
    expected = [np.linalg.norm(centres[i] - centres[j]) - radii[i] - radii[j] for i, j in pairs]
    np.testing.assert_allclose(np.asarray(gaps), expected, atol=1e-5)
    assert chassis.shape == (len(radii) - robot.DDMOMA.first_chassis_checked_sphere,)


def test_path_form_round_trip():
  states = robot.random_states(jax.random.key(2), 100)
  path = jax.vmap(robot.to_path_form)(states)
  assert path.shape == (100, robot.PATH_STATE_DIM)
  np.testing.assert_allclose(jax.vmap(robot.from_path_form)(path), states, atol=1e-5)
  np.testing.assert_allclose(robot.normalise_joints(robot.denormalise_joints(states[:, 3:] / 7)), states[:, 3:] / 7,
                             atol=1e-6)


def test_gradient_of_clearance_cost_through_fk_is_finite():
  obstacle = jnp.array([0.3, 0.2, 0.6])

  def cost(state):
    d = jnp.linalg.norm(robot.sphere_centres(state) - obstacle, axis=-1) - robot.sphere_radii()
    return jnp.sum(jax.nn.relu(0.3 - d) ** 2)

  states = robot.random_states(jax.random.key(3), 32).at[0].set(jnp.zeros(10))
  grads = jax.vmap(jax.grad(cost))(states)
  assert np.all(np.isfinite(grads))
  assert np.any(np.abs(grads) > 0)


@pytest.mark.parametrize("bad, field_text", [
    ([0.0] * 9, "shape"),
    ([0.0] * 9 + [float("nan")], "NaN"),
    ([0.0] * 3 + [4.0] + [0.0] * 6, "q1"),
    ("not a state", "expected"),
])
def test_check_state_errors_name_the_field(bad, field_text):
  with pytest.raises(ValueError, match="start") as info:
    robot.check_state(bad, "start")
  assert field_text in str(info.value)


def test_fixed_column_is_what_no_joint_moves():
  # Random joints and yaws: the spheres whose place relative to the base never changes are exactly 0-2, the
  # column's top is their highest point and they stay within column_reach of the base axis.
  spec = robot.DDMOMA
  u = jax.random.uniform(jax.random.key(3), (2000, 8), minval=-1.0, maxval=1.0)
  states = jnp.concatenate([jnp.zeros((2000, 2)), np.pi * u[:, :1], u[:, 1:] * jnp.asarray(spec.joint_limits)], 1)
  centres = np.asarray(jax.vmap(robot.sphere_centres)(states))
  radii = np.asarray(robot.sphere_radii())
  fixed = np.ptp(centres[:, :, 2], axis=0) < 1e-6
  assert fixed.tolist() == [True] * 3 + [False] * 9
  assert np.max(centres[:, fixed, 2] + radii[fixed]) == pytest.approx(spec.column_top, abs=1e-6)
  reach = np.linalg.norm(centres[:, fixed, :2], axis=-1) + radii[fixed]
  assert reach.max() <= spec.column_reach + 1e-6 and reach.max() > spec.column_reach - 0.01


def test_fk_and_self_clearances_take_batch_axes_whole():
  """Leading axes of the states are batch axes: the same values as one state at a time."""
  states = robot.random_states(jax.random.key(6), 24).reshape(4, 6, 10)
  points = robot.forward_kinematics(states)
  gaps, chassis = robot.self_clearances_of(points.sphere_centres, states)
  for i, j in [(0, 0), (1, 4), (3, 5)]:
    one = robot.forward_kinematics(states[i, j])
    for batched, single in zip(points, one):
      np.testing.assert_allclose(batched[i, j], single, atol=1e-6)
    one_gaps, one_chassis = robot.self_clearances(states[i, j])
    np.testing.assert_allclose(gaps[i, j], one_gaps, atol=1e-6)
    np.testing.assert_allclose(chassis[i, j], one_chassis, atol=1e-6)


def test_materialised_frames_change_no_value_or_gradient():
  """The GPU's optimisation barriers on the FK chain leave its values and gradients as they are."""
  states = robot.random_states(jax.random.key(8), 16)
  weights = jax.random.normal(jax.random.key(9), (16, 12, 3))
  cost = lambda s, materialise: jnp.sum(weights * robot.forward_kinematics(s, materialise_frames=materialise)
                                        .sphere_centres)
  for materialise in (False, True):
    points = jax.jit(robot.forward_kinematics, static_argnums=(1, 2))(states, robot.DDMOMA, materialise)
    np.testing.assert_allclose(points.sphere_centres, robot.sphere_centres(states), atol=1e-6)
  grad = lambda materialise: jax.jit(jax.grad(cost), static_argnums=1)(states, materialise)
  np.testing.assert_allclose(grad(True), grad(False), atol=1e-5)
  assert np.any(np.abs(grad(True)) > 0)
