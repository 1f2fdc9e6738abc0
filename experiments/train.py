"""Train the learned planner of one family.

  python -m experiments.train --config=cuboids [--workdir=runs/cuboids] [--config.train.num_steps=20000 ...]
  python -m experiments.train --config=cuboids:smoke      # a whole tiny run in about a minute on CPU

Config names: family[:variant...] (see experiments/configs); `--config.a.b=value` overrides any field.
Resumes from the workdir's latest checkpoint. Writes config.json, primitives.npz, checkpoints/,
metrics.jsonl, loss.png and eval.json into the workdir and prints the summary.
"""

from __future__ import annotations

import argparse
import ast
import json
import sys

from experiments import configs


def apply_overrides(config, overrides: list[str]):
  """Applies `--config.a.b=value` strings; a value is parsed as a Python literal of the field's type."""
  for item in overrides:
    if not item.startswith("--config.") or "=" not in item:
      raise ValueError(f"{item!r}: expected --config.FIELD=VALUE")
    path, text = item[len("--config."):].split("=", 1)
    *parents, leaf = path.split(".")
    node = config
    for p in parents:
      node = node[p] if p in node else None
      if node is None:
        raise ValueError(f"--config.{path}: no such field")
    if leaf not in node:
      raise ValueError(f"--config.{path}: no such field")
    old = node[leaf]
    try:
      value = text if isinstance(old, str) else ast.literal_eval(text)
    except (ValueError, SyntaxError) as err:
      raise ValueError(f"--config.{path}: cannot read {text!r} as a {type(old).__name__}") from err
    if isinstance(old, float) and isinstance(value, int):
      value = float(value)
    node[leaf] = value
  return config


def main(argv=None) -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--config", required=True, help="e.g. cuboids, mixed:smoke, indoor:ddpm")
  parser.add_argument("--workdir", default=None, help="default runs/<config name with : as ->")
  parser.add_argument("--distributed", action="store_true",
                      help="multi-host: jax.distributed.initialize() from the cluster's environment (or "
                           "JAX_COORDINATOR_ADDRESS, JAX_NUM_PROCESSES, JAX_PROCESS_ID) before training")
  args, rest = parser.parse_known_args(argv)
  try:
    config = apply_overrides(configs.get(args.config), rest)
  except ValueError as err:
    parser.error(str(err))
  import jax
  from ptdm_jax import train  # after flag parsing: a wrong flag fails before JAX starts
  if args.distributed:
    jax.distributed.initialize()
  workdir = args.workdir or "runs/" + args.config.replace(":", "-")
  summary = train.train_and_evaluate(config, workdir)
  print(json.dumps(summary, indent=1))
  return 0


if __name__ == "__main__":
  sys.exit(main())
