"""Usage: PYTHONPATH=. python variants.py MODEL_DIR 30. CPU solve time and planner-verdict success of PTDM variants (samples, prune spacings) on held-out cuboids."""
import time, sys, numpy as np, jax
from envgen import heldout
from ptdm_jax import planner as planner_lib, scene as scene_lib
ckpt = sys.argv[1]; n = int(sys.argv[2])
probs = heldout.heldout_problems("cuboids", n)
import dataclasses
L = planner_lib.LEARNED_TRAJOPT
variants = [dict(num_samples=k, spacings=sp) for k, sp in ((5, (0.5, 0.2)), (3, (0.5, 0.2)), (5, (0.5,)), (5, (0.2,)))]
variants += [dict(num_samples=5, spacings=(0.5,), trajopt_config=dataclasses.replace(L, samples_per_piece=k)) for k in (4, 3)]
variants += [dict(num_samples=5, spacings=sp, trajopt_config=dataclasses.replace(L, check_every=ce, converged_fraction=cf))
             for sp, ce, cf in (((0.5,), 10, 0.05), ((0.5,), 5, 0.05), ((0.5,), 10, 0.02), ((0.5, 0.2), 10, 0.05),
                                ((0.5, 0.2), 10, 1.0), ((0.5, 0.2), 5, 0.05))]
for v in variants:
  p = planner_lib.Planner(planner_lib.LearnedMethod("ptdm", checkpoint=ckpt, **v))
  m = p.method; rows = []
  for i, pr in enumerate(probs):
    batch = scene_lib.pad_and_stack([pr.scene])
    problems = jax.block_until_ready(p._prepare(batch, np.asarray(pr.start, np.float32)[None], np.asarray(pr.goal, np.float32)[None]))
    for rep in range(2 if i == 0 else 1):
      t = time.perf_counter(); result, _ = jax.block_until_ready(m.solve(problems)); tt = time.perf_counter() - t
    rows.append((tt, int(np.asarray(result.iterations).ravel()[0]), bool(np.asarray(result.success).ravel()[0])))
  a = np.array(rows, float)
  print({k: (x.samples_per_piece, x.check_every, x.converged_fraction) if k == "trajopt_config" else x for k, x in v.items()}, f"verdict S.R. {a[:, 2].mean():.2f}  median solve {np.median(a[:, 0]) * 1e3:.0f} ms  median iters {np.median(a[:, 1]):.0f}", flush=True)
