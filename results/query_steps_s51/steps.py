"""Where a learned query's T.P. goes, step by step (session 51): on an H200 a PTDM query took 44.1 ms, of which the
seeds 6.3 ms and the optimiser 29.2 ms when each is timed alone (`../gpu_h200_s50/`), so ~9 ms is neither.

  PYTHONPATH=. python results/query_steps_s51/steps.py --family mixed --num 10 --out DIR

1. `steps`: `Planner.plan` itself, with each device program it runs wrapped so that its outputs are blocked on and
   its wall time recorded (the seeds, the optimiser, the chosen trajectory, its states every dt, the exact
   confirmation, every host transfer); the rest of the query's T.P. is host work between them. Blocking removes
   the little overlap of host and device that asynchronous dispatch gives, so the wrapped query is a little slower
   than the plain one, which is timed beside it.
2. `blocks`: the optimiser's cost split into an evaluation's and a check's, from the first problem's seeds with
   1 and all candidates. Convergence is switched off (`converged_fraction=-1`), so that a run is exactly
   `max_iterations / check_every` blocks, each of `check_every + 1` evaluations and one check (the multipliers and
   the goal projection; the acceptance test only where the optimiser tests unconverged candidates, i.e. before the
   check skip of `../check_skip_s51/`), then the final test of every candidate; runs of 120 and 240 iterations with
   `check_every` 20 and 120 give by least squares ms = evaluations * e + checks * c + fixed.
3. `programs` (devices with kernels to trace): one plan of the first problem under the profiler, its device
   kernels grouped into runs of one XLA program (module) each, in order: each run's span, busy time and kernels,
   and the device's idle time before it (the host's work, transfers and launches between programs). Kernels
   without a module (copies) count in the run they fall in; a gap of over `SPLIT_US` splits a program's run.

Medians over problems of the median of `--repeats` calls, after one untimed call. Writes steps_<device>.json.
"""

from __future__ import annotations

import argparse
import collections
import dataclasses
import os
import sys
import tempfile
import time

import jax
import numpy as np
from tqdm import tqdm

from envgen import heldout
from ptdm_jax import benchmarking
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib

BLOCK_RUNS = ((120, 20), (240, 20), (120, 120), (240, 120))  # (iterations, check_every)
SPLIT_US = 200.0


class StepClock:
  """Wraps callables so that each call blocks on its outputs and adds its wall time to `ms[name]`."""

  def __init__(self):
    self.ms = collections.defaultdict(float)

  def wrap(self, name: str, f):
    def timed(*args, **kwargs):
      begin = time.perf_counter()
      out = jax.block_until_ready(f(*args, **kwargs))
      self.ms[name] += 1e3 * (time.perf_counter() - begin)
      return out
    return timed


def instrument(planner: planner_lib.Planner, clock: StepClock) -> None:
  """Routes the planner's device programs and transfers through `clock` (module globals patched: one planner)."""
  method = planner.method
  method._seed = clock.wrap("seed", method._seed)
  planner_lib._optimize_candidates = clock.wrap("optimise", planner_lib._optimize_candidates)
  planner._best = clock.wrap("best trajectory", planner._best)
  planner_lib._states_of_rows = clock.wrap("states every dt", planner_lib._states_of_rows)
  planner._clearances = clock.wrap("exact confirmation", planner._clearances)
  planner_lib.jax = _JaxWithTimedTransfers(clock)


class _JaxWithTimedTransfers:
  """`jax` as the planner module sees it, with `device_get` timed."""

  def __init__(self, clock: StepClock):
    self._get = clock.wrap("device_get", jax.device_get)

  def __getattr__(self, name):
    return self._get if name == "device_get" else getattr(jax, name)


def steps(method_name: str, family: str, problems, capacity, repeats: int) -> dict:
  plain = planner_lib.Planner(method_name, family=family, min_capacity=capacity)
  plan = lambda planner, p: planner.plan([p.scene], [p.start], [p.goal])[0]
  plain_ms = []
  for p in problems:  # compiles every program the queries need before the instrumented planner exists
    plan(plain, p)
    plain_ms.append(float(np.median([plan(plain, p).plan_time_ms for _ in range(repeats)])))
  saved = (planner_lib._optimize_candidates, planner_lib._states_of_rows, planner_lib.jax)
  rows = []
  try:
    planner = planner_lib.Planner(method_name, family=family, min_capacity=capacity)
    clock = StepClock()
    instrument(planner, clock)
    for p, plain_p in zip(tqdm(problems, desc=f"{method_name} steps", unit="problem", file=sys.stderr), plain_ms):
      plan(planner, p)  # its own jit wrappers compile (or hit the cache) here
      runs = []
      for _ in range(repeats):
        clock.ms.clear()
        out = plan(planner, p)
        runs.append({"plan_ms": out.plan_time_ms, **clock.ms})
      keys = sorted({k for r in runs for k in r})
      row = {k: float(np.median([r.get(k, 0.0) for r in runs])) for k in keys}
      row["host_ms"] = row["plan_ms"] - sum(v for k, v in row.items() if k != "plan_ms")
      rows.append({"plain_plan_ms": plain_p, **row, "iterations": out.info.get("iterations"),
                   "success": bool(out.success)})
  finally:
    planner_lib._optimize_candidates, planner_lib._states_of_rows, planner_lib.jax = saved
  keys = sorted({k for r in rows for k in r} - {"success"})
  summary = {k: float(np.median([r.get(k, 0.0) for r in rows])) for k in keys}
  print(method_name, "steps", {k: round(v, 2) for k, v in summary.items()}, file=sys.stderr, flush=True)
  return {"summary": summary, "problems": rows}


