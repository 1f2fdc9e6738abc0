"""Training and evaluation of the learned planner: `train_and_evaluate(config, workdir)`.

The whole dataset lives on the device; each step draws a batch of indices inside the jitted step,
re-samples the point clouds from the scene parameters, and updates the parameters. Data parallel over
every local device through `jax.sharding`: the batch axis is split over a 1-D mesh, parameters and
optimiser state are replicated (the same code with one device).

workdir holds: config.json, primitives.npz (library + normaliser), checkpoints/ (orbax), metrics.jsonl,
loss.png, eval.json.
"""

from __future__ import annotations

import filecmp
import functools
import json
import os
import shutil
import sys
import time
from typing import Any

import flax
import jax
import jax.numpy as jnp
import ml_collections
import numpy as np
import optax
import orbax.checkpoint as ocp
from jax.sharding import NamedSharding, PartitionSpec as P
from tqdm import tqdm

from ptdm_jax import clearance, data as data_lib, diffusion, features, learned, losses, primitives
from ptdm_jax import scene as scene_lib
from ptdm_jax.models import PTDMNetwork
from ptdm_jax.models import network as network_lib

MODES = ("ptdm", "ddpm")
CONFIG_FILE, LIBRARY_FILE, METRICS_FILE = "config.json", "primitives.npz", "metrics.jsonl"


@flax.struct.dataclass
class Split:
  """One split of the dataset on the device, leading axis S."""
  scenes: scene_lib.Scene
  start: jax.Array  # (S, 10)
  goal: jax.Array  # (S, 10)
  target: jax.Array  # (S, 64, 11) standardised shot paths
  label: jax.Array  # (S,) ground-truth primitive

  def __len__(self) -> int:
    return int(self.start.shape[0])


@flax.struct.dataclass
class TrainState:
  step: jax.Array
  params: Any
  opt_state: Any


def make_network(config: ml_collections.ConfigDict) -> PTDMNetwork:
  m = config.model
  return PTDMNetwork(encoder=m.encoder, d_model=m.d_model, num_heads=m.num_heads,
                     point_stages=tuple(tuple(s) for s in m.point_stages), fusion_layers=m.fusion_layers,
                     denoiser_layers=m.denoiser_layers, num_primitives=config.primitives.num,
                     dropout=m.dropout)


def make_optimizer(config) -> optax.GradientTransformation:
  return optax.chain(optax.clip_by_global_norm(config.train.grad_clip), optax.adam(config.train.learning_rate))


def make_schedule(config) -> diffusion.Schedule:
  return diffusion.linear_schedule(config.diffusion.num_train_steps)


def _check_config(config) -> None:
  if config.diffusion.mode not in MODES:
    raise ValueError(f"diffusion.mode: {config.diffusion.mode!r} is not one of {MODES}")
  if config.train.batch_size % jax.device_count():
    raise ValueError(f"train.batch_size: {config.train.batch_size} is not divisible by the "
                     f"{jax.device_count()} devices")


# ----------------------------------------------------------------------------------------------------------
# Data


def _shoot_all(path, start, goal):
  return jax.jit(jax.vmap(primitives.shoot))(jnp.asarray(path), jnp.asarray(start), jnp.asarray(goal))


