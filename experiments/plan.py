"""Plans every problem of a JSON Lines file and writes one plan line per problem.

  python -m experiments.plan --problems P.jsonl --method classical --out R.jsonl
  python -m experiments.plan --problems P.jsonl --method ptdm --family cuboids --out R.jsonl

Learned methods (ptdm, ptdm-hybrid, ptdm-fast, ptdm-pspace, ptdm-attention, atdm, ddpm) use the family's shipped
checkpoint in assets/checkpoints/ unless --checkpoint names a model folder (an exported model or a training workdir).

A line that cannot be read (bad JSON, a malformed scene, a start in collision, ...) gets a plan line
with "success": false and an "error" naming the field, and the run goes on.
"""

from __future__ import annotations

import argparse
import json
import os
import sys

import jax
from tqdm import tqdm

from envgen import scene_io
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib


def read_problem_lines(path: str) -> list[tuple[str, scene_io.Problem | None, str | None]]:
  """(id, problem or None, error or None) for every non-blank line of a problems file."""
  base_dir = os.path.dirname(os.path.abspath(path))
  out, cache = [], {}
  with open(path) as f:
    for number, line in enumerate(f, start=1):
      if not line.strip():
        continue
      fallback_id = f"line{number}"
      try:
        data = json.loads(line)
      except json.JSONDecodeError as err:
        out.append((fallback_id, None, f"line {number}: not valid JSON: {err.msg}"))
        continue
      pid = str(data.get("id", fallback_id)) if isinstance(data, dict) else fallback_id
      try:
        out.append((pid, scene_io.problem_from_dict(data, base_dir, scene_cache=cache), None))
      except ValueError as err:
        out.append((pid, None, f"line {number}: {err}"))
  return out


def add_learned_flags(parser: argparse.ArgumentParser) -> None:
  """The learned methods' flags, shared by the plan and benchmark commands (`planner.given_options` reads the last
  three)."""
  parser.add_argument("--samples", type=int, default=5, help="learned methods: network samples per query")
  parser.add_argument("--attempts", type=int, default=1, help="learned methods: rounds of samples per query (a "
                      "failed round is retried with the next primitives, anchors or noise)")
  parser.add_argument("--route-seeds", action=argparse.BooleanOptionalAction, default=None, help="learned "
                      "methods: the classical planner's routes join the network's candidates in the first round "
                      "(results/hybrid_seeds_s37; default: the method's own, on in ptdm-hybrid and ptdm-fast only)")
  parser.add_argument("--spread", type=float, default=None, help="PTDM's samplers (the others ignore it): take "
                      "primitives whose base paths lie at least this far apart (m, mean distance) before the next "
                      "most probable (learned.spread_order; default: the method's own, "
                      f"{planner_lib.HYBRID_OPTIONS['spread']} m in ptdm-hybrid and ptdm-fast, else 0)")
  parser.add_argument("--polish", type=int, default=None, help="learned methods: at most this many iterations the "
                      "accepted plan alone runs on to shorten it, stopping once it gains less than "
                      f"{planner_lib.LEARNED_TRAJOPT.polish_fraction * 100:g} %% a check (default: the method's own, "
                      f"{planner_lib.LEARNED_TRAJOPT.polish_iterations}, 0 in ptdm-fast; on a GPU at batch 1 each "
                      "costs ~0.18 ms: results/polish_latency_s45)")


def main(argv: list[str] | None = None) -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--problems", required=True, help="problems file (JSON Lines)")
  parser.add_argument("--method", default="classical", help=f"one of {sorted(planner_lib.METHODS)}")
  parser.add_argument("--out", required=True, help="plans file to write (JSON Lines)")
  parser.add_argument("--batch-size", type=int, default=8, help="problems planned together in one call")
  parser.add_argument("--fallback", default=None, choices=("classical", "ompl"),
                      help="re-plan failures: with the classical planner (one batch), or with OMPL RRT-Connect seeds")
  parser.add_argument("--family", default="cuboids", help="learned methods: whose shipped checkpoint to use")
  parser.add_argument("--checkpoint", default=None, help="learned methods: a model folder")
  add_learned_flags(parser)
  args = parser.parse_args(argv)
  if args.batch_size < 1:
    parser.error("--batch-size must be >= 1")
  kwargs = {}
  if args.method in planner_lib.LEARNED_METHODS:
    kwargs = dict(family=args.family, checkpoint=args.checkpoint, num_samples=args.samples, attempts=args.attempts)
    kwargs |= planner_lib.given_options(args.method, args.route_seeds, args.spread, args.polish)
  entries = read_problem_lines(args.problems)
  # Plans are kept by line position, so repeated ids do not overwrite each other.
  good = [(k, p) for k, (_, p, err) in enumerate(entries) if err is None]
  if good:  # every scene padded to the largest one's slots: one compiled program for the whole file
    kwargs["min_capacity"] = scene_lib.common_capacity([p.scene for _, p in good])
  try:
    planner = planner_lib.Planner(args.method, fallback=args.fallback, **kwargs)
  except ValueError as err:
    parser.error(str(err))
  plans: list[dict | None] = [None if err is None else {"id": pid, "method": args.method, "success": False,
                                                        "plan_time_ms": 0.0, "error": err}
                              for pid, _, err in entries]
  print(f"{len(entries)} problems, {len(good)} readable, method {args.method}, device {jax.devices()[0]}",
        file=sys.stderr)
  with tqdm(total=len(good), unit="plan", file=sys.stderr) as bar:
    for begin in range(0, len(good), args.batch_size):
      chunk = good[begin:begin + args.batch_size]
      # Pad the last batch by repeating its first problem, so every batch has one compiled shape.
      padded = chunk + [chunk[0]] * (args.batch_size - len(chunk))
      outputs = planner.plan([p.scene for _, p in padded], [p.start for _, p in padded],
                             [p.goal for _, p in padded], ids=[p.id for _, p in padded])
      for (k, _), out in zip(chunk, outputs):
        plans[k] = out.to_json()
      successes = sum(plans[k]["success"] for k, _ in good[:begin + len(chunk)])
      bar.update(len(chunk))
      bar.set_postfix(success=f"{successes}/{begin + len(chunk)}")
  with open(args.out, "w") as f:
    for plan in plans:
      f.write(json.dumps(plan) + "\n")
  solved = sum(1 for p in plans if p["success"])
  print(f"wrote {args.out}: {solved}/{len(entries)} solved", file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
