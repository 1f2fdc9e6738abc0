"""Demo on built-in problems: one held-out problem per scene family, planned by PTDM with the family's
shipped checkpoint (assets/checkpoints/<family>), or by the classical planner where none is shipped or where
PTDM finds no trajectory (the output says which planner made each plan).

  python -m experiments.demo [--out demo_out] [--method auto|ptdm|classical] [--families cuboids] [--num 1]

Writes the problems, the plans (design.md formats) and a top-view picture of each plan to --out.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from envgen import families, heldout, scene_io  # noqa: E402
from ptdm_jax import benchmarking, robot, sdf  # noqa: E402
from ptdm_jax import planner as planner_lib  # noqa: E402


def draw(ax, problem, plan):
  grid = sdf.build_base_grid(problem.scene)
  arm = sdf.build_sdf_grid(problem.scene)
  lo, hi = np.asarray(problem.scene.bounds_min), np.asarray(problem.scene.bounds_max)
  extent = [lo[0], hi[0], lo[1], hi[1]]
  ax.imshow(np.min(np.asarray(arm.values), axis=2).T < 0, origin="lower", extent=extent, cmap="Greys", alpha=0.6)
  ax.contour(np.asarray(grid.values).T, levels=[robot.DDMOMA.base_radius], extent=extent, colors="k", linewidths=0.8)
  if plan.states is not None:
    ax.plot(plan.states[:, 0], plan.states[:, 1], "b-", lw=2)
  ax.plot(*problem.start[:2], "go", ms=8)
  ax.plot(*problem.goal[:2], "r*", ms=12)
  verdict = f"{plan.duration_s:.1f} s, {plan.plan_time_ms:.0f} ms" if plan.success else "failed"
  ax.set_title(f"{problem.extra['family']} ({made_by(plan)}): {verdict}")
  ax.set_aspect("equal")


def timed_plan(planner, problem):
  """The plan of one problem; the first call compiles for this scene capacity, the second is timed."""
  planner.plan([problem.scene], [problem.start], [problem.goal], ids=[problem.id])
  return planner.plan([problem.scene], [problem.start], [problem.goal], ids=[problem.id])[0]


def made_by(plan) -> str:
  """The method, and the fallback that made the plan where the method failed."""
  expert = plan.info.get("expert", plan.method)
  return plan.method if expert == plan.method else f"{plan.method}, re-planned by {expert}"


def status(plan) -> str:
  verdict = f"success, {plan.duration_s:.2f} s trajectory" if plan.success else f"failed ({plan.info.get('failure')})"
  return f"{verdict}, planned in {plan.plan_time_ms:.0f} ms"


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--out", default="demo_out")
  parser.add_argument("--families", default=",".join(families.FAMILIES))
  parser.add_argument("--method", default="auto", choices=("auto", "ptdm", "classical"))
  parser.add_argument("--num", type=int, default=1, help="held-out problems per family (the first ones)")
  args = parser.parse_args(argv)
  if args.num < 1:
    parser.error(f"--num: expected a positive count, got {args.num}")
  os.makedirs(args.out, exist_ok=True)
  print(f"device: {benchmarking.device_name()}", file=sys.stderr)
  names = args.families.split(",")
  planners = {}
  for name in names:
    shipped = os.path.isdir(planner_lib.shipped_checkpoint("ptdm", name))
    method = "ptdm" if args.method == "ptdm" or (args.method == "auto" and shipped) else "classical"
    if args.method == "auto" and not shipped:
      print(f"{name}: no shipped PTDM checkpoint in assets/checkpoints/{name}; using the classical planner",
            file=sys.stderr)
    # In auto mode a failed PTDM plan is re-planned classically, and the output says so.
    fallback = "classical" if method == "ptdm" and args.method == "auto" else None
    planners[name] = (planner_lib.Planner(method, family=name, fallback=fallback) if method == "ptdm"
                      else planner_lib.Planner(method))
  problems = [(name, p) for name in names for p in heldout.heldout_problems(name, args.num)]
  scene_io.write_problems(os.path.join(args.out, "problems.jsonl"), [p for _, p in problems])
  rows, cols = (1, len(names)) if args.num == 1 else (len(names), args.num)  # a row per family, or one row
  fig, axes = plt.subplots(rows, cols, figsize=(5 * cols, 5 * rows), squeeze=False)
  with open(os.path.join(args.out, "plans.jsonl"), "w") as f:
    for ax, (name, problem) in zip(axes.ravel(), problems):
      plan = timed_plan(planners[name], problem)
      f.write(json.dumps(plan.to_json()) + "\n")
      draw(ax, problem, plan)
      print(f"{problem.id} ({made_by(plan)}): {status(plan)}", file=sys.stderr)
  fig.tight_layout()
  fig.savefig(os.path.join(args.out, "plans.png"), dpi=80)
  print(f"wrote {args.out}/problems.jsonl, plans.jsonl, plans.png", file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
