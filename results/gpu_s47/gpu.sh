#!/usr/bin/env bash
# Session 47's GPU calls (repository root on the GPU machine, carry [".whl"]), issued back to back:
#   mixed   the benchmark on the first 1,000 held-out Mixed problems at batch 1, every method with a Mixed model
#           (classical, PTDM, ATDM; ptdm-hybrid and ptdm-fast, ours) in one run, D.S. at 2-6 samples over all
#           1,000, no T.P.-by-samples sweep; then the referee A/B (results/referee_batch_s47/ab.py) on 100 of them
#   rest    the same for Cuboids and Indoor with PTDM, ptdm-hybrid and ptdm-fast
# The benchmark rewrites its JSON after every row, so a time box that cuts a run keeps the rows it finished.
set -u -o pipefail
python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .whl/*.whl 2>&1 | tail -1
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=/tmp/jax_cache
export PTDM_JAX_COMMIT=${PTDM_JAX_COMMIT:-unknown}
nvidia-smi --query-gpu=name --format=csv,noheader | tee "$OUT/device.txt"
quiet() { tr '\r' '\n' | grep -v -i warp | grep -v 'plan/s\|s/plan\|^\s*$' | tail -${1:-10}; }
bench() {  # bench SECONDS FAMILIES METHODS
  echo "### $(date -u +%T) $2: $3, 1000 problems"
  timeout "$1" python3 -m experiments.benchmark --families "$2" --methods "$3" --num 1000 --attempts 2 \
    --sweep-problems 0 --out "$OUT/${2//,/_}1000" 2>&1 | quiet 30
}
case ${1:-} in
  mixed)
    bench 500 mixed classical,ptdm,ptdm-hybrid,ptdm-fast,atdm
    echo "### $(date -u +%T) referee A/B"
    timeout 80 python3 results/referee_batch_s47/ab.py --family mixed --num 100 --method ptdm-fast --out "$OUT" \
      2>&1 | quiet 4 ;;
  rest) bench 590 cuboids,indoor ptdm,ptdm-hybrid,ptdm-fast ;;
  *) echo "usage: gpu.sh mixed|rest"; exit 2 ;;
esac
ls -la "$OUT" "$OUT"/*/
