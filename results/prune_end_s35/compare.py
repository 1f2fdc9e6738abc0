"""Old against new prune_ab.py outputs: S.R., T.P., and T.D. over the problems both solved.

  python results/prune_end_s35/compare.py OLD.json NEW.json
"""
import json, sys, numpy as np
load=lambda f: json.loads(''.join(l for l in open(f) if 'warp' not in l.lower()))
a=load(sys.argv[1]); b=load(sys.argv[2])
for d,n in ((a,'old'),(b,'new')): print(n, {k:v for k,v in d.items() if k!='rows'}, 'T.P. median', round(np.median([r['plan_ms'] for r in d['rows']])))
both=[(x,y) for x,y in zip(a['rows'],b['rows']) if x['success'] and y['success']]
print('both', len(both), 'TD old', round(np.mean([x['duration_s'] for x,_ in both]),3), 'new', round(np.mean([y['duration_s'] for _,y in both]),3),
      'mean ratio', round(np.mean([y['duration_s']/x['duration_s'] for x,y in both]),4),
      'shorter', sum(y['duration_s'] < x['duration_s'] - 1e-3 for x,y in both), 'longer', sum(y['duration_s'] > x['duration_s'] + 1e-3 for x,y in both))
print('iters old', np.median([x['iterations'] for x,_ in both]), 'new', np.median([y['iterations'] for _,y in both]))
