"""First-call (compile) and steady plan times of PTDM, ATDM, DDPM in one fresh process (no persistent cache), shipped
models, held-out cuboid problems. Usage: PYTHONPATH=<checkout> python compile_ab.py (run at d9d87a1 and at 81c9495:
compile_d9d87a1.log, compile_shared.log)."""
import time, json
from envgen import heldout
from ptdm_jax import planner as planner_lib
problems = heldout.heldout_problems("cuboids", 6)
out = {}
for name in ("ptdm", "atdm", "ddpm"):
  p = planner_lib.Planner(name)
  pr = problems[0]
  t = time.perf_counter(); first = p.plan([pr.scene], [pr.start], [pr.goal])[0]; first_s = time.perf_counter() - t
  tps, ok, dur = [], [], []
  for pr in problems[1:]:
    o = p.plan([pr.scene], [pr.start], [pr.goal])[0]
    tps.append(o.plan_time_ms); ok.append(o.success); dur.append(o.duration_s)
  out[name] = dict(first_call_s=round(first_s, 1), tp_ms=[round(x) for x in tps], success=ok,
                   durations=[None if d is None else round(d, 3) for d in dur])
  print(name, out[name], flush=True)
print(json.dumps(out))
