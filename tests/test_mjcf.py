"""MJCF export: the shipped asset, the model's structure, FK parity with robot.py, scene export."""

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from ptdm_jax import mjcf, robot
from ptdm_jax import scene as scene_lib

R = robot.DDMOMA


def _id(model, kind, name):
  index = mujoco.mj_name2id(model, kind, name)
  assert index >= 0, name
  return index


@pytest.fixture(scope="module")
def model():
  return mujoco.MjModel.from_xml_string(mjcf.robot_mjcf())


def test_shipped_asset_is_generated():
  assert mjcf.ASSET_PATH.read_text() == mjcf.robot_mjcf(), "run `python -m ptdm_jax.mjcf` to regenerate"


def test_joints_map_qpos_to_state(model):
  assert model.nq == robot.STATE_DIM and model.njnt == robot.STATE_DIM
  names = list(mjcf.BASE_JOINTS) + [mjcf.joint_name(i) for i in range(1, 8)]
  types = [mujoco.mjtJoint.mjJNT_SLIDE] * 2 + [mujoco.mjtJoint.mjJNT_HINGE] * 8
  axes = [(1, 0, 0), (0, 1, 0), (0, 0, 1)] + [{"z": (0, 0, 1), "y": (0, 1, 0)}[a] for a in R.joint_axes]
  for i, (name, kind, axis) in enumerate(zip(names, types, axes)):
    j = _id(model, mujoco.mjtObj.mjOBJ_JOINT, name)
    assert model.jnt_qposadr[j] == i and model.jnt_type[j] == kind
    np.testing.assert_array_equal(model.jnt_axis[j], axis)
  arm = [_id(model, mujoco.mjtObj.mjOBJ_JOINT, mjcf.joint_name(i)) for i in range(1, 8)]
  np.testing.assert_allclose(model.jnt_range[arm, 1], R.joint_limits)
  np.testing.assert_allclose(model.jnt_range[arm, 0], -np.asarray(R.joint_limits))


def test_collision_and_visual_geoms(model):
  spheres = [_id(model, mujoco.mjtObj.mjOBJ_GEOM, mjcf.sphere_name(i)) for i in range(robot.NUM_SPHERES)]
  base = _id(model, mujoco.mjtObj.mjOBJ_GEOM, "base_cylinder")
  colliding = set(np.nonzero((model.geom_contype | model.geom_conaffinity) != 0)[0])
  assert colliding == set(spheres) | {base}
  assert np.all(model.geom_type[spheres] == mujoco.mjtGeom.mjGEOM_SPHERE)
  np.testing.assert_allclose(model.geom_size[spheres, 0], np.asarray(robot.sphere_radii()))
  assert model.geom_type[base] == mujoco.mjtGeom.mjGEOM_CYLINDER
  np.testing.assert_allclose(model.geom_size[base, :2], [R.base_radius, 0.5 * R.base_height])
  chassis = _id(model, mujoco.mjtObj.mjOBJ_GEOM, "chassis")
  np.testing.assert_allclose(2.0 * model.geom_size[chassis], R.chassis_size)
  # Self-collision: the sphere pairs and the checked spheres against the keep-out column.
  checked = robot.NUM_SPHERES - R.first_chassis_checked_sphere
  assert model.npair == len(R.self_collision_pairs) + checked


def test_fk_parity_with_robot_module(model):
  data = mujoco.MjData(model)
  spheres = [_id(model, mujoco.mjtObj.mjOBJ_GEOM, mjcf.sphere_name(i)) for i in range(robot.NUM_SPHERES)]
  base = _id(model, mujoco.mjtObj.mjOBJ_GEOM, "base_cylinder")
  keepout = _id(model, mujoco.mjtObj.mjOBJ_GEOM, "chassis_keepout")
  with jax.enable_x64(True):
    states = np.asarray(robot.random_states(jax.random.key(0), 1000), np.float64)
    expected = np.asarray(jax.vmap(robot.sphere_centres)(jnp.asarray(states, jnp.float64)))
  assert expected.dtype == np.float64
  bottom, top = mjcf.chassis_keepout(R)
  for state, centres in zip(states, expected):
    data.qpos[:] = state
    mujoco.mj_kinematics(model, data)
    np.testing.assert_allclose(data.geom_xpos[spheres], centres, atol=1e-5, rtol=0)
    np.testing.assert_allclose(data.geom_xpos[base], [state[0], state[1], 0.5 * R.base_height], atol=1e-12)
    np.testing.assert_allclose(data.geom_xpos[keepout], [state[0], state[1], 0.5 * (bottom + top)], atol=1e-12)
    np.testing.assert_allclose(data.geom_xmat[base].reshape(3, 3)[:, 2], [0, 0, 1], atol=1e-12)


