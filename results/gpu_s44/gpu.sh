#!/usr/bin/env bash
# Session 44's planned GPU call (repository root on the GPU machine, carry [".whl"]):
#   parts   where a single query's T.P. goes inside `Planner.plan` (results/planner_parts_s44/parts.py), the classical
#           planner and PTDM, 20 Mixed problems each (~3 min); then PTDM and ptdm-hybrid on 100 Mixed problems at
#           batch 1 with session 44's later stage (every candidate together where the survivors fail; ~4 min)
source experiments/gpu_env.sh
case ${1:-} in
  parts)
    for method in classical ptdm; do
      echo "### $(date -u +%T) a single query's parts: $method, 20 Mixed problems"
      timeout 120 python3 results/planner_parts_s44/parts.py --method $method --family mixed --num 20 --out "$OUT" \
        2>&1 | quiet 12
    done
    echo "### $(date -u +%T) mixed: ptdm,ptdm-hybrid, 100 problems"
    timeout 300 python3 -m experiments.benchmark --families mixed --methods ptdm,ptdm-hybrid --num 100 --attempts 2 \
      --sample-counts= --sweep-problems 0 --out "$OUT/mixed100" 2>&1 | quiet 6 ;;
  *) echo "usage: gpu.sh parts"; exit 2 ;;
esac
ls -la "$OUT"