def load_data(config, workdir: str) -> tuple[Split, Split, primitives.PrimitiveLibrary, primitives.Normaliser]:
  """Reads (or first generates) the expert shards; fits normaliser and primitives on the training split.

  An existing workdir keeps its saved library and normaliser so that a resumed run trains on the same targets.
  """
  directory = config.data.dir
  if not (os.path.isdir(directory) and data_lib.shard_files(directory)):
    if config.data.generate <= 0:
      raise ValueError(f"data.dir: {directory!r} holds no dataset shards; generate them with "
                       f"`python -m envgen.generate --config={config.family} --num 10000 --out {directory}` "
                       f"or set --config.data.generate=N")
    from envgen import generate  # the expert engine, only needed here
    engine = generate.Engine(config.family, generate.EngineConfig(batch=config.data.engine_batch),
                             seed=config.data.engine_seed)
    print(json.dumps(engine.run(config.data.generate, directory)), file=sys.stderr)
  shard = data_lib.load_dataset(directory)
  if config.data.max_samples:
    shard = _take(shard, np.arange(min(len(shard), config.data.max_samples)))
  num = len(shard)
  num_heldout = int(np.clip(round(config.data.heldout_fraction * num), 1, num - 1))
  order = np.random.default_rng(config.seed).permutation(num)
  train_rows, heldout_rows = order[num_heldout:], order[:num_heldout]
  shot = np.asarray(_shoot_all(shard.path, shard.start, shard.goal))

  library_path = os.path.join(workdir, LIBRARY_FILE)
  if os.path.exists(library_path):
    library, normaliser = primitives.load_library(library_path)
  else:
    normaliser = primitives.fit_normaliser(jnp.asarray(shot[train_rows]))
    library = primitives.build_library(jax.random.key(config.seed), jnp.asarray(shot[train_rows]),
                                       config.primitives.num, config.primitives.kmeans_iters)
    primitives.save_library(library_path, library, normaliser)
  labels = np.asarray(primitives.assign_many(library, jnp.asarray(shot)))
  target = np.asarray(primitives.standardise(normaliser, jnp.asarray(shot)))

  def split(rows):
    return Split(scenes=jax.tree.map(lambda x: jnp.asarray(x[rows]), shard.scenes),
                 start=jnp.asarray(shard.start[rows], jnp.float32), goal=jnp.asarray(shard.goal[rows], jnp.float32),
                 target=jnp.asarray(target[rows], jnp.float32), label=jnp.asarray(labels[rows], jnp.int32))

  return split(train_rows), split(heldout_rows), library, normaliser


def _take(shard: data_lib.Shard, rows) -> data_lib.Shard:
  return data_lib.Shard(jax.tree.map(lambda x: x[rows], shard.scenes), shard.start[rows], shard.goal[rows],
                        shard.path[rows], shard.duration[rows], shard.expert[rows], shard.problem_id[rows])


def batch_inputs(split: Split, rows: jax.Array, key: jax.Array, num_points: int):
  """Gathers rows of a split and builds their network inputs (fresh point clouds)."""
  picked = jax.tree.map(lambda x: x[rows], split)
  keys = jax.random.split(key, rows.shape[0])
  inputs = jax.vmap(features.task_inputs, (0, 0, 0, 0, None))(picked.scenes, keys, picked.start, picked.goal,
                                                              num_points)
  return picked, inputs


# ----------------------------------------------------------------------------------------------------------
# Loss


def geometric_loss(x0_standardised, target_standardised, scene, start, goal, normaliser, weights,
                   safe_stride: int = 1):
  """Weighted safe + smooth + uniform loss of one predicted path; returns (total, parts).

  The safe loss reads every `safe_stride`-th state (the exact scene SDF is the step's dearest part on CPU).
  """
  shot = primitives.unstandardise(normaliser, x0_standardised)
  target = primitives.unstandardise(normaliser, target_standardised)
  parts = {"safe": losses.safe_loss(scene, primitives.unshoot(shot, start, goal)[::safe_stride]),
           "smooth": losses.smooth_loss(shot, target), "uniform": losses.uniform_loss(shot, target)}
  return sum(weights[k] * v for k, v in parts.items()), parts


def expected_over_primitives(probs: jax.Array, per_branch: jax.Array) -> jax.Array:
  """E_{k ~ probs}[loss_k] = sum_k p_k loss_k over the last axis: the paper's expected geometric loss."""
  return jnp.sum(probs * per_branch, axis=-1)


