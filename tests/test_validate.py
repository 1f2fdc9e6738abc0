"""The MJX referee against exact geometry, against MuJoCo on the CPU, batched scenes, masks and input checks.

Exact reference (independent of MJX):
- arm spheres: `scene.scene_sdf` at each centre minus the radius (exact for every primitive);
- base vs boxes and spheres: `scene.base_sdf` minus the base radius (exact there: upright boxes' footprints,
  spheres' nearest cross-section);
- base vs tilted cylinders: `base_sdf` is only a bound for them (3-D distances at four heights), so the test
  minimises the cylinder's exact SDF over the base solid instead. The SDF of a convex set is convex, so this
  is a convex problem; projected gradient descent gives its minimum, which is the gap when positive and
  negative exactly when the solids overlap;
- self: sphere-pair distances and each checked sphere's SDF to the keep-out column.

The referee's cylinders are circumscribed prisms (a few mm larger), so states whose exact clearance is
within BAND (1 cm) of zero are not compared. Sphere-sphere pairs are exact in MJX, so for self-collision
the band applies to the keep-out column only: pair (5, 7) is 3.5 mm apart in every state (sphere 5 sits on
joint 4, sphere 7 one link length from it), so a 1 cm band on the overall minimum would exclude every
collision-free state.
"""

from types import SimpleNamespace

import jax
import jax.numpy as jnp
import jaxlib
import mujoco
import numpy as np
import pytest
from mujoco import mjx

from ptdm_jax import benchmarking, geometry, mjcf, robot, validate
from ptdm_jax import scene as scene_lib

R = robot.DDMOMA
BAND = 0.01
HALF = 2.5  # a small, crowded room, so that many states are near contact
CAPACITY = (12, 6, 6)
NUM_STATES = 1000
# Few base candidates, so that the exhaustive re-check of overflowing states is exercised too.
CANDIDATES = (2, 1)


def crowded_scene(seed: int) -> scene_lib.Scene:
  """Walls, grounded and low-floating yawed boxes, spheres, cylinders tilted up to 45 degrees."""
  rng = np.random.default_rng(seed)
  lo, hi = (-HALF, -HALF, 0.0), (HALF, HALF, 1.6)
  boxes = list(scene_lib.room_walls(lo, hi))
  for i in range(8):
    size = rng.uniform(0.2, 0.8, 3)
    z = 0.5 * size[2] + (0.0 if i % 2 == 0 else rng.uniform(0.0, 0.8))
    boxes.append(((*rng.uniform(-HALF + 0.3, HALF - 0.3, 2), z), tuple(size), rng.uniform(-np.pi, np.pi)))
  spheres = [((*rng.uniform(-HALF, HALF, 2), rng.uniform(0.2, 1.6)), rng.uniform(0.15, 0.4)) for _ in range(6)]
  cylinders = []
  for _ in range(6):
    tilt, heading = rng.uniform(0.0, np.pi / 4), rng.uniform(-np.pi, np.pi)
    axis = (np.sin(tilt) * np.cos(heading), np.sin(tilt) * np.sin(heading), np.cos(tilt))
    cylinders.append(((*rng.uniform(-HALF, HALF, 2), 0.8), axis, rng.uniform(0.1, 0.3), 1.6 / np.cos(tilt)))
  return scene_lib.make_scene(boxes, spheres, cylinders, capacity=CAPACITY, bounds_min=lo, bounds_max=hi)


def base_cylinder_gap(xy, center, axis, radius, height, iters=400):
  """Minimum over the base solid of the cylinder's exact SDF (convex), by projected gradient descent."""
  def project(p):
    d = p[:2] - xy
    n = jnp.linalg.norm(d)
    d = jnp.where(n > R.base_radius, d * R.base_radius / jnp.maximum(n, 1e-12), d)
    return jnp.concatenate([xy + d, jnp.clip(p[2:], 0.0, R.base_height)])

  sdf = lambda p: geometry.cylinder_sdf(p, center, axis, radius, height)

  def step(carry, k):
    p, best = carry
    p = project(p - 0.2 * 0.98**k * jax.grad(sdf)(p))
    return (p, jnp.minimum(best, sdf(p))), None

  p0 = project(center)
  (_, best), _ = jax.lax.scan(step, (p0, sdf(p0)), jnp.arange(iters))
  return best


