"""Run under XLA_FLAGS=--xla_force_host_platform_device_count=4 by tests/test_scaleout.py.

Checks, printing one JSON line: a train step on 4 devices equals 1 device at the same global batch (and
the batch is split 4 ways); a checkpoint saved under 4 devices restores under 1, and back; a planner batch
split over 4 devices plans the problems that the data engine kept on 4 devices as the engine did (a small
classical config keeps it quick).
"""

import json
import os
import sys

import jax
import numpy as np
import optax
import orbax.checkpoint as ocp
from jax.sharding import NamedSharding, PartitionSpec as P

sys.path.insert(0, os.path.join(os.path.dirname(os.path.abspath(__file__)), "..", ".."))  # the repository
from envgen import generate  # noqa: E402
from envgen import synthetic  # noqa: E402
from experiments import configs  # noqa: E402
from ptdm_jax import classical  # noqa: E402
from ptdm_jax import planner as planner_lib  # noqa: E402
from ptdm_jax import scene as scene_lib  # noqa: E402
from ptdm_jax import train  # noqa: E402

root = sys.argv[1]
synthetic.synthetic_dataset(os.path.join(root, "data"))
config = configs.get("cuboids:smoke")
config.data.dir = os.path.join(root, "data")
split, _, library, normaliser = train.load_data(config, root)
# Plain SGD: Adam's first steps move every weight by ~lr whatever its gradient's size, so gradients that are
# ~0 up to float rounding (zero-initialised layers) would differ in sign between meshes and hide the check.
network, optimizer = train.make_network(config), optax.sgd(1e-2)
schedule = train.make_schedule(config)
out = {"devices": jax.device_count()}


def two_steps(num_devices):
  mesh = train.make_mesh(num_devices)
  state = train.init_state(network, optimizer, config, mesh)
  batch_fn, step = train.make_batch_fn(config, mesh), train.make_train_step(network, optimizer, schedule, config, mesh)
  data = jax.device_put((split, library, normaliser), NamedSharding(mesh, P()))
  for i in range(2):
    batch_key, loss_key = train.step_keys(jax.random.key(0), i)
    batch = batch_fn(data[0], batch_key)
    state, metrics = step(state, batch, data[1], data[2], loss_key)
  return mesh, state, batch, metrics


mesh4, state4, batch4, metrics4 = two_steps(4)
_, state1, batch1, metrics1 = two_steps(1)
points = batch4[1].points
out["batch_spec"] = list(points.sharding.spec)
out["shard_rows"] = sorted({s.data.shape[0] for s in points.addressable_shards})
out["shard_devices"] = len({s.device for s in points.addressable_shards})
out["batch_equal"] = bool(np.allclose(np.asarray(batch4[1].points), np.asarray(batch1[1].points)))
# Absolute differences: zero-initialised layers hold weights of ~1e-9, where any relative measure is noise.
out["params_max_abs_diff"] = max(float(np.max(np.abs(np.asarray(a) - np.asarray(b))))
                                 for a, b in zip(jax.tree.leaves(state4.params), jax.tree.leaves(state1.params)))
out["params_max_abs"] = max(float(np.max(np.abs(np.asarray(b)))) for b in jax.tree.leaves(state1.params))
out["loss_4"], out["loss_1"] = float(metrics4["loss"]), float(metrics1["loss"])

# Checkpoints across meshes: 4 -> 1 and 1 -> 4.
mesh1 = train.make_mesh(1)
for name, state, target in (("4to1", state4, mesh1), ("1to4", state1, mesh4)):
  path = os.path.join(root, f"ckpt_{name}")
  with ocp.StandardCheckpointer() as checkpointer:
    checkpointer.save(path, state)
  with ocp.StandardCheckpointer() as checkpointer:
    abstract = jax.tree.map(lambda x: jax.ShapeDtypeStruct(x.shape, x.dtype, sharding=NamedSharding(target, P())),
                            state)
    restored = checkpointer.restore(path, abstract)
  same = all(np.array_equal(np.asarray(a), np.asarray(b))
             for a, b in zip(jax.tree.leaves(restored), jax.tree.leaves(state)))
  devices = {len(x.sharding.device_set) for x in jax.tree.leaves(restored)}
  out[f"checkpoint_{name}"] = {"equal": same, "devices": sorted(devices)}

# The data engine's chunk on 4 devices, then the planner's batch split over 4 devices planning the problems it kept:
# two separate ways of sharding the same classical planner, each checked against the other (a 1-device engine
# run here as well cost ~45 s of a 2-core CI machine).
engine_config = generate.EngineConfig(batch=4, classical=classical.ClassicalConfig(num_base_paths=1))
kept = generate.Engine("cuboids", engine_config, seed=3, num_devices=4).chunk(0)
out["engine_kept"] = len(kept)

# Batch planning over devices: 5 of the engine's problems (repeating some), split over 4 devices (padded to
# 8), against the engine's own plans of them (the same classical planner and config).
rows = [i % len(kept) for i in range(5)]
scenes = [scene_lib.index_scene(kept.scenes, i) for i in rows]
plans = planner_lib.Planner(planner_lib.ClassicalMethod(engine_config.classical), devices=4).plan(
    scenes, kept.start[rows], kept.goal[rows])
out["plan_devices"] = sorted({o.info["devices"] for o in plans})
out["plan_success"] = [o.success for o in plans]
out["plan_duration_max_rel_diff"] = max((abs(o.duration_s / float(kept.duration[i]) - 1) for o, i in zip(plans, rows)
                                        if o.success), default=float("inf"))
print(json.dumps(out))
