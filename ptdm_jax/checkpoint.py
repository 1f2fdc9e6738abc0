"""Model folders: what a trained planner needs to run, readable without the training code's state.

A model folder holds config.json (the training config), primitives.npz (library + normaliser) and
either params/ (an exported model: the parameters alone, as shipped in assets/checkpoints/) or
checkpoints/ (a training workdir: orbax TrainState checkpoints, the latest is used).
"""

from __future__ import annotations

import os

import jax
import jax.numpy as jnp
import orbax.checkpoint as ocp

from ptdm_jax import learned, primitives, train
from ptdm_jax.models import network as network_lib

PARAMS_DIR = "params"


def _abstract_params(config):
  network = train.make_network(config)
  return network, jax.eval_shape(network.init, jax.random.key(0), *network_lib.init_inputs(config.num_points))


def load_params(directory: str, config, sharding: jax.sharding.Sharding | None = None):
  """(network, params) of a model folder; see the module docstring for the two layouts. With `sharding`, the
  parameters are restored with it (else as they were saved: on the devices that saved them)."""
  network, abstract = _abstract_params(config)
  if sharding is not None:
    abstract = jax.tree.map(lambda a: jax.ShapeDtypeStruct(a.shape, a.dtype, sharding=sharding), abstract)
  exported = os.path.join(os.path.abspath(directory), PARAMS_DIR)
  with ocp.StandardCheckpointer() as checkpointer:
    if os.path.isdir(exported):
      return network, checkpointer.restore(exported, abstract)
  manager = train.checkpoint_manager(directory, config)
  step = manager.latest_step()
  if step is None:
    raise ValueError(f"{directory}: holds neither {PARAMS_DIR}/ nor a checkpoint under checkpoints/")
  optimizer_state = jax.eval_shape(lambda p: train.make_optimizer(config).init(p), abstract)
  state = train.TrainState(jax.ShapeDtypeStruct((), jnp.int32), abstract, optimizer_state)
  restored = manager.restore(step, args=ocp.args.StandardRestore(state))
  return network, restored.params


def load_model(directory: str, expect: dict | None = None) -> tuple[learned.LearnedModel, object]:
  """(LearnedModel, config) of a model folder. `expect` maps dotted config fields to required values
  (e.g. {"model.encoder": "kse"}), so that a checkpoint of another config gives a clear error."""
  if not os.path.isdir(directory):
    raise ValueError(f"checkpoint: {directory!r} is not a folder")
  config = train.load_config(directory)
  for field, value in (expect or {}).items():
    node = config
    for part in field.split("."):
      node = node[part]
    if node != value:
      raise ValueError(f"checkpoint {directory}: was trained with {field} = {node!r}, not {value!r}")
  network, params = load_params(directory, config)
  library, normaliser = primitives.load_library(os.path.join(directory, train.LIBRARY_FILE))
  network = network.clone(dropout=0.0)
  return train.make_model(network, params, library, normaliser, config), config


def export_model(workdir: str, out_dir: str) -> str:
  """Writes a shippable model folder (config, primitives, parameters only) from a training workdir."""
  config = train.load_config(workdir)
  _, params = load_params(workdir, config)
  os.makedirs(out_dir, exist_ok=True)
  for name in (train.CONFIG_FILE, train.LIBRARY_FILE):
    with open(os.path.join(workdir, name), "rb") as src, open(os.path.join(out_dir, name), "wb") as dst:
      dst.write(src.read())
  with ocp.StandardCheckpointer() as checkpointer:
    checkpointer.save(os.path.join(os.path.abspath(out_dir), PARAMS_DIR), params, force=True)
  return out_dir
