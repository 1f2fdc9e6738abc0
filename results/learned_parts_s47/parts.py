"""Where a learned query's T.P. goes (session 47): on an H200 `ptdm-fast` took 41.9 ms median for 80 optimiser
iterations and PTDM 54.5 ms for 220 (1,000 Mixed problems, `../gpu_h200_s47/`), so ~25 ms of `ptdm-fast`'s query
is not its iterations. Runs on any device.

  PYTHONPATH=. python results/learned_parts_s47/parts.py --family mixed --num 10 --methods ptdm,ptdm-fast

For each problem, each part blocked on its device work and timed alone, after one untimed call of each: the
first round's seeds (network, pruning, initial guesses; with the classical routes where the method has them), the
classical routes alone, the optimiser on those seeds (its iterations reported), one acceptance test of the optimised
candidates as a check runs it (`trajopt.assess_all`, with the exact clearances of those that pass the rest, and
without any), and the whole `Planner.plan` (its `plan_time_ms`: both rounds where a second one runs, and the
confirmation). Medians over problems of the median of
`--repeats` calls. Writes parts_<device>.json in --out.
"""

from __future__ import annotations

import argparse
import os
import sys

import jax
import jax.numpy as jnp
import numpy as np
from tqdm import tqdm

from envgen import heldout
from ptdm_jax import benchmarking, classical, trajopt
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib


def timed(f, repeats: int) -> tuple[float, object]:
  """(median ms of `repeats` calls, the output) after one untimed call (it compiles on the first problem)."""
  out = jax.block_until_ready(f())
  return 1e3 * benchmarking.median_seconds(f, repeats, warmup=0), out


def parts(method_name: str, family: str, problems, capacity, repeats: int) -> dict:
  planner = planner_lib.Planner(method_name, family=family, min_capacity=capacity)
  method = planner.method
  config = method.config
  routes = jax.jit(jax.vmap(lambda p: classical.route_candidates(p, classical.ClassicalConfig(trajopt=config))[:2]))
  assess = jax.jit(lambda params, candidates, problem, measure: trajopt.assess_all(params, candidates, problem,
                                                                                 config, measure))
  rows = []
  for p in tqdm(problems, desc=method_name, unit="problem", file=sys.stderr):
    batch, _, _ = planner._stack([p.scene], [p.start], [p.goal])
    seed_ms, (params, candidates) = timed(lambda: method._seed(method.model, batch, method.key, jnp.int32(0)),
                                          repeats)
    routes_ms = timed(lambda: routes(batch), repeats)[0] if method.route_seeds else 0.0
    optimise_ms, result = timed(lambda: planner_lib._optimize_candidates(batch, params, candidates, config),
                                repeats)
    # One acceptance test of the optimised candidates, as each check runs it: every candidate that passes the
    # limits and goal gets its exact clearances measured, one after another; then the limits and goal alone.
    one = lambda tree: jax.tree.map(lambda a: a[0], tree)
    optimised, problem, each = one(result.params), one(batch), one(candidates)
    everyone = jnp.ones(each.active.shape, bool)
    assess_ms, assessment = timed(lambda: assess(optimised, each, problem, everyone), repeats)
    measured = int(np.sum(np.isfinite(np.asarray(assessment.min_base_clearance))))  # NaN: not measured
    partial_ms = timed(lambda: assess(optimised, each, problem, ~everyone), repeats)[0]
    plans = [planner.plan([p.scene], [p.start], [p.goal])[0] for _ in range(repeats + 1)][1:]
    rows.append({"seed_ms": seed_ms, "routes_ms": routes_ms, "optimise_ms": optimise_ms,
                 "assess_ms": assess_ms, "assess_without_clearances_ms": partial_ms,
                 "candidates_measured": measured,
                 "first_round_iterations": int(np.asarray(result.iterations)[0]),
                 "plan_ms": float(np.median([o.plan_time_ms for o in plans])),
                 "plan_iterations": plans[0].info.get("iterations"), "success": bool(plans[0].success)})
  keys = [k for k in rows[0] if k != "success"]
  summary = {k: float(np.median([r[k] for r in rows])) for k in keys}
  it, ms = np.array([r["first_round_iterations"] for r in rows]), np.array([r["optimise_ms"] for r in rows])
  summary["optimise_ms_per_iteration_fit"] = (float(np.polyfit(it, ms, 1)[0]) if np.ptp(it) else None)
  summary["candidates"] = int(candidates.active.shape[-1])
  summary["options"] = {"route_seeds": method.route_seeds, "spread": method.spread,
                        "polish": method.config.polish_iterations, "stages": method.stages}
  print(method_name, {k: (round(v, 2) if isinstance(v, float) else v) for k, v in summary.items()}, file=sys.stderr)
  return {"summary": summary, "problems": rows}


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--num", type=int, default=10)
  parser.add_argument("--methods", default="ptdm,ptdm-fast")
  parser.add_argument("--repeats", type=int, default=2)
  parser.add_argument("--out", default=os.path.dirname(os.path.abspath(__file__)))
  args = parser.parse_args(argv)
  problems = heldout.heldout_problems(args.family, args.num)
  capacity = scene_lib.common_capacity([p.scene for p in problems])
  result = {"family": args.family, "num": args.num, "seed": heldout.HELDOUT_SEED, "repeats": args.repeats,
            "methods": {m: parts(m, args.family, problems, capacity, args.repeats) for m in args.methods.split(",")}}
  print("wrote", benchmarking.write_result("parts", result, args.out), file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