@jax.jit
def exact_clearances(scene, states):
  """Per state: scene clearance, the base-vs-cylinder part of it, sphere-pair and keep-out clearances (m)."""
  centres = jax.vmap(robot.sphere_centres)(states)
  radii = robot.sphere_radii()
  arm = jax.vmap(jax.vmap(scene_lib.scene_sdf, (None, 0)), (None, 0))(scene, centres) - radii
  no_cylinders = scene.replace(cylinder_mask=jnp.zeros_like(scene.cylinder_mask))
  base = jax.vmap(scene_lib.base_sdf, (None, 0, None))(no_cylinders, states[:, :2], R.base_height) - R.base_radius
  per_cylinder = jax.vmap(lambda xy: jax.vmap(base_cylinder_gap, (None, 0, 0, 0, 0))(
      xy, scene.cylinder_center, scene.cylinder_axis, scene.cylinder_radius, scene.cylinder_height))(states[:, :2])
  base_cyl = jnp.where(scene.cylinder_mask, per_cylinder, scene_lib.FAR).min(axis=1)
  scene_clear = jnp.minimum(arm.min(axis=1), jnp.minimum(base, base_cyl))
  pairs = R.self_collision_pairs
  pair = (jnp.linalg.norm(centres[:, pairs[:, 0]] - centres[:, pairs[:, 1]], axis=-1)
          - radii[pairs[:, 0]] - radii[pairs[:, 1]])
  bottom, top = mjcf.chassis_keepout(R)
  first = R.first_chassis_checked_sphere

  def keepout(state, c, r):
    middle = jnp.array([state[0], state[1], 0.5 * (bottom + top)])
    return geometry.cylinder_sdf(c, middle, jnp.array([0.0, 0.0, 1.0]), R.base_radius, top - bottom) - r

  keep = jax.vmap(lambda s, cs: jax.vmap(keepout, (None, 0, 0))(s, cs[first:], radii[first:]))(states, centres)
  return scene_clear, base_cyl, pair, keep


@pytest.fixture(scope="module")
def scene():
  return crowded_scene(0)


@pytest.fixture(scope="module")
def referee():
  return validate.make_referee(CAPACITY, candidates=CANDIDATES)


@pytest.fixture(scope="module")
def states():
  return np.asarray(robot.random_states(jax.random.key(7), NUM_STATES, half_extent=HALF - 0.2))


@pytest.fixture(scope="module")
def flags(referee, scene, states):
  return referee.check_detailed(scene, states)


@pytest.fixture(scope="module")
def exact(scene, states):
  scene_clear, base_cyl, pair, keep = (np.asarray(x) for x in exact_clearances(scene, jnp.asarray(states)))
  self_clear = np.minimum(pair.min(axis=1), keep.min(axis=1))
  self_ambiguous = (np.abs(pair) < 1e-4).any(axis=1) | (np.abs(keep) < BAND).any(axis=1)
  return dict(scene=scene_clear, base_cyl=base_cyl, self=self_clear, self_ambiguous=self_ambiguous)


def test_contact_order_matches_the_driver(referee):
  def geoms(qpos):
    contact = mjx.collision(referee.model, mjx.kinematics(referee.model, referee.data.replace(qpos=qpos)))
    return contact._impl.contact.geom1, contact._impl.contact.geom2

  got = jax.jit(geoms, compiler_options=validate.xla_options())(referee.data.qpos)
  expected = validate.driver_contact_geoms(referee.mj_model)
  np.testing.assert_array_equal(np.asarray(got[0]), expected[0])
  np.testing.assert_array_equal(np.asarray(got[1]), expected[1])


