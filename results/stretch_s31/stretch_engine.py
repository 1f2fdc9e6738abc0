"""Engine chunks with and without the stretch of infeasible candidates: optimizer rejects and valid samples."""
import sys, json, dataclasses, time
from envgen import generate
from ptdm_jax import classical, trajopt

batch, chunks = int(sys.argv[1]), int(sys.argv[2])
out = {}
for stretch in (False, True):
  cfg = classical.ClassicalConfig()
  cfg = dataclasses.replace(cfg, trajopt=dataclasses.replace(cfg.trajopt, stretch_infeasible=stretch, max_iterations=140))
  engine = generate.Engine("cuboids", generate.EngineConfig(batch=batch, classical=cfg), seed=77)
  t = time.perf_counter()
  shards = [engine.chunk(i) for i in range(chunks)]
  durations = [float(d) for s in shards for d in s.duration]
  out[str(stretch)] = {"valid": sum(len(s) for s in shards), "rejects": dict(engine.rejects),
                       "mean_duration": sum(durations) / len(durations), "seconds": time.perf_counter() - t,
                       "ids": sorted(str(i) for s in shards for i in s.problem_id)}
t, f = set(out["True"].pop("ids")), set(out["False"].pop("ids"))
out["gained"], out["lost"] = sorted(t - f), sorted(f - t)
print(json.dumps(out, indent=1))
