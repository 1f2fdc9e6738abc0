"""Which limit the least bad candidate breaks, where PTDM still fails (session 48), and whether slowing the
candidates down rescues them: the problems of failures_cuboids_cpu.json that 6 rounds did not solve, planned again
with 2 rounds. The last optimiser call's least bad candidate is sampled as the acceptance test samples it: each
limit's worst ratio (1.01 passes), when (fraction of the duration) and in which channel, and the worst
self-overlap with its sphere pair. Then every candidate of that call is slowed down (`slow_down`, tried in the
planner as a last resort for a last call's failures and dropped: README.md) and tested again.

  PYTHONPATH=. python results/ptdm_failures_s48/limits.py --out results/ptdm_failures_s48

Writes limits_cuboids_<device>.json.
"""

from __future__ import annotations

import argparse
import json
import os

import jax
import jax.numpy as jnp
import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, trajopt
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib
from ptdm_jax import trajectory as traj_lib

HERE = os.path.dirname(os.path.abspath(__file__))
CHANNELS = {"coupling": ["v/w"], "accel": ["base", "yaw"], "joint_speed": [f"q{i}" for i in range(1, 8)],
            "joint_accel": [f"q{i}" for i in range(1, 8)], "joint_limits": [f"q{i}" for i in range(1, 8)]}


def slow_down(result: trajopt.Result, candidates: trajopt.Candidate, problem: trajopt.PlanningProblem,
              config: trajopt.TrajOptConfig) -> trajopt.Result:
  """Every candidate's duration stretched until its speeds and accelerations are within their limits, then the
  acceptance test again. The control points live in normalised time, so stretching T by s divides speeds by s and
  accelerations by s^2 and keeps the path, and with it the joints, the clearances, the self-collision and the goal."""

  def stretched(params, candidate):
    traj = trajopt.build_trajectory(params, candidate, problem)
    viol, _ = trajopt.motion_violations(
        traj_lib.sample_uniform(traj, config.num_pieces * config.check_samples_per_piece), 0.0, config.robot)
    factor = jnp.max(jnp.stack([1.0 + viol.coupling.max(), 1.0 + viol.joint_speed.max(),
                                jnp.sqrt(1.0 + viol.accel.max()), jnp.sqrt(1.0 + viol.joint_accel.max())]))
    factor = jnp.where(jnp.isfinite(factor), jnp.maximum(factor, 1.0), 1.0)  # never faster
    return params.replace(log_duration=params.log_duration + jnp.log(factor))

  params = jax.vmap(stretched)(result.params, candidates)
  assessment = trajopt.assess_all(params, candidates, problem, config)
  best = trajopt._best(assessment, candidates.active)
  return trajopt.Result(params, assessment, best, jnp.any(assessment.feasible), result.iterations)


def worst_of(values: np.ndarray, times: np.ndarray, duration: float, names: list[str]) -> dict:
  values = values.reshape(len(times), -1)
  k, c = np.unravel_index(np.argmax(values), values.shape)
  return {"ratio": round(1.0 + float(values[k, c]), 4), "at": round(float(times[k] / duration), 3), "channel": names[c]}


def main() -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--out", required=True)
  args = parser.parse_args()
  with open(os.path.join(HERE, "failures_cuboids_cpu.json")) as f:
    earlier = json.load(f)["problems"]
  ids = [i for i, v in earlier.items() if not v["6_rounds"]["strict"]]
  everything = heldout.heldout_problems("cuboids", 1000)
  chosen = [p for p in everything if p.id in ids]
  planner = planner_lib.Planner("ptdm", family="cuboids", attempts=2,
                                min_capacity=scene_lib.common_capacity([p.scene for p in everything]))
  config, calls, solve = planner.method.optimiser_config, [], planner.method.solve

  def recording(problems, attempt=0, stage=0):
    out = solve(problems, attempt, stage)
    calls.append((problems, out))
    return out

  planner.method.solve = recording
  found = {}
  for p in chosen:
    calls.clear()
    out = planner.plan([p.scene], [p.start], [p.goal], ids=[p.id])[0]
    problems, (result, candidates) = calls[-1]
    one = lambda tree: jax.tree.map(lambda a: a[0], tree)
    result, candidates, problem = one(result), one(candidates), one(problems)
    traj = trajopt.best_trajectory(result, candidates, problem)
    samples = traj_lib.sample_uniform(traj, config.num_pieces * config.check_samples_per_piece)
    viol, _ = trajopt.motion_violations(samples, 0.0, config.robot)
    times, duration = np.asarray(samples.times), float(traj.duration)
    limits = {name: worst_of(np.asarray(getattr(viol, name)), times, duration, names)
              for name, names in CHANNELS.items()}
    overlap = np.asarray(viol.self_collision)
    k, pair = np.unravel_index(np.argmax(overlap), overlap.shape)
    slowed = jax.jit(slow_down, static_argnums=3)(result, candidates, problem, config)
    least_bad = jax.tree.map(lambda a: a[int(slowed.best)], slowed.assessment)
    found[p.id] = {"solved": bool(out.success), "reason": out.info.get("failure"), "duration_s": round(duration, 3),
                   "limits": limits, "self_overlap_mm": round(1e3 * float(overlap[k, pair]), 2),
                   "self_overlap_at": round(float(times[k] / duration), 3), "self_pair_index": int(pair),
                   "slowed_down": {"passes": bool(slowed.success), "duration_s": round(float(least_bad.duration), 3),
                                   "least_bad_fails": trajopt.failed_checks(least_bad, config)}}
    print(p.id, {n: (v["ratio"], v["at"], v["channel"]) for n, v in limits.items() if v["ratio"] > 1.0},
          "self", found[p.id]["self_overlap_mm"], "mm at", found[p.id]["self_overlap_at"], "pair", int(pair),
          "slowed down:", found[p.id]["slowed_down"])
  found = {"planner_seed": 0, "problems": found,
           "slowed_down_pass": sum(v["slowed_down"]["passes"] for v in found.values())}
  print("wrote", benchmarking.write_result("limits_cuboids", found, args.out))
  return 0


if __name__ == "__main__":
  raise SystemExit(main())
