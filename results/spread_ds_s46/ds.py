"""D.S. of PTDM against the spread between its primitives (`learned.spread_order`), with ATDM and the shipped DDPM
on the same held-out problems, one process. At `spread` 0.5 (ptdm-hybrid's) PTDM is above session 45's DDPM at
3-6 samples and 0.007 below it at 2 (results/ds_s45).

  PYTHONPATH=. python results/spread_ds_s46/ds.py --family cuboids --num 100

The driver is results/ds_s45/ds.py: `experiments.benchmark.diversity`, one draw of 6 samples a problem, its first n.
"""
from results.ds_s45 import ds

VARIANTS = {**{f"ptdm, spread {s}": ("ptdm", s) for s in (0.5, 0.75, 1.0, 1.5)}, "atdm": ("atdm", None),
            "ddpm": ("ddpm", None)}

if __name__ == "__main__":
  ds.main(VARIANTS, "results/spread_ds_s46", __doc__)
