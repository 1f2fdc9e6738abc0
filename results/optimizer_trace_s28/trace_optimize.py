"""Where the optimiser's time goes on a GPU, at batch 1: one PTDM query's `optimize` call traced with the JAX
profiler, its device kernels counted and summed (by kernel and by the source name stack XLA records), and the
cost's value-and-gradient alone timed in a loop of known length; the compiled (optimised) HLO of `optimize` is
written beside them, so that the trace's kernel names (its `hlo_op`) can be read back to the source lines.

  python results/optimizer_trace_s28/trace_optimize.py --out DIR
  # DIR/summary.json, DIR/optimize_hlo.txt.gz, DIR/trace/ (the perfetto trace under plugins/profile/)
"""

import argparse
import collections
import glob
import gzip
import json
import os
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, planner as planner_lib, scene as scene_lib, trajopt


def trace_events(trace_dir: str) -> tuple[list, list, list[str]]:
  """(device events, host events, process names) of the perfetto trace under `trace_dir`."""
  path = glob.glob(os.path.join(trace_dir, "**", "perfetto_trace.json.gz"), recursive=True)[0]
  events = json.load(gzip.open(path))
  events = events["traceEvents"] if isinstance(events, dict) else events
  names = {e["pid"]: e["args"]["name"] for e in events if e.get("ph") == "M" and e.get("name") == "process_name"}
  device = [e for e in events if e.get("ph") == "X" and "GPU" in names.get(e.get("pid"), "")]
  host = [e for e in events if e.get("ph") == "X" and "GPU" not in names.get(e.get("pid"), "")]
  return device, host, sorted(set(names.values()))


def kernel_summary(trace_dir: str) -> dict:
  """Device-side events of the perfetto trace: count, busy time, span, and the largest by name and name stack."""
  device, host, processes = trace_events(trace_dir)
  if not device:
    return {"processes": processes, "device_events": 0,
            "host_events_by_name": collections.Counter(e["name"] for e in host).most_common(25)}
  by_name, by_stack = collections.defaultdict(lambda: [0, 0.0]), collections.defaultdict(lambda: [0, 0.0])
  for e in device:
    by_name[e["name"]][0] += 1
    by_name[e["name"]][1] += e["dur"]
    args = e.get("args", {})
    stack = args.get("tf_op") or args.get("long_name") or args.get("hlo_op") or "?"
    key = "/".join(str(stack).split("/")[-4:])[:160]
    by_stack[key][0] += 1
    by_stack[key][1] += e["dur"]
  top = lambda table: [{"name": k, "count": c, "us": round(t, 1)} for k, (c, t) in
                       sorted(table.items(), key=lambda kv: -kv[1][1])[:40]]
  start, end = min(e["ts"] for e in device), max(e["ts"] + e["dur"] for e in device)
  return {"processes": processes, "device_events": len(device),
          "device_busy_us": round(sum(e["dur"] for e in device), 1), "device_span_us": round(end - start, 1),
          "example_args": [e.get("args", {}) for e in device[:3]],
          "host_events_by_name": collections.Counter(e["name"] for e in host).most_common(25),
          "by_kernel": top(by_name), "by_stack": top(by_stack)}


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--out", required=True)
  parser.add_argument("--problem", type=int, default=2)  # held-out Cuboids problem 2: solved, ~280 iterations
  parser.add_argument("--repeats", type=int, default=5)
  args = parser.parse_args()
  planner = planner_lib.Planner("ptdm", checkpoint=planner_lib.shipped_checkpoint("ptdm", "cuboids"), num_samples=5)
  method = planner.method
  p = heldout.heldout_problems("cuboids", args.problem + 1)[args.problem]
  batch = scene_lib.pad_and_stack([p.scene])
  problems = jax.block_until_ready(planner_lib.prepare_batch(batch, p.start[None].astype(np.float32),
                                                             p.goal[None].astype(np.float32)))
  params, candidates = jax.block_until_ready(method._seed(method.model, problems, method.key, jnp.int32(0)))
  optimize = lambda: jax.block_until_ready(planner_lib._optimize_candidates(problems, params, candidates,
                                                                            method.config))
  result = optimize()  # compiles
  os.makedirs(args.out, exist_ok=True)
  compiled = planner_lib._optimize_candidates.lower(problems, params, candidates, method.config).compile()
  with gzip.open(os.path.join(args.out, "optimize_hlo.txt.gz"), "wt") as f:
    f.write(compiled.as_text())
  times = []
  for _ in range(args.repeats):
    t0 = time.perf_counter()
    optimize()
    times.append(time.perf_counter() - t0)
  iterations = int(result.iterations[0])

  # The cost's value and gradient alone, for the 2 survivors, in a fori_loop of known length.
  config = method.config
  one = jax.tree.map(lambda a: a[0], problems)
  pick = lambda tree: jax.tree.map(lambda a: a[0, :config.survivors], tree)
  x0 = jax.vmap(lambda q: jax.flatten_util.ravel_pytree(q)[0])(pick(params))
  _, unravel = jax.flatten_util.ravel_pytree(jax.tree.map(lambda a: a[0, 0], params))
  cands = pick(candidates)
  value_and_grad = jax.vmap(lambda x, c: jax.value_and_grad(lambda v: trajopt.objective(
      unravel(v), jnp.zeros(2), jnp.asarray(config.penalty_init), c, one, config))(x))
  loop_length = 200

  @jax.jit
  def evaluations(x):
    body = lambda i, x: x - 1e-9 * value_and_grad(x, cands)[1]  # depends on the last, as the optimiser's do
    return jax.lax.fori_loop(0, loop_length, body, x)

  jax.block_until_ready(evaluations(x0))
  loop_times = []
  for _ in range(args.repeats):
    t0 = time.perf_counter()
    jax.block_until_ready(evaluations(x0))
    loop_times.append(time.perf_counter() - t0)

  trace_dir = os.path.join(args.out, "trace")
  with jax.profiler.trace(trace_dir, create_perfetto_trace=True):
    optimize()
  summary = {"device": benchmarking.device_name(), "commit": benchmarking._source_commit(), "jax": jax.__version__,
             "seed": heldout.HELDOUT_SEED, "problem": p.id, "iterations": iterations,
             "optimize_ms_median": 1e3 * float(np.median(times)),
             "optimize_us_per_iteration": 1e6 * float(np.median(times)) / iterations,
             "value_and_grad_us_per_evaluation_of_2": 1e6 * float(np.median(loop_times)) / loop_length,
             "trace": kernel_summary(trace_dir)}
  summary["trace"]["device_events_per_iteration"] = summary["trace"]["device_events"] / iterations
  json.dump(summary, open(os.path.join(args.out, "summary.json"), "w"), indent=1)
  print(json.dumps({k: v for k, v in summary.items() if k != "trace"}, indent=1), file=sys.stderr)
  print({k: summary["trace"].get(k) for k in ("device_events", "device_busy_us", "device_span_us",
                                               "device_events_per_iteration")}, file=sys.stderr)


if __name__ == "__main__":
  main()
