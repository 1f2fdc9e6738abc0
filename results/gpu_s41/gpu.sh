#!/usr/bin/env bash
# Session 41's planned GPU calls (run from the repository root on the GPU machine, carry [".whl"]), issued one after
# the other on one warm machine, to measure the full-precision products (results/tf32_s41) against the same
# problems before them (results/gpu_h200_s41):
#   bench   200 held-out Mixed problems: the classical planner and ptdm-hybrid in one process (P.R.), then PTDM alone;
#           then 100 Cuboids problems the same way (~470 s on an H200)
#   indoor  100 held-out Indoor problems, classical, PTDM and ptdm-hybrid in one process (~225 s), then PTDM's batch
#           throughput on 128 Mixed problems (results/batch_rounds_s33/batch_profile.py, ~255 s)
set -u -o pipefail
python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .whl/*.whl 2>&1 | tail -1
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=/tmp/jax_cache
export PTDM_JAX_COMMIT=${PTDM_JAX_COMMIT:-unknown}
nvidia-smi --query-gpu=name --format=csv,noheader | tee "$OUT/device.txt"
quiet() { tr '\r' '\n' | grep -v -i warp | grep -v 'plan/s\|s/plan\|^\s*$' | tail -8; }
run() {  # run TIMEOUT FAMILY NUM METHODS OUTDIR
  echo "### $(date -u +%T) $2: $4, $3 problems"
  timeout "$1" python3 -m experiments.benchmark --families "$2" --methods "$4" --num "$3" --attempts 2 \
    --sample-counts "" --sweep-problems 0 --out "$OUT/$5" 2>&1 | quiet
}
case ${1:-} in
  bench)
    run 240 mixed 200 classical,ptdm-hybrid mixed_route
    run 150 mixed 200 ptdm mixed_plain
    run 110 cuboids 100 classical,ptdm-hybrid cuboids_route
    run 70 cuboids 100 ptdm cuboids_plain ;;
  indoor)
    run 280 indoor 100 classical,ptdm,ptdm-hybrid indoor
    echo "### $(date -u +%T) batch throughput"
    timeout 280 bash results/gpu_s34/gpu.sh batch 2>&1 | grep -v -i warp | tail -8 ;;
  *) echo "usage: gpu.sh bench|indoor"; exit 2 ;;
esac
ls -la "$OUT"
