"""Which subsets of PTDM's 32 denoised paths (one per primitive, by probability) are the most diverse: the top n,
greedy on mean base distance (xy0.5), farthest-point among the top M (fpsM: M = 32 ignores probability, the
ceiling of any choice from this library), farthest-point on swept-volume IoU (volfps12).

  PYTHONPATH=. python results/spread_s38/ds_selection.py FAMILY NUM
"""
import sys, numpy as np, jax.numpy as jnp
from envgen import heldout
from ptdm_jax import planner as planner_lib, metrics, scene as scene_lib
fam = sys.argv[1]; N = int(sys.argv[2])
probs = heldout.heldout_problems(fam, N)
m = planner_lib.make_method("ptdm", family=fam)
batch = scene_lib.pad_and_stack([p.scene for p in probs])
prep = planner_lib.prepare_batch(batch, np.stack([p.start for p in probs]).astype(np.float32), np.stack([p.goal for p in probs]).astype(np.float32))
paths = np.asarray(m.sample_paths(prep, 32))  # (N, 32, 64, 10) rank order
def ds(vol, idx):
  v = vol[list(idx)]; union = np.sum(np.any(v, 0)); return 1 - np.mean(np.sum(v, (1,2,3)) / max(union, 1))
res = {k: {n: [] for n in range(2, 7)} for k in ["top", "xy0.5", "fps8", "fps12", "fps32", "volfps12"]}
for i, p in enumerate(probs):
  sc = p.scene
  extent = np.asarray(sc.bounds_max) - np.asarray(sc.bounds_min)
  shape = tuple(int(n) for n in np.ceil(extent / 0.1))
  vol = np.asarray(metrics._swept_volumes(jnp.asarray(paths[i]), jnp.asarray(sc.bounds_min), shape, 0.1))
  xy = paths[i][..., :2]
  dxy = np.mean(np.linalg.norm(xy[:, None] - xy[None], axis=-1), -1)
  inter = np.einsum('ixyz,jxyz->ij', vol.astype(np.float32), vol.astype(np.float32))
  sizes = np.diag(inter); iou = inter / (sizes[:, None] + sizes[None] - inter)
  def greedy(close, n):
    chosen = [0]
    for k in range(1, 32):
      if len(chosen) == n: break
      if all(not close(k, j) for j in chosen): chosen.append(k)
    rest = [k for k in range(32) if k not in chosen]
    return chosen + rest[:n - len(chosen)]
  def fps(dist, M, n):
    chosen = [0]
    while len(chosen) < n:
      rest = [k for k in range(M) if k not in chosen]
      chosen.append(max(rest, key=lambda k: min(dist[k, j] for j in chosen)))
    return chosen
  for n in range(2, 7):
    res["top"][n].append(ds(vol, range(n)))
    res["xy0.5"][n].append(ds(vol, greedy(lambda a, b: dxy[a, b] < 0.5, n)))
    for M in (8, 12, 32): res[f"fps{M}"][n].append(ds(vol, fps(dxy, M, n)))
    res["volfps12"][n].append(ds(vol, fps(1 - iou, 12, n)))
for k, v in res.items():
  print(fam, k, " ".join(f"{np.mean(v[n]):.3f}" for n in range(2, 7)))
