#!/usr/bin/env bash
# Session 44's planned GPU call (repository root on the GPU machine, carry [".whl"]):
#   parts   where a single query's T.P. goes inside `Planner.plan` (results/planner_parts_s44/parts.py), the classical
#           planner and PTDM, 20 Mixed problems each (~3 min); then PTDM and ptdm-hybrid on 100 Mixed problems at
#           batch 1 with session 44's later stage (every candidate together where the survivors fail; ~4 min)
set -u -o pipefail
python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .whl/*.whl 2>&1 | tail -1
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=/tmp/jax_cache
export PTDM_JAX_COMMIT=${PTDM_JAX_COMMIT:-unknown}
nvidia-smi --query-gpu=name --format=csv,noheader | tee "$OUT/device.txt"
quiet() { tr '\r' '\n' | grep -v -i warp | grep -v 'plan/s\|s/plan\|^\s*$' | tail -${1:-10}; }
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
