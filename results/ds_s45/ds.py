"""D.S. (the raw network samples' diversity) of PTDM with and without `spread`, ATDM and the shipped DDPM on the same
held-out problems, one process (session 45; the DDPM is the GPU-trained one of that session).

  PYTHONPATH=. python results/ds_s45/ds.py --family cuboids --num 100 --out results/ds_s45

D.S. reads the network's paths only (no optimiser), so this CPU gives the GPU's figures up to float rounding:
`experiments.benchmark.diversity`, one draw of 6 samples a problem, its first n for n = 2..6.
"""
import argparse
import json
import os

import jax

from envgen import heldout
from experiments import benchmark
from ptdm_jax import benchmarking, planner as planner_lib, scene as scene_lib

VARIANTS = {"ptdm": ("ptdm", 0.0), "ptdm, spread 0.5 (ptdm-hybrid's)": ("ptdm", 0.5), "atdm": ("atdm", None),
            "ddpm": ("ddpm", None)}


def main(variants: dict = VARIANTS, out: str = "results/ds_s45", doc: str = __doc__):
  """Also the driver of later D.S. sweeps (results/spread_ds_s46/ds.py)."""
  parser = argparse.ArgumentParser(description=doc.split("\n\n")[0])
  parser.add_argument("--family", default="cuboids")
  parser.add_argument("--num", type=int, default=100)
  parser.add_argument("--seed", type=int, default=heldout.HELDOUT_SEED)
  parser.add_argument("--out", default=out)
  args = parser.parse_args()
  problems = heldout.heldout_problems(args.family, args.num, args.seed)
  capacity = scene_lib.common_capacity([p.scene for p in problems])
  counts = (2, 3, 4, 5, 6)
  rows = {}
  for name, (method, spread) in variants.items():
    if not os.path.isdir(planner_lib.shipped_checkpoint(method, args.family)):
      print(f"{name:34s} skipped: no shipped {method} model for {args.family}", flush=True)
      continue
    options = {} if spread is None else {"spread": spread}
    learned = planner_lib.LearnedMethod(method, family=args.family, **options)
    rows[name] = {str(n): d for n, d in benchmark.diversity(learned, problems, counts, capacity).items()}
    print(f"{name:34s} " + " ".join(f"{rows[name][str(n)]:.3f}" for n in counts), flush=True)
  os.makedirs(args.out, exist_ok=True)
  path = os.path.join(args.out, f"ds_{args.family}_{benchmarking.device_tag()}.json")
  with open(path, "w") as f:
    json.dump({"device": jax.devices()[0].device_kind, "commit": benchmarking._source_commit(), "seed": args.seed,
               "family": args.family, "num": args.num, "diversity": rows}, f, indent=1)
  print("wrote", path)


if __name__ == "__main__":
  main()
