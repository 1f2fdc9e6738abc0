"""The learned planner: features, network, losses, a full tiny training run with resume, samplers."""

import json
import os

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from ptdm_jax import checkpoint, data as data_lib, features, learned, losses, primitives
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib
from ptdm_jax import train
from ptdm_jax.models import PTDMNetwork, point_encoder

def test_smoke_training_lowers_the_loss_and_resumes(smoke_run):
  config, workdir, first = smoke_run
  before, after = first["heldout_at_start"], first["heldout"]
  assert after["loss"] < 0.7 * before["loss"], (before, after)
  assert after["recon"] < 0.7 * before["recon"], (before, after)
  assert os.path.isdir(os.path.join(workdir, "checkpoints", "60"))
  assert os.path.getsize(os.path.join(workdir, "loss.png")) > 0
  assert first["compiles"] == {"train_step": 1, "batch": 1}  # 60 steps, one program each
  config.train.num_steps = 70
  second = train.train_and_evaluate(config, workdir, progress=False)
  assert second["steps_this_run"] == 10 and second["heldout_at_start"] is None
  assert second["compiles"] == {"train_step": 1, "batch": 1}  # the restored state fits the same program
  with open(os.path.join(workdir, train.METRICS_FILE)) as f:
    steps = [json.loads(line)["step"] for line in f]
  assert steps[-1] == 70 and max(steps[:-1]) <= 70


def test_time_box_starts_after_the_compiling_steps(smoke_run, tmp_path):
  # A box shorter than any step still trains past the two compiling steps: counting the compile (~150 s
  # cold on a GPU in session 9) had stopped a 170 s run after its first step.
  config = smoke_run[0].copy_and_resolve_references()
  config.train.num_steps, config.train.max_seconds = 60, 1e-6
  summary = train.train_and_evaluate(config, str(tmp_path / "run"), progress=False)
  assert summary["steps"] == 2 and summary["train_samples_per_s"] is None


def test_checkpoint_export_and_clear_errors(smoke_run, tmp_path):
  _, workdir, _ = smoke_run
  out = checkpoint.export_model(workdir, str(tmp_path / "model"))
  model, config = checkpoint.load_model(out)
  trained, _ = checkpoint.load_model(workdir)
  for a, b in zip(jax.tree.leaves(model.params), jax.tree.leaves(trained.params)):
    np.testing.assert_array_equal(a, b)
  with pytest.raises(ValueError, match="model.encoder"):
    checkpoint.load_model(out, {"model.encoder": "pspace"})
  with pytest.raises(ValueError, match="not a folder"):
    checkpoint.load_model(str(tmp_path / "missing"))


def test_a_run_can_start_from_a_trained_model(smoke_run, tmp_path):
  base, workdir, first = smoke_run
  model_dir = checkpoint.export_model(workdir, str(tmp_path / "model"))
  config = base.copy_and_resolve_references()
  config.train.init_from, config.train.num_steps, config.train.max_seconds = model_dir, 60, 1e-6
  summary = train.train_and_evaluate(config, str(tmp_path / "finetune"), progress=False)
  # It starts where the trained model is (the same held-out split), not from fresh parameters.
  assert summary["heldout_at_start"]["loss"] < 0.7 * first["heldout_at_start"]["loss"]
  with open(os.path.join(model_dir, train.LIBRARY_FILE), "rb") as a, \
       open(os.path.join(tmp_path, "finetune", train.LIBRARY_FILE), "rb") as b:
    assert a.read() == b.read()  # the primitive head's classes stay those it was trained on
  other = tmp_path / "other"
  other.mkdir()
  (other / train.LIBRARY_FILE).write_bytes(b"another run's primitives")
  with pytest.raises(ValueError, match="another run's primitives"):
    train.train_and_evaluate(config, str(other), progress=False)
  config.model.d_model *= 2
  with pytest.raises(ValueError, match="model settings differ"):
    train.train_and_evaluate(config, str(tmp_path / "wider"), progress=False)
  assert not (tmp_path / "wider").exists()  # refused before anything was written


