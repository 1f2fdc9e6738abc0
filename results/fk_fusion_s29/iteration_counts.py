"""Iterations the classical planner runs per problem in the expert engine's setting (Cuboids, chunks 0-3 of seed 0 at
batch 32, this CPU): the counts, success, and the share solved within each cap.  python iteration_counts.py 4"""
import sys, time, json
import jax, numpy as np
from envgen import generate, families, problems as problems_lib
from ptdm_jax import classical, planner as planner_lib
cfg = generate.EngineConfig()
fam = families.family_config("cuboids")
@jax.jit
def run(sk, pk):
  scenes = jax.vmap(families.generate, (0, None))(sk, fam)
  starts, goals, ok = jax.vmap(problems_lib.sample_problem)(pk, scenes)
  problems = jax.vmap(planner_lib.prepare)(scenes, starts, goals)
  out = jax.vmap(classical.plan, (0, None))(problems, cfg.classical)
  return ok, out.result.success, out.result.iterations
rows = []
for chunk in range(int(sys.argv[1])):
  sk, pk = generate.chunk_keys(0, chunk, 32)
  t = time.time(); ok, s, it = jax.block_until_ready(run(sk, pk)); print(chunk, time.time() - t, file=sys.stderr)
  rows += [dict(ok=bool(a), success=bool(b), iterations=int(c)) for a, b, c in zip(ok, s, it)]
json.dump(rows, open("results/fk_fusion_s29/iteration_counts.json", "w"))
it = np.array([r["iterations"] for r in rows if r["ok"]]); su = np.array([r["success"] for r in rows if r["ok"]])
print("n", len(it), "success", su.mean(), "iters mean", it.mean(), "max", it.max())
for cap in (100, 140, 160, 200, 240, 300, 400):
  print(cap, "solved within", np.mean(su & (it <= cap)))
