"""D.S. of the raw network paths at 2-6 samples (`experiments.benchmark.diversity`, the benchmark's own measure) for
each sampler: `ptdm:S` is PTDM with `spread` S m, any other name a learned method with its shipped checkpoint.

  PYTHONPATH=. python results/spread_s38/ds.py FAMILY NUM SAMPLERS   # e.g. cuboids 100 ptdm:0,ptdm:0.5,ddpm,atdm
"""
import sys

from envgen import heldout
from experiments import benchmark
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib

family, num = sys.argv[1], int(sys.argv[2])
problems = heldout.heldout_problems(family, num)
capacity = scene_lib.common_capacity([p.scene for p in problems])
counts = range(2, 7)
for sampler in sys.argv[3].split(","):
  name, _, spread = sampler.partition(":")
  method = planner_lib.make_method(name, family=family, **({"spread": float(spread)} if spread else {}))
  scores = benchmark.diversity(method, problems, counts, capacity)
  print(family, sampler, " ".join(f"{scores[n]:.3f}" for n in counts), flush=True)