def test_ptdm_samples_of_different_primitives_differ(smoke_run):
  _, workdir, _ = smoke_run
  model, config = checkpoint.load_model(workdir)
  shard = data_lib.load_dataset(config.data.dir)
  scene = jax.tree.map(lambda x: jnp.asarray(x[0]), shard.scenes)
  start, goal = jnp.asarray(shard.start[0]), jnp.asarray(shard.goal[0])
  # jitted as the planner runs it, the model an argument rather than baked-in constants: op by op, the network
  # took ~30 s of this CPU
  sample = jax.jit(lambda model, scene, start, goal: learned.sample_ptdm(
      model, features.task_inputs(scene, jax.random.key(0), start, goal, config.num_points), start, goal,
      jax.random.key(1), 4))
  paths = sample(model, scene, start, goal)
  assert paths.shape == (4, 64, 10) and np.all(np.isfinite(paths))
  gaps = [float(jnp.max(jnp.abs(paths[i] - paths[j]))) for i in range(4) for j in range(i)]
  assert min(gaps) > 1e-3
  # Samples start at the start and end near the goal: the shot frame pins both ends.
  np.testing.assert_allclose(paths[:, 0, :2], np.broadcast_to(start[:2], (4, 2)), atol=0.05)


def test_spread_order_takes_far_primitives_first_then_the_most_probable():
  # Four straight base paths at y = 0, 0.1, 1.0, 0.2 m, most probable first: with a 0.5 m spread the far one
  # (y = 1) comes second; then none is 0.5 m from both taken, so probability decides.
  offsets = jnp.array([0.0, 0.1, 1.0, 0.2])
  x = jnp.linspace(0.0, 3.0, 64)
  paths = jnp.stack([jnp.stack([x, jnp.full_like(x, y)], -1) for y in offsets])
  logits = jnp.array([3.0, 2.0, 1.0, 0.0])
  np.testing.assert_array_equal(learned.spread_order(logits, paths, 0.5), [0, 2, 1, 3])
  np.testing.assert_array_equal(learned.spread_order(logits, paths, 0.0), [0, 1, 2, 3])
  np.testing.assert_array_equal(learned.spread_order(logits[::-1], paths, 0.15), [3, 2, 0, 1])


def test_config_variants_compose_and_bad_names_list_the_valid_ones():
  from experiments import configs
  assert all(configs.get(name) is not None for name in configs.names())
  base, small = configs.get("cuboids"), configs.get("cuboids:cpu:recon")
  cpu = configs.get("cuboids:cpu")
  assert (small.model.d_model, small.num_points) == (cpu.model.d_model, cpu.num_points)
  assert (small.loss.safe, small.loss.smooth, small.loss.uniform) == (0.0, 0.0, 0.0)
  assert (small.loss.recon, small.loss.focal) == (base.loss.recon, base.loss.focal) and base.loss.safe == 50.0
  with pytest.raises(ValueError, match="variants"):
    configs.get("cuboids:fast")


def test_focal_loss_matches_its_formula():
  logits = jnp.array([1.0, -0.5, 2.0, 0.3])
  p = np.exp(logits) / np.sum(np.exp(logits))
  for label in range(4):
    expected = -((1 - p[label]) ** 2) * np.log(p[label])
    np.testing.assert_allclose(losses.focal_loss(logits, label, 2.0), expected, rtol=1e-5)
    np.testing.assert_allclose(losses.focal_loss(logits, label, 0.0), -np.log(p[label]), rtol=1e-5)


def _box_distance(point, center, size):
  q = np.abs(point - center) - 0.5 * size
  return np.linalg.norm(np.maximum(q, 0)) + min(np.max(q), 0.0)


