#!/usr/bin/env bash
# Session 38's GPU call (run from the repository root on the GPU machine, carry [".whl"]):
#   bench  held-out Mixed problems at batch 1, 2 rounds: the classical planner and ptdm-hybrid (PTDM with route seeds
#          and spread 0.5, a method since session 39) in one process (P.R. against the classical planner), then PTDM
#          plain in another, MIXED_NUM problems (default 200); then CUBOIDS_NUM (default 100) Cuboids problems the
#          same way if the box allows
#   quick  the first process of `bench` alone on QUICK_NUM (default 60) Mixed problems, for a call of ~250 s
set -u -o pipefail
python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .whl/*.whl 2>&1 | tail -1
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=/tmp/jax_cache
export PTDM_JAX_COMMIT=${PTDM_JAX_COMMIT:-unknown}
nvidia-smi --query-gpu=name --format=csv,noheader | tee "$OUT/device.txt"
quiet() { tr '\r' '\n' | grep -v -i warp | grep -v 'plan/s\|s/plan\|^\s*$'; }
bench() {  # bench FAMILY NUM TIMEOUT_ROUTE TIMEOUT_PLAIN
  echo "### $(date -u +%T) $1: classical + ptdm-hybrid, $2 problems"
  timeout "$3" python3 -m experiments.benchmark --families "$1" --methods classical,ptdm-hybrid \
    --num "$2" --attempts 2 --sample-counts "" --sweep-problems 0 --out "$OUT/${1}_route" 2>&1 | quiet | tail -8
  echo "### $(date -u +%T) $1: ptdm plain, $2 problems"
  timeout "$4" python3 -m experiments.benchmark --families "$1" --methods ptdm --num "$2" \
    --attempts 2 --sample-counts "" --sweep-problems 0 --out "$OUT/${1}_plain" 2>&1 | quiet | tail -6
}
case ${1:-} in
  bench)
    bench mixed "${MIXED_NUM:-200}" 270 150
    left=$(( ${DEADLINE:-585} - SECONDS - 20 ))
    [ "$left" -gt 120 ] && bench cuboids "${CUBOIDS_NUM:-100}" $(( left * 6 / 10 )) $(( left * 4 / 10 )) ;;
  quick)
    echo "### $(date -u +%T) mixed: classical + ptdm-hybrid, ${QUICK_NUM:-60} problems"
    timeout 200 python3 -m experiments.benchmark --families mixed --methods classical,ptdm-hybrid \
      --num "${QUICK_NUM:-60}" --attempts 2 --sample-counts "" --sweep-problems 0 --out "$OUT/mixed_route" 2>&1 \
      | quiet | tail -8 ;;
  *) echo "usage: gpu.sh bench|quick"; exit 2 ;;
esac
ls -la "$OUT"
