"""D.S. of PTDM's raw network paths at 2-6 samples for each --spread value (the planner's own sampler).

  PYTHONPATH=. python results/spread_s38/ds_spread.py FAMILY NUM SPREADS   # e.g. cuboids 100 0,0.5,0.8
"""
import sys, numpy as np
from envgen import heldout
from ptdm_jax import planner as planner_lib, metrics, scene as scene_lib
fam = sys.argv[1]; N = int(sys.argv[2]); spreads = [float(x) for x in sys.argv[3].split(",")]
probs = heldout.heldout_problems(fam, N)
batch = scene_lib.pad_and_stack([p.scene for p in probs])
prep = planner_lib.prepare_batch(batch, np.stack([p.start for p in probs]).astype(np.float32), np.stack([p.goal for p in probs]).astype(np.float32))
for spread in spreads:
  m = planner_lib.make_method("ptdm", family=fam, spread=spread)
  paths = np.asarray(m.sample_paths(prep, 6))
  per = [metrics.diversity_scores(paths[i], probs[i].scene, range(2, 7)) for i in range(N)]
  print(fam, spread, " ".join(f"{np.mean([d[n] for d in per]):.3f}" for n in range(2, 7)), flush=True)