def loss_fn(params, network, picked: Split, inputs, key, schedule, primitives_std, normaliser, config):
  """Total loss of a batch and its named parts (batch means)."""
  w = config.loss
  weights = {"safe": w.safe, "smooth": w.smooth, "uniform": w.uniform}
  k_drop, k_t, k_noise = jax.random.split(key, 3)
  rngs = {"dropout": k_drop}
  condition = network.apply(params, *inputs, train=True, method=PTDMNetwork.encode, rngs=rngs)
  batch = condition.shape[0]
  # Rematerialised: the exact-SDF safe loss over every branch would otherwise keep (batch x branches x
  # states x spheres x primitives) intermediates for the backward pass (25 GB at batch 64, 32 branches).
  geo = jax.checkpoint(functools.partial(geometric_loss, safe_stride=w.safe_stride))
  geo = jax.vmap(geo, (0, None, None, None, None, None, None))  # over branches
  geo = jax.vmap(geo, (0, 0, 0, 0, 0, None, None))  # over the batch

  if config.diffusion.mode == "ptdm":
    # Every primitive is one branch: noised at t <= truncation, denoised towards the expert path.
    logits = network.apply(params, condition, method=PTDMNetwork.classify)
    num_branches = primitives_std.shape[0]
    t = diffusion.sample_train_t(k_t, config.diffusion.truncate - 1, (batch,))
    noise = jax.random.normal(k_noise, (batch,) + primitives_std.shape)
    x_t = jax.vmap(jax.vmap(diffusion.q_sample, (None, 0, None, 0)), (None, None, 0, 0))(
        schedule, primitives_std, t, noise)
    flat = lambda x: x.reshape((batch * num_branches,) + x.shape[2:])
    x0 = network.apply(params, flat(x_t), jnp.repeat(t, num_branches), jnp.repeat(condition, num_branches, 0),
                       train=True, method=PTDMNetwork.denoise, rngs=rngs).reshape(x_t.shape)
    x0_true = jnp.take_along_axis(x0, picked.label[:, None, None, None], axis=1)[:, 0]
    recon = jnp.mean((x0_true - picked.target) ** 2)
    geo_total, parts = geo(x0, picked.target, picked.scenes, picked.start, picked.goal, normaliser, weights)
    probs = jax.nn.softmax(logits)
    expected_geo = jnp.mean(expected_over_primitives(probs, geo_total))
    parts = {k: jnp.mean(expected_over_primitives(probs, v)) for k, v in parts.items()}
    focal = jnp.mean(jax.vmap(losses.focal_loss, (0, 0, None))(logits, picked.label, w.focal_gamma))
    accuracy = jnp.mean(jnp.argmax(logits, -1) == picked.label)
  else:
    # Vanilla DDPM: Gaussian noise over the full schedule, no primitives.
    t = jax.random.randint(k_t, (batch,), 0, config.diffusion.num_train_steps)
    noise = jax.random.normal(k_noise, picked.target.shape)
    x_t = jax.vmap(diffusion.q_sample, (None, 0, 0, 0))(schedule, picked.target, t, noise)
    x0 = network.apply(params, x_t, t, condition, train=True, method=PTDMNetwork.denoise, rngs=rngs)
    recon = jnp.mean((x0 - picked.target) ** 2)
    geo_total, parts = geo(x0[:, None], picked.target, picked.scenes, picked.start, picked.goal, normaliser,
                           weights)
    expected_geo = jnp.mean(geo_total)
    parts = {k: jnp.mean(v) for k, v in parts.items()}
    focal, accuracy = jnp.zeros(()), jnp.zeros(())

  total = w.recon * recon + expected_geo + w.focal * focal
  return total, {"loss": total, "recon": recon, "focal": focal, "accuracy": accuracy, **parts}


# ----------------------------------------------------------------------------------------------------------
# Steps


def make_mesh(num_devices: int | None = None) -> jax.sharding.Mesh:
  """A 1-D data-parallel mesh over the first `num_devices` devices (default: all, of every host)."""
  devices = np.asarray(jax.devices()[:num_devices or jax.device_count()])
  # Auto axes: the compiler propagates the batch sharding from the sampled rows through the step.
  return jax.sharding.Mesh(devices, ("data",), axis_types=(jax.sharding.AxisType.Auto,))


def make_batch_fn(config, mesh):
  """Jitted `(split, key) -> (picked rows, network inputs)` of one training batch, its leading axis split
  over the mesh's devices (each device builds and holds batch_size / num_devices samples)."""
  batch_sharding = NamedSharding(mesh, P("data"))

  def batch_fn(split: Split, key):
    k_rows, k_points = jax.random.split(key)
    rows = jax.random.randint(k_rows, (config.train.batch_size,), 0, split.start.shape[0])
    rows = jax.lax.with_sharding_constraint(rows, batch_sharding)
    return batch_inputs(split, rows, k_points, config.num_points)

  return jax.jit(batch_fn, out_shardings=batch_sharding)


