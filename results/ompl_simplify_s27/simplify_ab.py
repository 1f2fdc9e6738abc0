"""OMPL's path simplification, untimed (as ompl_fallback does) or capped at the search's time limit: time it takes,
and the ompl method's S.R., T.P. and T.D. on the same held-out problems (alternating per problem)."""
import json, os, sys, time
os.environ.setdefault("PTDM_JAX_CACHE", "")
import experiments  # noqa: F401
import numpy as np
from envgen import heldout
from ptdm_jax import benchmarking, ompl_fallback
from ptdm_jax import planner as planner_lib
from ptdm_jax import scene as scene_lib

CAP = {"untimed": 0.0, "capped": 2.0}
log = []


class Timed(ompl_fallback.og.SimpleSetup):
  cap = 0.0
  def simplifySolution(self, duration=0.0):
    begin = time.perf_counter()
    super().simplifySolution(Timed.cap)
    log.append(time.perf_counter() - begin)


ompl_fallback.og.SimpleSetup = Timed
family, num = sys.argv[1], int(sys.argv[2])
problems = heldout.heldout_problems(family, num, heldout.HELDOUT_SEED)
cap = scene_lib.common_capacity([p.scene for p in problems])
planner = planner_lib.Planner("ompl", min_capacity=cap)
benchmarking.warm_up(planner, [[p] for p in problems])
rows = {k: [] for k in CAP}
for i, p in enumerate(problems):
  for name in (list(CAP) if i % 2 == 0 else list(CAP)[::-1]):
    Timed.cap = CAP[name]
    del log[:]
    (out,) = planner.plan([p.scene], [p.start], [p.goal])
    strict = benchmarking.strict_success(p, out, cap)
    rows[name].append({"success": strict, "time_ms": out.plan_time_ms, "simplify_s": sum(log),
                       "duration_s": out.duration_s if strict else None})
  print(i, {k: (v[-1]["success"], round(v[-1]["time_ms"]), round(v[-1]["simplify_s"], 2)) for k, v in rows.items()},
        file=sys.stderr, flush=True)
summary = {}
for name, r in rows.items():
  ok = [x for x in r if x["success"]]
  summary[name] = {"success_rate": len(ok) / len(r), "time_ms_median": float(np.median([x["time_ms"] for x in r])),
                   "time_ms_p95": float(np.percentile([x["time_ms"] for x in r], 95)),
                   "simplify_s_median": float(np.median([x["simplify_s"] for x in r])),
                   "simplify_s_max": float(np.max([x["simplify_s"] for x in r])),
                   "duration_s_mean": float(np.mean([x["duration_s"] for x in ok])) if ok else None}
both = [(a["duration_s"], b["duration_s"]) for a, b in zip(rows["untimed"], rows["capped"]) if a["success"] and b["success"]]
summary["duration_ratio_capped_over_untimed_mean"] = float(np.mean([b / a for a, b in both])) if both else None
print(json.dumps({"device": benchmarking.device_name(), "family": family, "num": num, "seed": heldout.HELDOUT_SEED,
                  "commit": benchmarking.SOURCE_COMMIT, "summary": summary, "rows": rows}, indent=1))
