"""The paper's comparison, every method on every family: S.R., T.P. (median, p95), T.D., P.R., D.S.

  python -m experiments.benchmark                       # shipped checkpoints, built-in held-out problems
  python -m experiments.benchmark --families cuboids --methods ptdm,classical --num 50 --samples 5
  python -m experiments.benchmark --methods ptdm+classical ...   # PTDM, re-planning its failures classically
  python -m experiments.benchmark --families mixed --methods ptdm,ptdm-hybrid,classical   # ours beside the paper's

Held-out problems come from `envgen.heldout` (fixed seed, disjoint from the engine's training seeds).
Success is strict: the planner's verdict, then the MJX referee on every 0.01 s state (whole body against
the scene, self-collision), untimed. T.P. is per query at batch 1, after compilation, network and
optimisation included. P.R. is T.D. over the classical planner's T.D. on the problems both solved.
D.S. is measured on the raw network paths for 2..6 samples; T.P. against the sample count on a subset.
Writes results/benchmark_<device>.json and results/benchmark_<device>_*.png, and prints the table.
Without a GPU the defaults finish in about 10 minutes with a cold compilation cache (session 40: 9.4 min).
On a GPU the defaults plan 1,000 problems a family: each method's row took 1.8-3.6 min on an H200 without the
D.S. sweep (session 47); the JSON is rewritten after every row, so a run that is stopped keeps its finished rows.
"""

from __future__ import annotations

import argparse
import collections
import os
import sys
import time

import jax
import numpy as np
from tqdm import tqdm

from envgen import heldout
from envgen.families import FAMILIES
from experiments.plan import add_learned_flags
from ptdm_jax import benchmarking, metrics
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib

# Every planner method, learned ones first (the order of the tables).
ALL_METHODS = (*planner_lib.LEARNED_METHODS, *(m for m in planner_lib.METHODS if m not in planner_lib.LEARNED_METHODS))
# A learned method whose failures the classical planner re-plans, named "<method>+classical" (not in the defaults).
WITH_FALLBACK = tuple(f"{m}+classical" for m in planner_lib.LEARNED_METHODS)
# The default: the paper's comparison. ptdm-hybrid and ptdm-fast, ours, are asked for by name: on this CPU the
# hybrid's rows added 5.3 min of compiles and referee to the other rows' 16.8 (results/defaults_s39).
PAPER_METHODS = tuple(m for m in ALL_METHODS if m not in planner_lib.METHOD_OPTIONS)


def make_planner(spec: str, family: str, args, min_capacity: tuple[int, int, int]) -> planner_lib.Planner:
  method, _, fallback = spec.partition("+")
  kwargs = {"min_capacity": min_capacity} | ({"fallback": fallback} if fallback else {})
  if method in planner_lib.LEARNED_METHODS:
    checkpoint = (os.path.join(args.checkpoints, os.path.basename(planner_lib.shipped_checkpoint(method, family)))
                  if args.checkpoints else None)
    kwargs |= dict(checkpoint=checkpoint, family=family, num_samples=args.samples, attempts=args.attempts)
    kwargs |= planner_lib.given_options(method, args.route_seeds, args.spread, args.polish)
  return planner_lib.Planner(method, **kwargs)


def plan_all(planner, problems, desc: str) -> list:
  benchmarking.warm_up(planner, [[p] for p in problems])  # compile every capacity bucket outside the timing
  return [planner.plan([p.scene], [p.start], [p.goal], ids=[p.id])[0]
          for p in tqdm(problems, desc=desc, unit="plan", file=sys.stderr, leave=False)]


def shared_capacities(capacities: dict[str, tuple[int, int, int]], max_extra_slots: int) -> dict[str, tuple]:
  """Each family's (boxes, spheres, cylinders) capacity, raised to the largest other one that holds it with at most
  `max_extra_slots` more slots in all. A cold benchmark then compiles each method once for both families (on
  this CPU ~2 minutes of compiles a family, session 34), where the padded slots cost a little planning time
  (the grids are built over every slot: Cuboids at Indoor's (64, 4, 8) has 10 more than its own 66)."""
  out = {}
  for name, capacity in capacities.items():
    holders = [c for c in capacities.values() if all(a >= b for a, b in zip(c, capacity))
               and sum(c) - sum(capacity) <= max_extra_slots]  # `capacity` itself among them
    out[name] = tuple(max(holders, key=sum))
  return out