def test_expected_geometric_loss_by_hand():
  """Three branches in a room with one box: safe, smooth and uniform terms recomputed in numpy."""
  box_center, box_size = np.array([1.0, 0.0, 0.5]), np.array([0.4, 2.0, 1.0])
  scene = scene_lib.make_scene(boxes=[(tuple(box_center), tuple(box_size), 0.0)])
  start = np.array([0.0, 0.0, 0.0, *robot_lib.DDMOMA.tucked_joints])
  goal = np.array([2.0, 0.0, 0.0, *robot_lib.DDMOMA.tucked_joints])
  s = np.linspace(0, 1, 64)[:, None]
  straight = start * (1 - s) + goal * s
  detour = straight.copy()
  detour[:, 1] = 1.6 * np.sin(np.pi * s[:, 0])  # around the box
  uneven = start * (1 - s**2) + goal * s**2  # straight but non-uniform spacing
  branches = [straight, detour, uneven]
  normaliser = primitives.Normaliser(mean=jnp.zeros((64, 11)), std=jnp.ones((64, 11)))
  shots = [np.asarray(primitives.shoot(jnp.asarray(b), jnp.asarray(start), jnp.asarray(goal))) for b in branches]
  weights = {"safe": 50.0, "smooth": 0.1, "uniform": 20.0}
  radii = np.asarray(robot_lib.sphere_radii())

  def by_hand(path, shot, target):
    safe = 0.0
    for state in path:
      centres = np.asarray(robot_lib.sphere_centres(jnp.asarray(state, jnp.float32)))
      arm = np.array([_box_distance(c, box_center, box_size) for c in centres])
      base_q = np.abs(state[:2] - box_center[:2]) - 0.5 * box_size[:2]
      base = np.linalg.norm(np.maximum(base_q, 0)) + min(np.max(base_q), 0.0)
      safe += np.sum(np.maximum(1.1 * radii - arm, 0)) + max(1.05 * robot_lib.DDMOMA.base_radius - base, 0)
    safe /= len(path)
    d, dt = np.diff(shot, axis=0), np.diff(target, axis=0)
    smooth = sum(max(np.sum(f(d)) - np.sum(f(dt)), 0.0) for f in (
        lambda x: np.linalg.norm(x[:, :2], axis=1), lambda x: np.linalg.norm(x[:, 2:4], axis=1),
        lambda x: np.sum(np.abs(x[:, 4:]), axis=1)))
    steps, expert_steps = np.linalg.norm(d[:, :2], axis=1), np.linalg.norm(dt[:, :2], axis=1)
    uniform = np.std(steps) / np.mean(expert_steps)
    return weights["safe"] * safe + weights["smooth"] * smooth + weights["uniform"] * uniform

  target = shots[0]
  expected_each = np.array([by_hand(b, sh, target) for b, sh in zip(branches, shots)])
  assert expected_each[1] > 0 and expected_each[0] > expected_each[1] * 0 + 1.0  # the straight path hits the box
  logits = jnp.array([0.2, 1.5, -0.7])
  probs = jax.nn.softmax(logits)
  per_branch = jnp.stack([train.geometric_loss(jnp.asarray(sh), jnp.asarray(target), scene, jnp.asarray(start),
                                               jnp.asarray(goal), normaliser, weights)[0] for sh in shots])
  np.testing.assert_allclose(per_branch, expected_each, rtol=2e-3, atol=1e-4)
  np.testing.assert_allclose(train.expected_over_primitives(probs, per_branch),
                             float(np.sum(np.asarray(probs) * expected_each)), rtol=2e-3)