def blocks(method_name: str, family: str, problem, capacity, repeats: int) -> dict:
  planner = planner_lib.Planner(method_name, family=family, min_capacity=capacity)
  method = planner.method
  batch, _, _ = planner._stack([problem.scene], [problem.start], [problem.goal])
  params, candidates = jax.block_until_ready(method._seed(method.model, batch, method.key, np.int32(0)))
  total = candidates.active.shape[-1]
  out = {}
  for count in sorted({1, total}):
    take = lambda tree: jax.tree.map(lambda a: a[:, :count], tree)
    rows = []
    for iterations, length in BLOCK_RUNS:
      config = dataclasses.replace(method.config, converged_fraction=-1.0, survivors=0, polish_iterations=0,
                                   max_iterations=iterations, check_every=length)
      run = lambda: planner_lib._optimize_candidates(batch, take(params), take(candidates), config)
      result = jax.block_until_ready(run())
      ms = 1e3 * benchmarking.median_seconds(run, repeats, warmup=0)
      checks = int(np.asarray(result.iterations)[0]) // length
      rows.append({"check_every": length, "checks": checks, "evaluations": checks * (length + 1), "ms": ms})
    design = np.array([[r["evaluations"], r["checks"], 1.0] for r in rows])
    e, c, fixed = np.linalg.lstsq(design, np.array([r["ms"] for r in rows]), rcond=None)[0]
    out[str(count)] = {"runs": rows, "evaluation_ms": float(e), "check_ms": float(c), "fixed_ms": float(fixed)}
    print(method_name, f"{count} candidates: an evaluation {1e3 * e:.1f} us, a check {1e3 * c:.1f} us, "
          f"fixed {fixed:.2f} ms", file=sys.stderr, flush=True)
  return out


def programs(method_name: str, family: str, problem, capacity, trace_dir: str) -> dict:
  from results.optimizer_trace_s28.trace_optimize import trace_events
  planner = planner_lib.Planner(method_name, family=family, min_capacity=capacity)
  plan = lambda: planner.plan([problem.scene], [problem.start], [problem.goal])[0]
  plan(), plan()  # compiles
  with jax.profiler.trace(trace_dir, create_perfetto_trace=True):
    traced = plan()
  device = sorted(trace_events(trace_dir)[0], key=lambda e: e["ts"])
  runs = []
  for e in device:  # consecutive kernels of one module: one run of that program
    module = e.get("args", {}).get("hlo_module")
    last = runs[-1] if runs else None
    if last and (module is None or module == last["module"]) and e["ts"] - last["end"] <= SPLIT_US:
      last["end"] = max(last["end"], e["ts"] + e["dur"])
      last["busy_us"] += e["dur"]
      last["kernels"] += 1
    else:
      runs.append({"module": module or e["name"], "start": e["ts"], "end": e["ts"] + e["dur"], "busy_us": e["dur"],
                   "kernels": 1, "idle_before_us": (e["ts"] - last["end"]) if last else 0.0})
  origin = runs[0]["start"] if runs else 0.0
  rows = [{"module": r["module"][:80], "at_ms": round(1e-3 * (r["start"] - origin), 3),
           "span_us": round(r["end"] - r["start"], 1), "busy_us": round(r["busy_us"], 1), "kernels": r["kernels"],
           "idle_before_us": round(r["idle_before_us"], 1)} for r in runs]
  for r in rows:
    print(method_name, "program", r, file=sys.stderr)
  return {"traced_plan_ms": traced.plan_time_ms, "runs": rows}


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--num", type=int, default=10)
  parser.add_argument("--methods", default="ptdm")
  parser.add_argument("--repeats", type=int, default=3)
  parser.add_argument("--parts", default="steps,blocks,programs", help="comma-separated: steps, blocks, programs")
  parser.add_argument("--out", default=os.path.dirname(os.path.abspath(__file__)))
  args = parser.parse_args(argv)
  problems = heldout.heldout_problems(args.family, args.num)
  capacity = scene_lib.common_capacity([p.scene for p in problems])
  parts = args.parts.split(",")
  result = {"family": args.family, "num": args.num, "seed": heldout.HELDOUT_SEED, "repeats": args.repeats,
            "methods": {}}
  for m in args.methods.split(","):
    result["methods"][m] = {}
    work = {"steps": lambda: steps(m, args.family, problems, capacity, args.repeats),
            "blocks": lambda: blocks(m, args.family, problems[0], capacity, args.repeats),
            "programs": lambda: programs(m, args.family, problems[0], capacity,
                                         tempfile.mkdtemp(prefix="steps_trace_"))}
    for part in ("steps", "blocks", "programs"):  # written after each: a time box that cuts one keeps the others
      if part in parts and (part != "programs" or jax.default_backend() != "cpu"):
        result["methods"][m][part] = work[part]()
        print("wrote", benchmarking.write_result("steps", result, args.out), file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