def test_cpu_compile_options_are_ones_this_xla_accepts():
  # jaxlib 0.11 dropped the legacy-emitter option that 0.10 needs: an unknown option must not reach a compile.
  assert not validate._has_compile_option("xla_no_such_option_for_this_test", True)
  options = validate.xla_options()
  assert options is None or all(validate._has_compile_option(*item) for item in options.items())
  if jax.default_backend() == "cpu" and tuple(int(v) for v in jaxlib.__version__.split(".")[:2]) < (0, 11):
    assert options == {"xla_cpu_use_fusion_emitters": False}  # where it exists, the option must not be lost
  assert jax.jit(lambda x: 2 * x, compiler_options=options)(1.5) == 3.0
  assert validate.xla_options({}) is None and validate.xla_options({"a": 1}) == {"a": 1}


def test_the_referee_leaves_no_product_at_the_default_precision(referee, scene, states, product_precisions):
  # MJX's own products included: at the default a GPU may round them to TF32 (~2 mm at 5 m; results/tf32_s41).
  # The few that MJX itself asks for at Precision.HIGH (its box meshes' vertices) stay as MJX chose.
  fields = referee._scene_fields(jax.tree.map(lambda x: jnp.asarray(x)[None], scene))
  precisions = product_precisions(referee._state_flags, jax.tree.map(lambda x: jnp.repeat(x, 4, 0), fields),
                                  jnp.asarray(states[:4]))
  highest = (jax.lax.Precision.HIGHEST, jax.lax.Precision.HIGHEST)
  assert sum(p == highest for p in precisions) > 100
  assert all(p is not None and jax.lax.Precision.DEFAULT not in p for p in precisions)


def test_prism_hull_is_the_circumscribed_polygon():
  topo = validate.prism_topology(32)
  info = validate.prism_info(topo, jnp.zeros(3), jnp.eye(3), jnp.float32(0.4), jnp.float32(0.1))
  vert, face, normal = (np.asarray(x) for x in (info.vert, info.face, info.face_normal))
  np.testing.assert_allclose(np.linalg.norm(normal, axis=1), 1.0, atol=1e-6)
  # Every face is planar with its normal pointing out; the sides' flats touch the circle of radius 0.4.
  offsets = np.einsum("fvk,fk->fv", face, normal)
  np.testing.assert_allclose(offsets, offsets[:, :1].repeat(offsets.shape[1], 1), atol=1e-6)
  np.testing.assert_allclose(offsets[:32, 0], 0.4, atol=1e-6)
  np.testing.assert_allclose(offsets[32:, 0], 0.1, atol=1e-6)
  assert np.all(vert @ normal.T <= offsets[:, 0] + 1e-6)  # convex: all vertices behind every face
  edge_ends = vert[np.asarray(info.edge)]
  # Each edge lies on both faces it separates.
  for (a, b), (n1, n2) in zip(edge_ends, np.asarray(info.edge_face_normal)):
    for n in (n1, n2):
      f = np.argmin(np.linalg.norm(normal - n, axis=1))
      assert abs(a @ n - offsets[f, 0]) < 1e-6 and abs(b @ n - offsets[f, 0]) < 1e-6


def test_scene_flags_agree_with_exact_geometry(flags, exact):
  clear = exact["scene"]
  compared = np.abs(clear) > BAND
  agree = (clear[compared] < 0) == flags.scene_collision[compared]
  assert compared.sum() > 0.9 * NUM_STATES
  assert agree.mean() >= 0.995, np.nonzero(compared)[0][~agree][:20]
  # The comparison covers both verdicts and the base against tilted cylinders in particular.
  assert 0.2 < (clear[compared] < 0).mean() < 0.9
  assert (exact["base_cyl"][compared] < -BAND).sum() >= 20
  # Some states had more near obstacles than CANDIDATES and were re-checked against every slot.
  assert flags.base_overflow.sum() > 0


def test_self_flags_agree_with_exact_geometry(flags, exact):
  compared = ~exact["self_ambiguous"]
  agree = (exact["self"][compared] < 0) == flags.self_collision[compared]
  assert compared.sum() > 0.8 * NUM_STATES
  assert agree.mean() >= 0.995, np.nonzero(compared)[0][~agree][:20]
  assert 0.2 < (exact["self"][compared] < 0).mean() < 0.9