def test_keepout_column_lies_below_every_reachable_sphere():
  bottom, top = mjcf.chassis_keepout(R)
  assert top == pytest.approx(R.base_height + R.chassis_margin)
  states = robot.random_states(jax.random.key(1), 2000)
  lowest = np.asarray(jax.vmap(robot.sphere_centres)(states))[..., 2] - np.asarray(robot.sphere_radii())
  assert lowest.min() > bottom


def _scene():
  walls = scene_lib.room_walls()
  boxes = walls + [((1.0, 2.0, 0.3), (0.4, 0.6, 0.6), 0.7), ((-2.0, 0.5, 0.9), (0.5, 0.3, 0.4), -1.2)]
  spheres = [((2.0, -1.0, 1.0), 0.4)]
  tilt = np.deg2rad(30.0)
  cylinders = [((-1.0, -2.0, 0.8), (np.sin(tilt), 0.0, -np.cos(tilt)), 0.25, 1.6 / np.cos(tilt))]
  return scene_lib.make_scene(boxes, spheres, cylinders, capacity=(8, 3, 2)), boxes, spheres, cylinders


def test_scene_export_places_every_real_primitive():
  scene, boxes, spheres, cylinders = _scene()
  state = np.asarray(robot.random_states(jax.random.key(2), 1)[0])
  model = mujoco.MjModel.from_xml_string(mjcf.scene_mjcf(scene, robot=True, state=state))
  data = mujoco.MjData(model)
  mujoco.mj_resetDataKeyframe(model, data, 0)
  mujoco.mj_kinematics(model, data)
  np.testing.assert_allclose(data.qpos, state, atol=1e-12)
  for i, (center, size, yaw) in enumerate(boxes):
    g = _id(model, mujoco.mjtObj.mjOBJ_GEOM, f"box_{i}")
    np.testing.assert_allclose(data.geom_xpos[g], center, atol=1e-6)
    np.testing.assert_allclose(2.0 * model.geom_size[g], size, atol=1e-6)
    np.testing.assert_allclose(data.geom_xmat[g].reshape(3, 3)[:2, 0], [np.cos(yaw), np.sin(yaw)], atol=1e-6)
  g = _id(model, mujoco.mjtObj.mjOBJ_GEOM, "sphere_0")
  np.testing.assert_allclose(model.geom_size[g, 0], spheres[0][1], atol=1e-6)
  center, axis, radius, height = cylinders[0]
  g = _id(model, mujoco.mjtObj.mjOBJ_GEOM, "cylinder_0")
  np.testing.assert_allclose(data.geom_xpos[g], center, atol=1e-6)
  np.testing.assert_allclose(model.geom_size[g, :2], [radius, 0.5 * height], atol=1e-6)
  z_axis = data.geom_xmat[g].reshape(3, 3)[:, 2]
  assert abs(abs(np.dot(z_axis, axis)) - 1.0) < 1e-6
  # Padded slots are not exported; robot geoms only collide with obstacles (bits), self pairs are explicit.
  assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, f"box_{len(boxes)}") == -1
  assert mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, "cylinder_1") == -1


def test_scene_export_without_robot_and_bad_input():
  scene, *_ = _scene()
  model = mujoco.MjModel.from_xml_string(mjcf.scene_mjcf(scene, robot=False))
  assert model.nq == 0 and model.nbody == 1
  with pytest.raises(ValueError, match="state"):
    mjcf.scene_mjcf(scene, robot=False, state=np.zeros(10))
  with pytest.raises(ValueError, match="state"):
    mjcf.scene_mjcf(scene, state=np.zeros(9))
  with pytest.raises(ValueError, match="scene"):
    mjcf.scene_mjcf(scene_lib.stack_scenes([scene, scene]))
  with pytest.raises(ValueError, match="scene.sphere_center"):
    mjcf.scene_mjcf(scene.replace(sphere_center=scene.sphere_center.at[0, 0].set(jnp.nan)))


def test_square_prisms_intersect_to_the_polygon():
  # Flats of the squares face every multiple of 2 pi / N exactly once.
  for sides in (8, 24, 32):
    yaws = mjcf.square_prism_yaws(sides)
    facing = np.sort(np.mod((yaws[:, None] + np.arange(4) * np.pi / 2).ravel(), 2 * np.pi))
    np.testing.assert_allclose(facing, 2 * np.pi * np.arange(sides) / sides, atol=1e-12)
  with pytest.raises(ValueError, match="sides"):
    mjcf.square_prism_yaws(30)
