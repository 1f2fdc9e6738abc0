"""The L-BFGS direction's forms on a GPU, in one process: the two-loop recursion (`trajopt._lbfgs_direction`) against
the compact form, with its triangular solves by the solver (`compact`) or written out (`compact_unrolled`). The
script swaps the form in before anything is traced (session 37's A/B; the compact form measured slower on an H200
and was not kept). For each form, in turn:
  - one PTDM query's `optimize` (shipped Cuboids model, held-out problem 2, 5 samples): median of 7 runs, us per
    iteration, and device kernels per iteration from a profiler trace (optimizer_trace_s28's summary);
  - PTDM (5 samples, 2 rounds) and the classical planner at batch 1 on held-out problems 0..NUM-1 of FAMILY:
    success, iterations, T.D. and T.P. per problem (the first problem's T.P., which compiles, is left out).
Compiled programs are dropped between the forms (`jax.clear_caches`), so each form is traced afresh.

  python results/compact_lbfgs_s37/gpu_ab.py --family mixed --num 50 --out DIR   # DIR/ab.json
"""
import argparse
import importlib.util
import json
import os
import sys
import tempfile
import time

import jax
import jax.numpy as jnp
import numpy as np

from envgen import heldout
from ptdm_jax import benchmarking, planner as planner_lib, scene as scene_lib, trajopt

_trace_path = os.path.join(os.path.dirname(__file__), "..", "optimizer_trace_s28", "trace_optimize.py")
_spec = importlib.util.spec_from_file_location("trace_optimize", _trace_path)
trace_optimize = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(trace_optimize)

two_loop = trajopt._two_loop_direction


def solver_solve(r, rhs, transpose):
  """R x = rhs (R^T x = rhs with `transpose`) for upper-triangular R, by the triangular solver (cuBLAS trsv on a GPU)."""
  return jax.lax.linalg.triangular_solve(r, rhs[:, None], left_side=True, lower=False, transpose_a=transpose)[:, 0]


def substitution_solve(r, rhs, transpose):
  """The same by back (forward, with `transpose`) substitution written out as scalar operations: no solver call."""
  m = r.shape[0]
  x = [None] * m
  for i in (range(m) if transpose else reversed(range(m))):
    acc = rhs[i]
    for j in (range(i) if transpose else range(i + 1, m)):
      acc = acc - (r[j, i] if transpose else r[i, j]) * x[j]
    x[i] = acc / r[i, i]
  return jnp.stack(x)


def compact_form(solve):
  """-H grad for the L-BFGS inverse Hessian H in its compact form (Byrd, Nocedal and Schnabel 1994): the memory's
  Gram matrix and its products with the gradient as two matrix products, then two m x m triangular solves."""
  def direction(grad, s, y, rho):
    m = s.shape[0]
    pairs = jnp.concatenate([s[::-1], y[::-1]])  # (2m, D): the oldest pair first, as the compact form orders them
    gram, projection = pairs @ pairs.T, pairs @ grad
    s_y, y_y, s_g, y_g = gram[:m, m:], gram[m:, m:], projection[:m], projection[m:]
    filled = rho[::-1] > 0.0
    # R: the upper triangle of S^T Y; an empty slot (zero s and y) gets a unit diagonal and so contributes nothing.
    r = jnp.triu(s_y) + jnp.diag(jnp.where(filled, 0.0, 1.0))
    first = jnp.minimum(1.0, 1.0 / jnp.maximum(jnp.linalg.norm(grad), 1e-12))
    gamma = jnp.where(rho[0] > 0.0, 1.0 / (rho[0] * jnp.dot(y[0], y[0]) + 1e-30), first)
    u = solve(r, s_g, False)
    p = solve(r, jnp.diagonal(s_y) * u + gamma * (y_y @ u - y_g), True)
    return -(gamma * (grad - pairs[m:].T @ u) + pairs[:m].T @ p)
  return direction


FORMS = {"two_loop": two_loop, "compact": compact_form(solver_solve),
         "compact_unrolled": compact_form(substitution_solve)}