def diversity(method: planner_lib.LearnedMethod, problems, counts, capacity: tuple[int, int, int]) -> dict:
  """Mean D.S. of the raw network paths per sample count. The first n of one draw of the most samples are the
  n-sample draw itself (tests/test_planner_learned.py), so the network compiles once, not once per count."""
  if not counts:
    return {}
  scenes = [p.scene for p in problems]
  batch = scene_lib.pad_and_stack(scenes, capacity)
  prepared = planner_lib.prepare_batch(batch, np.stack([p.start for p in problems]).astype(np.float32),
                                       np.stack([p.goal for p in problems]).astype(np.float32))
  paths = method.sample_paths(prepared, max(counts))
  per_problem = [metrics.diversity_scores(paths[i], scenes[i], counts) for i in range(len(problems))]
  return {n: float(np.mean([scores[n] for scores in per_problem])) for n in counts}


REFEREE_REFUSAL = "the MJX referee found a collision (scene or self) in a plan the planner accepted"


def row_of(problems, outputs, min_capacity) -> dict:
  # The referee checks every 0.01 s state: on a CPU it takes longer than the planning.
  began = time.perf_counter()
  strict = benchmarking.strict_successes(problems, outputs, min_capacity, desc="referee")
  referee_s = time.perf_counter() - began
  times = np.array([o.plan_time_ms for o in outputs])
  durations = np.array([o.duration_s if s else np.nan for o, s in zip(outputs, strict)], dtype=float)
  return {"problems": len(outputs), "success_rate": float(np.mean(strict)),
          "plan_time_ms_median": float(np.median(times)), "plan_time_ms_p95": float(np.percentile(times, 95)),
          "duration_s_mean": float(np.nanmean(durations)) if np.any(strict) else None,
          "durations": durations.tolist(),
          # Per problem, so that a T.P. can be read as iterations times the cost of one (none for OMPL's plans).
          "plan_times_ms": times.tolist(), "iterations": [o.info.get("iterations") for o in outputs],
          # Who made each strict success: the method itself, or its fallback.
          "solved_by": dict(collections.Counter(o.info.get("expert", o.method) for o, s in zip(outputs, strict) if s)),
          # Why each problem failed, by id: the planner's reason, or the referee's where it refused a plan.
          "failures": {p.id: o.info["failure"] if not o.success else REFEREE_REFUSAL
                       for p, o, s in zip(problems, outputs, strict) if not s},
          "referee_s": referee_s}  # untimed in T.P.; a row's wall time includes it


def print_table(result: dict) -> None:
  width = max([len("method")] + [len(m) for rows in result["families"].values() for m in rows])
  header = (f"{'family':8} {'method':{width}} {'S.R.%':>6} {'T.P.med ms':>11} {'T.P.p95 ms':>11} {'T.D. s':>7} "
            f"{'P.R.':>6} {'D.S.':>6}")
  print(header)
  print("-" * len(header))
  for family, rows in result["families"].items():
    for method, r in rows.items():
      if "skipped" in r:
        print(f"{family:8} {method:{width}} skipped: {r['skipped']}")
        continue
      fmt = lambda v, spec: format(v, spec) if v is not None else format("-", ">" + spec.split(".")[0])
      ds = r.get("diversity", {}).get(str(result["samples"]))
      print(f"{family:8} {method:{width}} {100 * r['success_rate']:6.1f} {r['plan_time_ms_median']:11.1f} "
            f"{r['plan_time_ms_p95']:11.1f} {fmt(r['duration_s_mean'], '7.2f')} "
            f"{fmt(r.get('planning_ratio'), '6.3f')} {fmt(ds, '6.3f')}")


