"""CPU A/B at batch 1: the batched confirmation (HEAD) against 02d39ec's one-plan confirmation, same process."""
import sys, time, json
import numpy as np
sys.path.insert(0, "/tmp/p31")
import old_planner
from envgen import heldout
from ptdm_jax import benchmarking, planner as new_planner, scene as scene_lib

num = int(sys.argv[1]) if len(sys.argv) > 1 else 12
problems = heldout.heldout_problems("cuboids", num)
cap = scene_lib.common_capacity([p.scene for p in problems], (1, 1, 1))
planners = {}
for name, mod in (("new", new_planner), ("old", old_planner)):
  p = mod.Planner("ptdm", min_capacity=cap, family="cuboids", num_samples=5, attempts=2, checkpoint="/work/main/assets/checkpoints/cuboids")
  spent = []
  orig = p._confirm
  def timed(*a, _orig=orig, _spent=spent, **k):
    t = time.perf_counter(); r = _orig(*a, **k); _spent.append(1e3 * (time.perf_counter() - t)); return r
  p._confirm = timed
  benchmarking.warm_up(p, [[q] for q in problems])
  planners[name] = (p, spent)
rows = {"new": [], "old": []}
for q in problems:
  for name in ("new", "old", "new", "old") if len(rows["new"]) % 2 == 0 else ("old", "new", "old", "new"):
    p, spent = planners[name]
    spent.clear()
    out = p.plan([q.scene], [q.start], [q.goal], ids=[q.id])[0]
    rows[name].append((out.plan_time_ms, sum(spent), out.success))
summary = {name: {"plan_ms_median": float(np.median([r[0] for r in v])), "confirm_ms_median": float(np.median([r[1] for r in v])),
                  "solved": int(sum(r[2] for r in v)), "runs": len(v)} for name, v in rows.items()}
print(json.dumps(summary, indent=1))