def optimize_timing(repeats: int = 7) -> dict:
  planner = planner_lib.Planner("ptdm", checkpoint=planner_lib.shipped_checkpoint("ptdm", "cuboids"), num_samples=5)
  method = planner.method
  p = heldout.heldout_problems("cuboids", 3)[2]
  batch = scene_lib.pad_and_stack([p.scene])
  problems = jax.block_until_ready(planner_lib.prepare_batch(batch, p.start[None].astype(np.float32),
                                                             p.goal[None].astype(np.float32)))
  params, candidates = jax.block_until_ready(method._seed(method.model, problems, method.key, jnp.int32(0)))
  optimize = lambda: jax.block_until_ready(planner_lib._optimize_candidates(problems, params, candidates,
                                                                            method.config))
  result = optimize()
  times = []
  for _ in range(repeats):
    t0 = time.perf_counter()
    optimize()
    times.append(time.perf_counter() - t0)
  iterations = int(result.iterations[0])
  out = {"problem": p.id, "iterations": iterations, "success": bool(result.success[0]),
         "optimize_ms_median": 1e3 * float(np.median(times)),
         "us_per_iteration": 1e6 * float(np.median(times)) / iterations}
  if jax.default_backend() == "gpu":
    with tempfile.TemporaryDirectory() as trace_dir:
      with jax.profiler.trace(trace_dir, create_perfetto_trace=True):
        optimize()
      kernels = trace_optimize.kernel_summary(trace_dir)
    out.update(kernels_per_iteration=kernels["device_events"] / iterations,
               device_busy_us=kernels["device_busy_us"], device_span_us=kernels["device_span_us"],
               top_kernels=kernels.get("by_kernel", [])[:12])
  return out


def planner_rows(method: str, family: str, num: int) -> dict:
  problems = heldout.heldout_problems(family, 100)[:num]
  cap = scene_lib.common_capacity([p.scene for p in heldout.heldout_problems(family, 100)], (1, 1, 1))
  options = dict(family=family, num_samples=5, attempts=2, checkpoint=planner_lib.shipped_checkpoint("ptdm", family))
  planner = planner_lib.Planner(method, min_capacity=cap, **(options if method == "ptdm" else {}))
  rows = []
  for p in problems:
    out = planner.plan([p.scene], [p.start], [p.goal], ids=[p.id])[0]
    rows.append({"i": len(rows), "success": bool(out.success), "duration_s": out.duration_s,
                 "iterations": out.info["iterations"], "plan_ms": out.plan_time_ms})
  times = [r["plan_ms"] for r in rows[1:]]
  return {"solved": sum(r["success"] for r in rows), "of": len(rows),
          "failed": [r["i"] for r in rows if not r["success"]],
          "iterations_median": float(np.median([r["iterations"] for r in rows])),
          "plan_ms_median": float(np.median(times)), "plan_ms_p95": float(np.percentile(times, 95)), "rows": rows}


def main():
  parser = argparse.ArgumentParser()
  parser.add_argument("--family", default="mixed")
  parser.add_argument("--num", type=int, default=50)
  parser.add_argument("--methods", default="ptdm,classical")
  parser.add_argument("--forms", default="two_loop,compact")
  parser.add_argument("--out", required=True)
  args = parser.parse_args()
  os.makedirs(args.out, exist_ok=True)
  report = {"device": benchmarking.device_name(), "commit": benchmarking._source_commit(), "jax": jax.__version__,
            "seed": heldout.HELDOUT_SEED, "family": args.family, "forms": {}}
  for turn, name in enumerate(args.forms.split(",")):
    form = FORMS[name]
    jax.clear_caches()
    trajopt._lbfgs_direction = form  # read when `_search_step` is traced
    t0 = time.perf_counter()
    entry = {"optimize": optimize_timing()}
    print(name, json.dumps(entry["optimize"])[:400], file=sys.stderr, flush=True)
    for method in filter(None, args.methods.split(",")):
      entry[method] = planner_rows(method, args.family, args.num)
      print(name, method, {k: v for k, v in entry[method].items() if k != "rows"}, file=sys.stderr, flush=True)
    entry["seconds"] = time.perf_counter() - t0
    report["forms"][name if name not in report["forms"] else f"{name}_{turn}"] = entry
    json.dump(report, open(os.path.join(args.out, "ab.json"), "w"), indent=1)


if __name__ == "__main__":
  main()
