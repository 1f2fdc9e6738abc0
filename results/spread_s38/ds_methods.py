"""D.S. of the raw network paths at 2-6 samples of other learned methods (ddpm, atdm) on the same problems.

  PYTHONPATH=. python results/spread_s38/ds_methods.py FAMILY NUM METHODS   # e.g. cuboids 100 ddpm,atdm
"""
import sys, numpy as np
from envgen import heldout
from ptdm_jax import planner as planner_lib, metrics, scene as scene_lib
fam = sys.argv[1]; N = int(sys.argv[2])
probs = heldout.heldout_problems(fam, N)
batch = scene_lib.pad_and_stack([p.scene for p in probs])
prep = planner_lib.prepare_batch(batch, np.stack([p.start for p in probs]).astype(np.float32), np.stack([p.goal for p in probs]).astype(np.float32))
for name in sys.argv[3].split(","):
  m = planner_lib.make_method(name, family=fam)
  paths = np.asarray(m.sample_paths(prep, 6))
  per = [metrics.diversity_scores(paths[i], probs[i].scene, range(2, 7)) for i in range(N)]
  print(fam, name, " ".join(f"{np.mean([d[n] for d in per]):.3f}" for n in range(2, 7)), flush=True)
