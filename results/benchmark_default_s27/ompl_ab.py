import os, sys, time, argparse, json
os.environ["PTDM_JAX_CACHE"] = ""
import experiments
from experiments import benchmark as b
from envgen import heldout
from ptdm_jax import scene as scene_lib
import ptdm_jax
ps = heldout.heldout_problems("indoor", 4, heldout.HELDOUT_SEED)
args = argparse.Namespace(checkpoints=None, samples=5, attempts=1)
try:
  cap = scene_lib.common_capacity([p.scene for p in ps]); pl = b.make_planner("ompl", "indoor", args, cap)
except TypeError:
  pl = b.make_planner("ompl", "indoor", args)
from ptdm_jax import benchmarking
t = time.perf_counter(); buckets = benchmarking.warm_up(pl, [[p] for p in ps]); warm = time.perf_counter() - t
c0 = pl._optimize_one._cache_size()
outs = [pl.plan([p.scene], [p.start], [p.goal])[0] for p in ps]
print(json.dumps({"code": ptdm_jax.__file__, "buckets": buckets, "warm_s": warm, "compiles_in_warmup": c0,
                  "compiles_in_timed": pl._optimize_one._cache_size() - c0,
                  "times_ms": [round(o.plan_time_ms) for o in outs], "success": [o.success for o in outs]}))
