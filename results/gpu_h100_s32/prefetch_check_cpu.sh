# This CPU: a 3-chunk Cuboids run (batch 4, seed 5) with --prefetch off, then on: the shards must be identical.
cd /work/main
for p in off on; do
  /usr/bin/time -f "%e s" python -m envgen.generate --config=cuboids --num 12 --out /tmp/p32/thr/d_$p --batch 4 --seed 5 --prefetch $p --summary /tmp/p32/thr/s_$p.json 2>&1 | tr '\r' '\n' | grep -v -i warp | tail -2
done
python - <<'PY'
import glob, numpy as np, json
from ptdm_jax import data
a=sorted(glob.glob('/tmp/p32/thr/d_off/shard-*.npz')); b=sorted(glob.glob('/tmp/p32/thr/d_on/shard-*.npz'))
print(len(a), len(b))
same = all(np.array_equal(x, y) for fa, fb in zip(a, b) for x, y in [(np.load(fa)[k], np.load(fb)[k]) for k in np.load(fa).files])
print('identical shards:', same)
for p in ('off','on'):
  d=json.load(open(f'/tmp/p32/thr/s_{p}.json')); print(p, d['prefetch'], d['valid'], d['stage_seconds'], [c['planning_s'] for c in d['chunks']])
PY