def make_train_step(network, optimizer, schedule, config, mesh):
  """The jitted, state-donating update `(state, batch, library, normaliser, key) -> (state, metrics)`.

  The batch comes from `make_batch_fn`, sharded over devices; parameters and optimiser state are
  replicated, so the compiler all-reduces the gradients.
  """
  replicated = NamedSharding(mesh, P())

  def step_fn(state: TrainState, batch, library, normaliser, key):
    picked, inputs = batch
    primitives_std = primitives.standardise(normaliser, library.paths)
    grads, metrics = jax.grad(loss_fn, has_aux=True)(state.params, network, picked, inputs, key, schedule,
                                                     primitives_std, normaliser, config)
    updates, opt_state = optimizer.update(grads, state.opt_state, state.params)
    params = optax.apply_updates(state.params, updates)
    metrics["grad_norm"] = optax.tree.norm(grads)
    return TrainState(state.step + 1, params, opt_state), metrics

  return jax.jit(step_fn, donate_argnums=0, out_shardings=(replicated, replicated))


def step_keys(base_key: jax.Array, step: int) -> tuple[jax.Array, jax.Array]:
  """(batch key, loss key) of a step: the step number folded into the run's key."""
  return tuple(jax.random.split(jax.random.fold_in(base_key, step)))


def init_state(network, optimizer, config, mesh, fresh: bool = True) -> TrainState:
  """Step 0: fresh parameters, or those of `train.init_from` (`fresh`: nothing to resume; else placeholders)."""
  if config.train.init_from and fresh:
    from ptdm_jax import checkpoint  # (it imports this module)
    _, params = checkpoint.load_params(config.train.init_from, config, NamedSharding(mesh, P()))
  else:
    params = jax.jit(network.init)(jax.random.key(config.seed), *network_lib.init_inputs(config.num_points))
  state = TrainState(jnp.zeros((), jnp.int32), params, optimizer.init(params))
  return jax.device_put(state, NamedSharding(mesh, P()))


def make_model(network, params, library, normaliser, config) -> learned.LearnedModel:
  return learned.LearnedModel(network=network, params=params, library=library, normaliser=normaliser,
                              schedule=make_schedule(config), truncate_step=config.diffusion.truncate - 1,
                              eta=config.diffusion.eta)


def make_eval_fn(network, config):
  """Jitted held-out metrics of a batch of rows: denoiser MSE, primitive accuracy, and the raw sampled
  path's xy error (m) and collision-free rate (exact geometry, every one of the 64 states)."""
  schedule = make_schedule(config)

  def one_task(model, scene, start, goal, target, inputs, key):
    if config.diffusion.mode == "ptdm":
      paths = learned.sample_ptdm(model, inputs, start, goal, key, 1, config.diffusion.sample_steps)
    else:
      paths = learned.sample_ddpm(model, inputs, start, goal, key, 1, config.diffusion.ddpm_sample_steps)
    path = paths[0]
    expert = primitives.unshoot(primitives.unstandardise(model.normaliser, target), start, goal)
    clear = jax.vmap(clearance.state_clearances, (None, 0))(scene, path)
    collision_free = jnp.all(jnp.stack([jnp.all(c >= 0.0) for c in clear]))
    return jnp.mean(jnp.linalg.norm(path[:, :2] - expert[:, :2], axis=-1)), collision_free

  def eval_fn(params, split: Split, library, normaliser, rows, key):
    k_points, k_loss, k_sample = jax.random.split(key, 3)
    picked, inputs = batch_inputs(split, rows, k_points, config.num_points)
    primitives_std = primitives.standardise(normaliser, library.paths)
    _, metrics = loss_fn(params, network.clone(dropout=0.0), picked, inputs, k_loss, schedule, primitives_std,
                         normaliser, config)
    model = make_model(network, params, library, normaliser, config)
    xy_error, free = jax.vmap(one_task, (None, 0, 0, 0, 0, 0, 0))(
        model, picked.scenes, picked.start, picked.goal, picked.target, inputs,
        jax.random.split(k_sample, rows.shape[0]))
    metrics.update(sample_xy_error_m=jnp.mean(xy_error), raw_collision_free=jnp.mean(free))
    return metrics

  return jax.jit(eval_fn)


