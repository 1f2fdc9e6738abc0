#!/usr/bin/env bash
# GPU calls prepared in session 50 and not yet run (its device time went to session 49's optimiser A/B,
# `results/gpu_h200_s50/`); from the repository root on the GPU machine, carry [".whl"], back to back on one warm
# machine, with PTDM_JAX_COMMIT set:
#   mixed   the classical planner, PTDM (2 rounds) and ATDM on the first 1,000 held-out Mixed problems, one card
#   more    the rows no card has run on 1,000 problems: Cuboids `ptdm-hybrid`, Indoor ATDM and `ptdm-hybrid`
# Boxes sized for a warm machine (a fresh one compiles for ~60 s more a row); the benchmark rewrites its JSON
# after every row, so a box that cuts a run keeps the rows it finished.
source experiments/gpu_env.sh
case ${1:-} in
  mixed)
    bench 195 mixed classical 1000 mixed_classical
    bench 195 mixed ptdm 1000 mixed_ptdm
    bench 195 mixed atdm 1000 mixed_atdm ;;
  more)
    bench 195 cuboids ptdm-hybrid 1000 cuboids_hybrid
    bench 195 indoor atdm 1000 indoor_atdm
    bench 195 indoor ptdm-hybrid 1000 indoor_hybrid ;;
  *) echo "usage: gpu.sh mixed|more"; exit 2 ;;
esac
ls -la "$OUT"
