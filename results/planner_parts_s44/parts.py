"""Where a single query's T.P. goes inside `Planner.plan` (session 44): on an H200 the classical planner's T.P. was
81.6 ms against 52.4 ms for `classical.plan` alone (`../gpu_h200_s44/stages_mixed_h200.json`), on this CPU 343.5
against 336.3 ms. Runs on any device.

  PYTHONPATH=. python results/planner_parts_s44/parts.py --method classical --family mixed --num 20 --out DIR

Each of the planner's steps is wrapped to block on its device work and add its wall time: the method's solve, the
chosen candidate's trajectory (`_best`, to the host), the states every dt (`_states_of_rows`), the exact
clearances (`_clearances`, to the host), and the whole confirmation; T.P. is `plan_time_ms`. Then the exact
clearances of the same states again with other block lengths (`clearance.path_clearances(block=...)`: the while
loop's trips), to see what that loop costs. Medians over the problems, each planned 3 times after one untimed plan.
"""
import argparse
import collections
import functools
import json
import os
import sys
import time

import jax
import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, clearance, planner as planner_lib

BLOCKS = (256, 1024, 4096)


def timed_wrapper(name, f, spent):
  @functools.wraps(f)
  def wrapped(*args, **kwargs):
    begin = time.perf_counter()
    out = jax.block_until_ready(f(*args, **kwargs))
    spent[name] += 1e3 * (time.perf_counter() - begin)
    return out
  return wrapped


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
  parser.add_argument("--method", default="classical")
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--num", type=int, default=20)
  parser.add_argument("--out", required=True)
  args = parser.parse_args(argv)
  planner = planner_lib.Planner(args.method, **({} if args.method == "classical" else {"family": args.family}))
  spent = collections.defaultdict(float)
  planner.method.solve = timed_wrapper("solve", planner.method.solve, spent)
  planner._best = timed_wrapper("best trajectory", planner._best, spent)
  planner._clearances = timed_wrapper("exact clearances", planner._clearances, spent)
  planner._confirm = timed_wrapper("confirmation (all)", planner._confirm, spent)
  planner_lib._states_of_rows = timed_wrapper("states every dt", planner_lib._states_of_rows, spent)
  by_block = {b: jax.jit(jax.vmap(functools.partial(clearance.path_clearances, block=b))) for b in BLOCKS}
  rows = collections.defaultdict(list)
  for i, p in enumerate(heldout.heldout_problems(args.family, args.num)):
    planner.plan([p.scene], [p.start], [p.goal])  # may compile
    per_plan = collections.defaultdict(list)
    for _ in range(3):
      spent.clear()
      out = planner.plan([p.scene], [p.start], [p.goal])[0]
      per_plan["T.P."].append(out.plan_time_ms)
      for name, ms in spent.items():
        per_plan[name].append(ms)
    if out.success:  # the exact clearances of the plan's states, block by block
      states = np.asarray(out.states, np.float32)
      count = len(states)
      padded = np.concatenate([states, np.repeat(states[-1:], -count % planner_lib.CONFIRM_BUFFER, 0)])[None]
      scenes = planner_lib.scene_lib.pad_and_stack([p.scene], planner.min_capacity)  # a batch of one
      for b, f in by_block.items():
        jax.block_until_ready(f(scenes, padded, np.array([count], np.int32)))
        times = []
        for _ in range(3):
          begin = time.perf_counter()
          jax.block_until_ready(f(scenes, padded, np.array([count], np.int32)))
          times.append(1e3 * (time.perf_counter() - begin))
        per_plan[f"exact clearances, block {b}"].append(float(np.median(times)))
    for name, values in per_plan.items():
      rows[name].append(float(np.median(values)))
    rows["iterations"].append(out.info["iterations"])
    rows["states"].append(len(out.states) if out.success else 0)
    print(i, {k: round(v[-1], 1) for k, v in rows.items()}, file=sys.stderr, flush=True)
  summary = {name: float(np.median(v)) for name, v in rows.items()}
  for name, value in summary.items():
    print(f"{name:36s} median {value:8.1f}")
  os.makedirs(args.out, exist_ok=True)
  path = os.path.join(args.out, f"parts_{args.method}_{args.family}_{benchmarking.device_tag()}.json")
  with open(path, "w") as f:
    json.dump({"device": benchmarking.device_name(), "jax": jax.__version__, "seed": heldout.HELDOUT_SEED,
               "commit": os.environ.get("PTDM_JAX_COMMIT", "unknown"), "method": args.method, "family": args.family,
               "median_ms": summary, "rows": rows}, f, indent=1)
  print(f"wrote {path}", file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
