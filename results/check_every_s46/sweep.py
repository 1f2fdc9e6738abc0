"""When a learned method accepts a candidate, against its iterations: acceptance needs a feasible candidate whose
cost fell by less than `converged_fraction` (0.05) over a check block (20 iterations), then the polish runs on
(200 at most, 0 in ptdm-fast). On a GPU at batch 1 T.P. follows the iteration count (~0.18 ms each, an H100,
session 45), so an earlier acceptance is a faster plan where the polish recovers the length.

  PYTHONPATH=. python results/check_every_s46/sweep.py --method ptdm --family mixed --num 40

The driver is results/polish_latency_s45/sweep.py (one Planner a variant, compiled on a problem outside the
measured ones, then interleaved problem by problem at batch 1; the planner's verdict; T.D. ratio against the first).
"""
import dataclasses

from ptdm_jax import planner as planner_lib
from results.polish_latency_s45 import sweep

# The learned methods' settings as this sweep found them: it led to the polish's 1e-2 (af79379), and to
# ptdm-hybrid's and ptdm-fast's 0.75 m spread (bac70b4), so their own "default" rows were at 0.5 m ("spread 0.5").
LEARNED = dataclasses.replace(planner_lib.LEARNED_TRAJOPT, polish_fraction=1e-3)
VARIANTS = {  # name: the Planner's keyword arguments
    "default (converged 0.05, check 20)": {"trajopt_config": LEARNED},
    "converged 0.2": {"trajopt_config": dataclasses.replace(LEARNED, converged_fraction=0.2)},
    "first feasible": {"trajopt_config": dataclasses.replace(LEARNED, converged_fraction=1e9)},
    "check 10, converged 0.025": {"trajopt_config": dataclasses.replace(
        LEARNED, check_every=10, screen_iterations=10, converged_fraction=0.025)},
    "check 10, first feasible": {"trajopt_config": dataclasses.replace(
        LEARNED, check_every=10, screen_iterations=10, converged_fraction=1e9)},
    "polish fraction 1e-2": {"trajopt_config": dataclasses.replace(LEARNED, polish_fraction=1e-2)},
    "first feasible, polish fraction 1e-2": {"trajopt_config": dataclasses.replace(
        LEARNED, converged_fraction=1e9, polish_fraction=1e-2)},
    # ptdm-hybrid's spread: 0.5 m (session 38) against wider ones, for D.S. (results/spread_ds_s46)
    "spread 0.5": {"spread": 0.5},
    "spread 0.75": {"spread": 0.75},
}

if __name__ == "__main__":
  sweep.main(VARIANTS, "results/check_every_s46", __doc__)