def _cpu_flags(scene, states):
  """MuJoCo (C, native cylinders) on the exported scene: penetrating robot-obstacle and self contacts."""
  model = mujoco.MjModel.from_xml_string(mjcf.scene_mjcf(scene, robot=True))
  data = mujoco.MjData(model)
  robot_geoms = set(np.nonzero(model.geom_bodyid > 0)[0])
  out = np.zeros((len(states), 2), bool)
  for i, state in enumerate(states):
    data.qpos[:] = state
    mujoco.mj_kinematics(model, data)
    mujoco.mj_collision(model, data)
    for c in data.contact[:data.ncon]:
      if c.dist < 0:
        is_self = c.geom1 in robot_geoms and c.geom2 in robot_geoms
        out[i, int(is_self)] = True
  return out[:, 0], out[:, 1]


def test_agrees_with_mujoco_on_the_cpu(scene, states, flags, exact):
  rows = np.arange(300)
  cpu_scene, cpu_self = _cpu_flags(scene, states[rows])
  compared = np.abs(exact["scene"][rows]) > BAND
  assert (cpu_scene == flags.scene_collision[rows])[compared].mean() >= 0.995
  compared = ~exact["self_ambiguous"][rows]
  assert (cpu_self == flags.self_collision[rows])[compared].mean() >= 0.995


def test_two_scenes_in_one_call_match_each_alone(referee, scene, states, flags):
  other = crowded_scene(1)
  rows = states[:32]
  batched = referee.check_detailed(scene_lib.stack_scenes([scene, other]), np.stack([rows, rows]))
  alone = referee.check_detailed(other, rows)
  np.testing.assert_array_equal(batched.scene_collision[0], flags.scene_collision[:32])
  np.testing.assert_array_equal(batched.self_collision[0], flags.self_collision[:32])
  np.testing.assert_array_equal(batched.scene_collision[1], alone.scene_collision)
  np.testing.assert_array_equal(batched.self_collision[1], alone.self_collision)
  # The scenes differ, so the substitution did something.
  assert (batched.scene_collision[0] != batched.scene_collision[1]).any()
  # Only the states marked in `where` are checked (e.g. ragged rows: trajectories padded to one length).
  where = np.arange(32)[None, :] < np.array([32, 20])[:, None]
  ragged = referee.check_detailed(scene_lib.stack_scenes([scene, other]), np.stack([rows, rows]), where=where)
  np.testing.assert_array_equal(ragged.scene_collision[0], batched.scene_collision[0])
  np.testing.assert_array_equal(ragged.scene_collision[1, :20], batched.scene_collision[1, :20])
  assert not ragged.scene_collision[1, 20:].any() and not ragged.self_collision[1, 20:].any()
  with pytest.raises(ValueError, match="where: expected a boolean array of shape"):
    referee.check(scene_lib.stack_scenes([scene, other]), np.stack([rows, rows]), where=where[:1])


def test_masked_slots_are_ignored(referee, scene, states):
  rows = states[:32]
  # Mask the last slot of each kind, then move those slots right onto the robot: nothing may change.
  masked = scene.replace(box_mask=scene.box_mask.at[-1].set(False), sphere_mask=scene.sphere_mask.at[-1].set(False),
                         cylinder_mask=scene.cylinder_mask.at[-1].set(False))
  on_robot = jnp.asarray([rows[0, 0], rows[0, 1], 0.5])
  moved = masked.replace(
      box_center=scene.box_center.at[-1].set(on_robot), box_size=scene.box_size.at[-1].set(1.0),
      sphere_center=scene.sphere_center.at[-1].set(on_robot), sphere_radius=scene.sphere_radius.at[-1].set(1.0),
      cylinder_center=scene.cylinder_center.at[-1].set(on_robot), cylinder_radius=scene.cylinder_radius.at[-1].set(1.0))
  expected = referee.check(masked, rows)[0]
  np.testing.assert_array_equal(referee.check(moved, rows)[0], expected)
  shown = moved.replace(sphere_mask=moved.sphere_mask.at[-1].set(True))
  assert referee.check(shown, rows)[0][0]  # the robot at rows[0] is inside it


