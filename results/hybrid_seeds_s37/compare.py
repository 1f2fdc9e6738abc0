"""One line comparing a hybrid run (hybrid.py) with a PTDM run (../attempts_mixed_s37/rounds.py) of the same problems:
solved, T.P. median and p95 (the first, compiling, problem left out), problems lost, and T.D. of those both solve.

  python results/hybrid_seeds_s37/compare.py FAMILY HYBRID.json PTDM.json
"""
import json, sys, numpy as np
fam, hf, bf = sys.argv[1], sys.argv[2], sys.argv[3]
h = json.loads(open(hf).read().strip().splitlines()[-1]); b = json.loads(open(bf).read().strip().splitlines()[-1])
bok = {r['i']: r for r in b['rows'] if r['success']}; hy = {r['i']: r for r in h['rows']}
both = [i for i in bok if hy[i]['success']]
ratio = np.array([hy[i]['duration_s'] / bok[i]['duration_s'] for i in both])
tp = lambda d: np.median([r['plan_ms'] for r in d['rows'][1:]])
p95 = lambda d: np.percentile([r['plan_ms'] for r in d['rows'][1:]], 95)
print(fam, 'ptdm', len(bok), b['failed'], 'T.P. %.0f p95 %.0f' % (tp(b), p95(b)), '| hybrid', h['solved'], h['failed'],
      'T.P. %.0f p95 %.0f' % (tp(h), p95(h)), '| lost', [i for i in bok if not hy[i]['success']],
      '| TD ratio mean %.3f median %.3f (%.2f-%.2f) shorter %d longer %d; mean TD %.2f / %.2f' % (
      ratio.mean(), np.median(ratio), ratio.min(), ratio.max(), (ratio < 0.999).sum(), (ratio > 1.001).sum(),
      np.mean([bok[i]['duration_s'] for i in both]), np.mean([hy[i]['duration_s'] for i in both])),
      '| round-1 hybrid', sum(1 for r in h['rows'] if r['round'] == 1))
