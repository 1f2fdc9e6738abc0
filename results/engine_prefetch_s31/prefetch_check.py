"""A prefetched engine run writes the same shards as chunk() one at a time, and its timing at a small batch."""
import sys, os, json, time, shutil
import numpy as np
from envgen import generate
from ptdm_jax import data as data_lib, classical

batch = int(sys.argv[1]) if len(sys.argv) > 1 else 4
num = int(sys.argv[2]) if len(sys.argv) > 2 else 12
out = {}
for prefetch in ((False, True) if "--reverse" in sys.argv else (True, False)):
  d = f"/tmp/p31/prefetch_{prefetch}"
  shutil.rmtree(d, ignore_errors=True)
  engine = generate.Engine("cuboids", generate.EngineConfig(batch=batch, prefetch=prefetch), seed=5)
  engine.chunk(0)  # compile outside the timing
  shutil.rmtree(d, ignore_errors=True)
  t = time.perf_counter()
  s = engine.run(num, d, progress=False)
  out[str(prefetch)] = {"seconds": time.perf_counter() - t, "valid": s["valid"], "chunks": len(s["chunks"]),
                        "stage_seconds": s["stage_seconds"], "steady": s["steady_valid_per_second"]}
a = sorted(data_lib.shard_files("/tmp/p31/prefetch_True")); b = sorted(data_lib.shard_files("/tmp/p31/prefetch_False"))
same = [os.path.basename(x) for x in a] == [os.path.basename(x) for x in b]
for x, y in zip(a, b):
  sx, sy = data_lib.read_shard(x), data_lib.read_shard(y)
  same &= bool(np.array_equal(sx.path, sy.path) and np.array_equal(sx.start, sy.start) and np.array_equal(sx.duration, sy.duration))
out["identical_shards"] = same
print(json.dumps(out, indent=1))