def evaluate(eval_fn, params, split: Split, library, normaliser, config, num_batches: int | None = None) -> dict:
  """Held-out metrics averaged over fixed batches of the split (deterministic in config.seed)."""
  batch = min(config.train.eval_batch_size, len(split))
  num_batches = num_batches or max(1, min(config.train.eval_batches, len(split) // batch))
  totals = {}
  for i in range(num_batches):
    rows = (jnp.arange(batch) + i * batch) % len(split)
    metrics = jax.device_get(eval_fn(params, split, library, normaliser, rows,
                                     jax.random.fold_in(jax.random.key(config.seed + 1), i)))
    for k, v in metrics.items():
      totals[k] = totals.get(k, 0.0) + float(v) / num_batches
  totals["samples"] = num_batches * batch
  return totals


# ----------------------------------------------------------------------------------------------------------
# Checkpoints


def checkpoint_manager(workdir: str, config) -> ocp.CheckpointManager:
  options = ocp.CheckpointManagerOptions(max_to_keep=config.train.keep_checkpoints, create=True)
  return ocp.CheckpointManager(os.path.abspath(os.path.join(workdir, "checkpoints")), options=options)


_MODEL_SECTIONS = ("model", "diffusion", "primitives")


def _check_same_model(directory: str, config, what: str) -> None:
  """Raises unless the run in `directory` has config's model, diffusion and primitive settings."""
  with open(os.path.join(directory, CONFIG_FILE)) as f:
    saved = json.load(f)
  ours = json.loads(config.to_json())
  for section in _MODEL_SECTIONS:
    if saved.get(section) != ours[section]:
      raise ValueError(f"{directory}: holds {what} whose {section} settings differ ({saved.get(section)}); "
                       "use another folder or the same config")


def _write_config(workdir: str, config) -> None:
  path = os.path.join(workdir, CONFIG_FILE)
  if os.path.exists(path):
    _check_same_model(workdir, config, "a run")
  with open(path, "w") as f:
    f.write(config.to_json(indent=1))


def load_config(directory: str) -> ml_collections.ConfigDict:
  path = os.path.join(directory, CONFIG_FILE)
  if not os.path.exists(path):
    raise ValueError(f"{directory}: not a model folder (no {CONFIG_FILE})")
  with open(path) as f:
    return ml_collections.ConfigDict(json.load(f))


# ----------------------------------------------------------------------------------------------------------
# The loop


def train_and_evaluate(config: ml_collections.ConfigDict, workdir: str, progress: bool = True) -> dict:
  """Trains (resuming from workdir's latest checkpoint), evaluates on the held-out split, writes eval.json.

  Returns a summary: steps run, samples/s, first/last training loss, held-out metrics, device.
  """
  _check_config(config)
  library_path = os.path.join(workdir, LIBRARY_FILE)
  if config.train.init_from:
    _check_same_model(config.train.init_from, config, "a model")
    source = os.path.join(config.train.init_from, LIBRARY_FILE)
    if os.path.exists(library_path) and not filecmp.cmp(source, library_path, shallow=False):
      raise ValueError(f"train.init_from: {workdir} holds another run's primitives; use another workdir")
  os.makedirs(workdir, exist_ok=True)
  _write_config(workdir, config)
  if config.train.init_from and not os.path.exists(library_path):
    shutil.copyfile(source, library_path)  # load_data keeps it: the head's classes stay the model's
  mesh = make_mesh()
  train_split, heldout_split, library, normaliser = load_data(config, workdir)
  network = make_network(config)
  optimizer = make_optimizer(config)
  schedule = make_schedule(config)
  replicated = NamedSharding(mesh, P())
  train_split, heldout_split, library, normaliser = jax.device_put(
      (train_split, heldout_split, library, normaliser), replicated)

  manager = checkpoint_manager(workdir, config)
  state = init_state(network, optimizer, config, mesh, fresh=manager.latest_step() is None)
  if manager.latest_step() is not None:
    abstract = jax.tree.map(ocp.utils.to_shape_dtype_struct, state)
    state = manager.restore(manager.latest_step(), args=ocp.args.StandardRestore(abstract))
    print(f"resumed from step {int(state.step)} in {workdir}", file=sys.stderr)
  start_step = int(state.step)
  eval_fn = make_eval_fn(network, config)
  initial = evaluate(eval_fn, state.params, heldout_split, library, normaliser, config) if start_step == 0 else None
  step_fn = make_train_step(network, optimizer, schedule, config, mesh)
  batch_fn = make_batch_fn(config, mesh)
  base_key = jax.random.key(config.seed)
  metrics_path = os.path.join(workdir, METRICS_FILE)
  history, previous, timer_start, timed_steps = [], None, None, 0

  def log(step, metrics):
    row = {"step": step, **{k: float(v) for k, v in jax.device_get(metrics).items()}}
    history.append(row)
    with open(metrics_path, "a") as f:
      f.write(json.dumps(row) + "\n")
    return row

  bar = tqdm(range(start_step, config.train.num_steps), initial=start_step, total=config.train.num_steps,
             unit="step", disable=not progress, file=sys.stderr)
  for step in bar:
    batch_key, loss_key = step_keys(base_key, step)
    state, metrics = step_fn(state, batch_fn(train_split, batch_key), library, normaliser, loss_key)
    if step == start_step + 1:  # the first step compiles: time from the second on
      jax.block_until_ready(metrics)
      timer_start, timed_steps = time.perf_counter(), 0
    timed_steps += 1
    # Log the previous step's metrics so that the host never waits on the step in flight.
    if previous is not None and (step % config.train.log_every == 0 or step == config.train.num_steps - 1):
      row = log(step, previous)
      rate = None
      if timer_start is not None and timed_steps > 1:
        rate = (timed_steps - 1) * config.train.batch_size / (time.perf_counter() - timer_start)
      bar.set_postfix(loss=f"{row['loss']:.4f}", samples_per_s=f"{rate:.0f}" if rate else "-")
    previous = metrics
    # The clock starts once the compiling steps are done: a cold GPU compile took ~150 s (session 9), which
    # would otherwise use up a short time box before the first update.
    out_of_time = (config.train.max_seconds and timer_start is not None
                   and time.perf_counter() - timer_start > config.train.max_seconds)
    if (step + 1) % config.train.checkpoint_every == 0 or step + 1 == config.train.num_steps or out_of_time:
      manager.save(step + 1, args=ocp.args.StandardSave(state))
    if out_of_time:
      print(f"stopping at step {step + 1}: train.max_seconds = {config.train.max_seconds} reached", file=sys.stderr)
      break
  bar.close()
  last_step = int(state.step)
  if previous is not None:
    log(last_step, previous)
  jax.block_until_ready(state)
  samples_per_s = None
  if timer_start is not None and timed_steps > 1:
    samples_per_s = (timed_steps - 1) * config.train.batch_size / (time.perf_counter() - timer_start)
  manager.wait_until_finished()

  heldout = evaluate(eval_fn, state.params, heldout_split, library, normaliser, config)
  summary = {"family": config.family, "mode": config.diffusion.mode, "encoder": config.model.encoder,
             "device": str(jax.devices()[0].device_kind), "num_devices": jax.device_count(),
             "seed": config.seed, "train_samples": len(train_split), "heldout_samples": len(heldout_split),
             "steps": last_step, "steps_this_run": last_step - start_step,
             "batch_size": config.train.batch_size, "train_samples_per_s": samples_per_s,
             # 1 each unless shapes or shardings drift between steps (each recompile costs a compile's time)
             "compiles": {"train_step": step_fn._cache_size(), "batch": batch_fn._cache_size()},
             "first_loss": history[0]["loss"] if history else None,
             "last_loss": history[-1]["loss"] if history else None, "heldout_at_start": initial, "heldout": heldout}
  with open(os.path.join(workdir, "eval.json"), "w") as f:
    json.dump(summary, f, indent=1)
  plot_metrics(metrics_path, os.path.join(workdir, "loss.png"))
  return summary


def plot_metrics(metrics_path: str, out_path: str) -> None:
  """Training curves (total loss and its parts against the step) as a PNG."""
  import matplotlib
  matplotlib.use("Agg")
  import matplotlib.pyplot as plt
  with open(metrics_path) as f:
    rows = [json.loads(line) for line in f if line.strip()]
  if not rows:
    return
  keys = [k for k in ("loss", "recon", "focal", "safe", "smooth", "uniform") if k in rows[0]]
  fig, axes = plt.subplots(1, len(keys), figsize=(3 * len(keys), 2.6), squeeze=False)
  steps = [r["step"] for r in rows]
  for ax, k in zip(axes[0], keys):
    ax.plot(steps, [r[k] for r in rows])
    ax.set_title(k)
    ax.set_xlabel("step")
    ax.set_yscale("log" if min(r[k] for r in rows) > 0 else "linear")
  fig.tight_layout()
  fig.savefig(out_path, dpi=110)
  plt.close(fig)