def test_bad_inputs_name_the_field(referee, scene, states):
  with pytest.raises(ValueError, match="states: expected shape"):
    referee.check(scene, states[:, :9])
  bad = states[:5].copy()
  bad[3, 4] = np.nan
  with pytest.raises(ValueError, match=r"states\[3\]: contains NaN"):
    referee.check(scene, bad)
  with pytest.raises(ValueError, match=r"states: contains NaN or infinity"):
    referee.check(scene, np.full(10, np.inf))
  beyond = states[:2].copy()
  beyond[1, 5] = 10.0
  with pytest.raises(ValueError, match=r"states\[1\]: joint q3"):
    referee.check(scene, beyond)
  with pytest.raises(ValueError, match="scenes: capacity"):
    referee.check(scene_lib.make_scene([((0, 0, 0.5), (1, 1, 1), 0.0)]), states[:2])
  with pytest.raises(ValueError, match="scene.cylinder_axis"):
    referee.check(scene.replace(cylinder_axis=scene.cylinder_axis.at[0, 1].set(jnp.nan)), states[:2])
  with pytest.raises(ValueError, match="scene.box_size"):
    referee.check(scene.replace(box_size=scene.box_size.at[0, 1].set(0.0)), states[:2])
  with pytest.raises(ValueError, match=r"states: with 2 scenes"):
    referee.check(scene_lib.stack_scenes([scene, scene]), states[:3])


def test_check_states_and_benchmark(scene, states, flags):
  got_scene, got_self = validate.check_states(scene, states[:4], candidates=CANDIDATES)
  np.testing.assert_array_equal(got_scene, flags.scene_collision[:4])
  np.testing.assert_array_equal(got_self, flags.self_collision[:4])
  assert validate.benchmark_referee(64, scene=scene, repeats=1, candidates=CANDIDATES, verbose=False) > 0


def test_calls_are_padded_to_few_shapes():
  # Short calls: a power of two of at least MIN_CHUNK. Long calls: every chunk max_chunk, the last included.
  assert list(validate._chunks(10, 4096)) == [(0, 10, validate.MIN_CHUNK)]
  assert list(validate._chunks(100, 4096)) == [(0, 100, 128)]
  assert list(validate._chunks(9000, 4096)) == [(0, 4096, 4096), (4096, 4096, 4096), (8192, 808, 4096)]


def test_strict_successes_match_each_plan_checked_alone(scene, states, flags):
  """Plans of different lengths in two scenes, checked together, against each state's flags checked alone."""
  hit = flags.scene_collision | flags.self_collision
  free, colliding = np.nonzero(~hit)[0], np.nonzero(hit)[0]
  other = crowded_scene(1)
  other_free = np.nonzero(~np.logical_or(*validate.check_states(other, states[:600], candidates=CANDIDATES)))[0]
  # The zeros that pad a short plan to its group's length collide in `other`: only the mask keeps them out.
  assert np.any(validate.check_states(other, np.zeros((1, robot.STATE_DIM)), candidates=CANDIDATES))
  plans = [(scene, free[:30], True), (scene, np.r_[free[:10], colliding[:1]], True), (scene, free[:5], False),
           (other, other_free[:25], True), (other, other_free[25:28], True)]
  assert len(other_free) >= 28
  problems = [SimpleNamespace(scene=s) for s, _, _ in plans]
  outputs = [SimpleNamespace(success=verdict, states=states[rows]) for _, rows, verdict in plans]
  expected = [True, False, False, True, True]  # a planner's failure stays one
  # Two plans a call: the last call holds the 25- and 3-state plans in `other`, the short one padded.
  got = benchmarking.strict_successes(problems, outputs, CAPACITY, plans_per_call=2)
  np.testing.assert_array_equal(got, expected)
  assert [benchmarking.strict_success(p, o, CAPACITY) for p, o in zip(problems, outputs)] == expected
  with pytest.raises(ValueError, match=r"outputs\[1\]: a successful plan without states"):
    benchmarking.strict_successes(problems[:2], [outputs[0], SimpleNamespace(success=True, states=states[:0])])
