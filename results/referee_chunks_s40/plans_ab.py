"""The benchmark's strict referee on real plans, chunk 4,096 (a plan padded to a power of two, the old default)
against this backend's default, in turn in one process: the first NUM plans of a plans file (successes only) in
their problems' scenes, padded to Mixed's benchmark capacity, ROUNDS rounds. Verdicts must agree.

  PYTHONPATH=. python results/referee_chunks_s40/plans_ab.py PROBLEMS.jsonl PLANS.jsonl [NUM]
"""
import json
import os
import sys
import time

import numpy as np

from experiments.plan import read_problem_lines
from ptdm_jax import benchmarking, scene as scene_lib, validate

CAPACITY, ROUNDS = (16, 16, 32), 3
problems_file, plans_file = sys.argv[1:3]
num = int(sys.argv[3]) if len(sys.argv) > 3 else 12
problems = {pid: p for pid, p, err in read_problem_lines(problems_file) if err is None}
plans = [json.loads(line) for line in open(plans_file)]
pairs = [(problems[p["id"]], np.asarray(p["states"])) for p in plans if p["success"]][:num]
referees = {"4096": validate.Referee(CAPACITY, max_chunk=4096), "default": validate.Referee(CAPACITY)}


def verdicts(referee):
  out = []
  for problem, states in pairs:
    hit, self_hit = referee.check(scene_lib.pad_scene(problem.scene, CAPACITY), states, check_limits=False)
    out.append(not (hit.any() or self_hit.any()))
  return out


first = {}
for name, referee in referees.items():  # compiles every size these plans need
  began = time.perf_counter()
  first[name] = verdicts(referee)
  print(f"{name}: first pass (compiles) {time.perf_counter() - began:.1f} s", file=sys.stderr, flush=True)
assert first["4096"] == first["default"]
seconds = {name: [] for name in referees}
for r in range(ROUNDS):
  for name in (list(referees) if r % 2 == 0 else list(referees)[::-1]):
    began = time.perf_counter()
    verdicts(referees[name])
    seconds[name].append(time.perf_counter() - began)
    print(f"round {r} {name}: {seconds[name][-1]:.1f} s", file=sys.stderr, flush=True)
states = sum(len(s) for _, s in pairs)
out = {"device": benchmarking.device_name(), "plans": len(pairs), "states": states, "capacity": list(CAPACITY),
       "default_max_chunk": validate.default_max_chunk(), "passed": sum(first["default"]),
       "seconds": seconds, "seconds_median": {k: float(np.median(v)) for k, v in seconds.items()},
       "speedup": float(np.median(seconds["4096"]) / np.median(seconds["default"]))}
path = os.path.join(os.path.dirname(os.path.abspath(__file__)), "plans_ab.json")
with open(path, "w") as f:
  json.dump(out, f, indent=1)
print(json.dumps({k: out[k] for k in ("plans", "states", "seconds_median", "speedup")}), "->", path)