def print_failures(result: dict) -> None:
  """Each row's failures counted by the first clause of their reasons (the JSON has each problem's whole one)."""
  for family, rows in result["families"].items():
    for method, r in rows.items():
      if r.get("failures"):
        counts = collections.Counter(reason.split(";")[0] for reason in r["failures"].values())
        print(f"{family} {method}: {len(r['failures'])} failed: "
              + "; ".join(f"{n} {reason}" for reason, n in counts.most_common()))


def plot(result: dict, prefix: str) -> list[str]:
  """The paper's figures: D.S. and T.P. against the sample count; S.R. and P.R. per encoder."""
  import matplotlib
  matplotlib.use("Agg")
  import matplotlib.pyplot as plt

  def save(fig, axes, name):
    for ax in axes:
      if ax.lines or ax.patches:
        ax.legend(fontsize=6)
      else:  # say why a panel is empty rather than leave bare axes
        ax.text(0.5, 0.5, "not measured in this run", ha="center", va="center", transform=ax.transAxes)
    fig.suptitle(result["device"], fontsize=8)
    fig.tight_layout()
    fig.savefig(prefix + name, dpi=110)
    plt.close(fig)
    return prefix + name

  fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
  for family, rows in result["families"].items():
    for method, r in rows.items():
      for ax, key in zip(axes, ("diversity", "plan_time_by_samples")):
        if r.get(key):
          n = sorted(int(k) for k in r[key])
          ax.plot(n, [r[key][str(k)] for k in n], marker="o", label=f"{family} {method}")
  axes[0].set(xlabel="samples", ylabel="D.S.", title="diversity")
  axes[1].set(xlabel="samples", ylabel="median T.P. (ms)", title="planning time")
  paths = [save(fig, axes, "_samples.png")]

  encoders = ("ptdm", "ptdm-pspace", "ptdm-attention")
  fig, axes = plt.subplots(1, 2, figsize=(9, 3.2))
  families = list(result["families"])
  width = 0.8 / len(encoders)
  for i, enc in enumerate(encoders):
    rows = [result["families"][f].get(enc, {}) for f in families]
    if not any("success_rate" in r for r in rows):
      continue  # skipped everywhere (no checkpoint): no empty legend entry
    x = np.arange(len(families)) + i * width
    axes[0].bar(x, [100 * r.get("success_rate", np.nan) for r in rows], width, label=enc)
    axes[1].bar(x, [r.get("planning_ratio") or np.nan for r in rows], width, label=enc)
  for ax, name in zip(axes, ("S.R. (%)", "P.R.")):
    ax.set_xticks(np.arange(len(families)) + 0.4 - width / 2, families)
    ax.set_title(name)
  paths.append(save(fig, axes, "_encoders.png"))
  return paths


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--families", default=",".join(FAMILIES))
  parser.add_argument("--methods", default=",".join(PAPER_METHODS), help="comma-separated (default: the paper's "
                      "comparison; add ptdm-hybrid or ptdm-fast, ours, or <learned method>+classical by name)")
  parser.add_argument("--num", type=int, default=None, help="held-out problems per family (default: 1000 on "
                      "a GPU, 4 on a CPU)")
  add_learned_flags(parser)
  parser.add_argument("--sample-counts", default="2,3,4,5,6", help="sample counts of the D.S./T.P. sweep")
  parser.add_argument("--sweep-problems", type=int, default=None, help="problems in the T.P.-by-samples sweep "
                      "(default: 20 on a GPU, 0 = no sweep on a CPU, where each count is another compile)")
  parser.add_argument("--batch", type=int, default=1, help="> 1: also measure plans/s at this batch size")
  parser.add_argument("--max-shared-slots", type=int, default=16, help="pad a family's scenes to another "
                      "family's capacity when that adds at most this many slots, so that the two share compiled "
                      "programs (0: each family its own)")
  parser.add_argument("--checkpoints", default=None, help="folder of model folders (default: assets/checkpoints)")
  parser.add_argument("--out", default="results")
  parser.add_argument("--seed", type=int, default=heldout.HELDOUT_SEED)
  args = parser.parse_args(argv)
  on_gpu = jax.devices()[0].platform != "cpu"
  num = args.num or (1000 if on_gpu else 4)
  methods = [m for m in args.methods.split(",") if m]
  unknown = [m for m in methods if m not in ALL_METHODS + WITH_FALLBACK]
  if unknown:
    parser.error(f"--methods: unknown {unknown}; valid: {list(ALL_METHODS + WITH_FALLBACK)}")
  counts = [int(c) for c in args.sample_counts.split(",") if c]
  sweep_problems = min(num, 20 if on_gpu else 0) if args.sweep_problems is None else args.sweep_problems
  print(f"device: {benchmarking.device_name()}  problems/family: {num}  seed: {args.seed}", file=sys.stderr)

  began = time.perf_counter()
  result = {"device": benchmarking.device_name(), "seed": args.seed, "num": num, "samples": args.samples,
            "attempts": args.attempts, "route_seeds": args.route_seeds,
            "spread": args.spread, "polish": args.polish, "batch": args.batch, "families": {}}
  # Classical first: P.R. divides by its durations.
  order = sorted(methods, key=lambda m: m != "classical")
  problem_sets = {family: heldout.heldout_problems(family, num, args.seed) for family in args.families.split(",")}
  # Every scene padded to the largest one's slots: each method compiles once per family, not once per size; and a
  # family to another's slots where that costs few (programs shared across the two).
  capacities = shared_capacities({family: scene_lib.common_capacity([p.scene for p in problems])
                                  for family, problems in problem_sets.items()}, args.max_shared_slots)
  result["capacities"] = {family: list(capacity) for family, capacity in capacities.items()}
  for family, problems in problem_sets.items():
    capacity = capacities[family]
    rows = result["families"].setdefault(family, {})
    for method in order:
      method_began = time.perf_counter()
      try:
        planner = make_planner(method, family, args, capacity)
      except ValueError as err:  # a missing checkpoint or package: report, go on
        rows[method] = {"skipped": str(err)}
        print(f"{family} {method}: skipped ({err})", file=sys.stderr)
        continue
      row = row_of(problems, plan_all(planner, problems, f"{family} {method}"), capacity)
      if args.batch > 1:
        row["plans_per_s_batched"] = benchmarking.batched_rate(planner, problems, args.batch)
      if isinstance(planner.method, planner_lib.LearnedMethod) and not planner.fallback:  # once per network
        row["diversity"] = {str(k): v for k, v in diversity(planner.method, problems, counts, capacity).items()}
        by_samples = {}
        for n in counts if sweep_problems else ():
          swept = make_planner(method, family, argparse.Namespace(**{**vars(args), "samples": n}), capacity)
          by_samples[str(n)] = float(np.median([o.plan_time_ms for o in plan_all(swept, problems[:sweep_problems],
                                                                                   f"{method} x{n}")]))
        row["plan_time_by_samples"] = by_samples or None
      if isinstance(planner.method, planner_lib.LearnedMethod):  # what ran, ptdm-hybrid's own options included
        row["options"] = {"route_seeds": planner.method.route_seeds, "spread": planner.method.spread,
                          "polish": planner.method.config.polish_iterations}
      row["wall_s"] = time.perf_counter() - method_began  # compiling, planning, referee and D.S. of this row
      rows[method] = row
      # Rewritten after every row, so that a long run that is stopped keeps the rows it finished.
      benchmarking.write_result("benchmark", {**result, "complete": False}, args.out)
      print(f"{family} {method}: S.R. {100 * row['success_rate']:.1f}%  T.P. {row['plan_time_ms_median']:.1f} ms",
            file=sys.stderr)
    classical = rows.get("classical", {})
    if "durations" in classical:
      for method, row in rows.items():
        if "durations" in row and method != "classical":
          row["planning_ratio"] = metrics.planning_ratio(np.array(row["durations"]),
                                                         np.array(classical["durations"]))
  result["wall_s"] = time.perf_counter() - began
  path = benchmarking.write_result("benchmark", {**result, "complete": True}, args.out)
  print_table(result)
  print_failures(result)
  for p in plot(result, path[:-len(".json")]):
    print(f"wrote {p}", file=sys.stderr)
  print(f"wrote {path}; {result['wall_s'] / 60:.1f} min in all", file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