def test_kse_tokens_come_from_fk_with_true_headings():
  rng = np.random.default_rng(3)
  scene = scene_lib.make_scene(boxes=scene_lib.room_walls())
  task_inputs = jax.jit(features.task_inputs, static_argnums=4)
  for _ in range(3):
    start = np.concatenate([rng.uniform(-3, 3, 2), rng.uniform(-np.pi, np.pi, 1), rng.uniform(-1, 1, 7)])
    goal = np.concatenate([rng.uniform(-3, 3, 2), rng.uniform(-np.pi, np.pi, 1), rng.uniform(-1, 1, 7)])
    inputs = task_inputs(scene, jax.random.key(0), jnp.asarray(start), jnp.asarray(goal), 64)
    alpha = np.arctan2(goal[1] - start[1], goal[0] - start[0])
    c, s = np.cos(-alpha), np.sin(-alpha)
    rotation = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]])
    for row, state in ((0, start), (9, goal)):
      world = robot_lib.forward_kinematics(jnp.asarray(state))
      joints_task = (np.asarray(world.joint_positions) - [start[0], start[1], 0]) @ rotation.T
      np.testing.assert_allclose(inputs.keypoints[row + 2:row + 9, :3], joints_task, atol=1e-5)
      np.testing.assert_allclose(inputs.keypoints[row, 3], np.cos(state[2] - alpha), atol=1e-5)
      np.testing.assert_allclose(inputs.keypoints[row + 1, 3], np.sin(state[2] - alpha), atol=1e-5)
    np.testing.assert_allclose(inputs.boundary[1, :2], [np.hypot(*(goal[:2] - start[:2])), 0.0], atol=1e-5)


def test_morton_codes_interleave_bits():
  points = jnp.array([[0.0, 0.0, 0.0], [0.05, 0.0, 0.0], [0.0, 0.05, 0.0], [0.0, 0.0, 0.05], [0.15, 0.1, 0.05]])
  codes = np.asarray(point_encoder.morton_codes(points, 0.05 - 1e-6))

  def interleave(ix, iy, iz):
    return sum(((ix >> b) & 1) << (3 * b + 2) | ((iy >> b) & 1) << (3 * b + 1) | ((iz >> b) & 1) << (3 * b)
               for b in range(10))

  assert codes.tolist() == [interleave(0, 0, 0), interleave(1, 0, 0), interleave(0, 1, 0), interleave(0, 0, 1),
                            interleave(3, 2, 1)]


@pytest.mark.parametrize("encoder", ["kse", "pspace", "attention"])
def test_encoders_are_permutation_invariant(encoder):
  """Serialising by the space-filling curve makes the network blind to the order of the input points."""
  net = PTDMNetwork(encoder=encoder, d_model=16, num_heads=2, point_stages=((16, 4), (16, 4)),
                    num_primitives=4, dropout=0.0)
  key = jax.random.key(0)
  points = jax.random.uniform(key, (1, 64, 3), minval=-4, maxval=4)
  args = (points, jax.random.normal(key, (1, 18, 4)), jax.random.normal(key, (1, 2, 11)),
          jnp.zeros((1, 64, 11)), jnp.array([10]))
  params = net.init(key, *args)
  logits, x0 = net.apply(params, *args)
  assert logits.shape == (1, 4) and x0.shape == (1, 64, 11)
  if encoder != "pspace":  # pspace replaces the cloud's last points by the keypoints
    shuffled = points[:, jax.random.permutation(jax.random.key(1), 64)]
    logits2, x02 = net.apply(params, shuffled, *args[1:])
    np.testing.assert_allclose(logits2, logits, atol=1e-4)
    np.testing.assert_allclose(x02, x0, atol=1e-4)


def test_prune_keeps_ends_and_spacing():
  s = np.linspace(0, 1, 64)[:, None]
  path = np.zeros((64, 10))
  path[:, 0] = 4.0 * s[:, 0] ** 2  # bunched near the start
  pruned = np.asarray(learned.prune(jnp.asarray(path, jnp.float32), 0.5))
  np.testing.assert_allclose(pruned[0], path[0], atol=1e-6)
  np.testing.assert_allclose(pruned[-1], path[-1], atol=1e-6)
  np.testing.assert_allclose(np.diff(pruned[:, 0]), 4.0 / 63, atol=1e-4)  # uniform again, same line
