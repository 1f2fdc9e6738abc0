"""The MJX referee's states/s against its chunk size (states per compiled call) on this machine's backend.

Every size is compiled first, then timed in ROUNDS rounds, the sizes in a rotated order each round (this VM's
timings drift); a round checks the same NUM random states (2,048 on a CPU, 65,536 on a GPU) in the Mixed-like benchmark scene padded to Mixed's
benchmark capacity. Writes chunks_<platform>.json beside this file.

  PYTHONPATH=. python results/referee_chunks_s40/chunks.py
"""
import json
import os
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from ptdm_jax import benchmarking, robot as robot_lib, scene as scene_lib, validate

ON_CPU = jax.default_backend() == "cpu"
SIZES = (64, 128, 256, 512, 1024, 2048) if ON_CPU else (1024, 2048, 4096, 8192, 16384, 32768)
NUM, ROUNDS, SEED = 2048 if ON_CPU else 65536, 3, 0

scene = scene_lib.pad_scene(validate.benchmark_scene(SEED), (16, 16, 32))
states = np.asarray(robot_lib.random_states(jax.random.key(SEED), NUM))
which = np.zeros(NUM, np.int32)
referees, compile_s, rates = {}, {}, {n: [] for n in SIZES}
for n in SIZES:
  referees[n] = validate.Referee(tuple(scene.capacity), max_chunk=n)
  fields = referees[n]._scene_fields(jax.tree.map(lambda x: jnp.asarray(x)[None], scene))
  began = time.perf_counter()
  referees[n].flags_for(fields, which[:n], states[:n])
  compile_s[n] = time.perf_counter() - began
  print(f"chunk {n}: compiled in {compile_s[n]:.1f} s", file=sys.stderr, flush=True)
flags = {}
for r in range(ROUNDS):
  for n in SIZES[r % len(SIZES):] + SIZES[:r % len(SIZES)]:
    fields = referees[n]._scene_fields(jax.tree.map(lambda x: jnp.asarray(x)[None], scene))
    began = time.perf_counter()
    flags[n] = referees[n].flags_for(fields, which, states)
    rates[n].append(NUM / (time.perf_counter() - began))
    print(f"round {r} chunk {n}: {rates[n][-1]:.0f} states/s", file=sys.stderr, flush=True)
assert all(all(np.array_equal(a, b) for a, b in zip(flags[SIZES[0]], flags[n])) for n in SIZES)  # same verdicts
out = {"device": benchmarking.device_name(), "seed": SEED, "states": NUM, "rounds": ROUNDS,
       "capacity": list(scene.capacity), "compile_s": compile_s,
       "states_per_s_median": {n: float(np.median(v)) for n, v in rates.items()}, "states_per_s": rates}
path = os.path.join(os.path.dirname(os.path.abspath(__file__)), f"chunks_{jax.default_backend()}.json")
with open(path, "w") as f:
  json.dump(out, f, indent=1)
print(json.dumps(out["states_per_s_median"]), "->", path)
