#!/usr/bin/env bash
# Session 42's GPU calls (repository root on the GPU machine, carry [".whl"]), after results/gpu_s41/gpu.sh bench
# measured Mixed with full-float32 products (results/gpu_h200_s42/mixed_*):
#   ab       the classical planner on 60 Mixed problems with its geometric products at DEFAULT (TF32), HIGHEST, as
#            broadcast sums (results/gpu_s42/precision.py), and HIGHEST with CUDA-graph command buffers for while
#            loops and conditionals; then 100 Cuboids problems, all three methods
#            (session 41's script's timeouts were too short for Cuboids)
#   stages   a classical query's parts (results/classical_stages_s42/stages.py), the routes before and after
#            session 42's change (routes_ab.py), and the classical benchmark on the 60 Mixed problems of `ab` (~5 min)
#   cuboids  100 Cuboids problems, the classical planner and ptdm-hybrid in one process (for P.R.; ~250 s)
#   indoor   100 Indoor problems, classical, PTDM and ptdm-hybrid in one process, then batch throughput
set -u -o pipefail
python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .whl/*.whl 2>&1 | tail -1
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=/tmp/jax_cache
export PTDM_JAX_COMMIT=${PTDM_JAX_COMMIT:-unknown}
nvidia-smi --query-gpu=name --format=csv,noheader | tee "$OUT/device.txt"
quiet() { tr '\r' '\n' | grep -v -i warp | grep -v 'plan/s\|s/plan\|^\s*$' | tail -8; }
args() { echo --families "$1" --methods "$3" --num "$2" --attempts 2 --sample-counts= --sweep-problems 0; }
run() {  # run TIMEOUT FAMILY NUM METHODS OUTDIR
  echo "### $(date -u +%T) $2: $4, $3 problems"
  timeout "$1" python3 -m experiments.benchmark $(args "$2" "$3" "$4") --out "$OUT/$5" 2>&1 | quiet
}
case ${1:-} in
  ab)
    graphs=--xla_gpu_enable_command_buffer=FUSION,CUBLAS,CUBLASLT,CUSTOM_CALL,CUDNN,CONDITIONAL,WHILE
    for variant in default highest broadcast highest_graphs; do
      flags=""; [ $variant = highest_graphs ] && flags=$graphs
      echo "### $(date -u +%T) products $variant: mixed classical, 60 problems"
      XLA_FLAGS=$flags timeout 100 python3 results/gpu_s42/precision.py ${variant%_graphs} -- \
        $(args mixed 60 classical) --out "$OUT/products_$variant" 2>&1 | quiet
    done
    run 200 cuboids 100 classical,ptdm,ptdm-hybrid cuboids ;;
  stages)
    echo "### $(date -u +%T) a classical query's parts, 20 Mixed problems"
    timeout 200 python3 results/classical_stages_s42/stages.py --family mixed --num 20 --out "$OUT" 2>&1 | quiet
    echo "### $(date -u +%T) the routes before and after session 42's change"
    timeout 150 python3 results/classical_stages_s42/routes_ab.py results/classical_stages_s42/before/classical.py \
      results/classical_stages_s42/before/geodesic.py --num 20 --out "$OUT" 2>&1 | quiet
    run 150 mixed 60 classical mixed60_classical ;;
  cuboids)
    run 300 cuboids 100 classical,ptdm-hybrid cuboids_route ;;
  indoor)
    run 400 indoor 100 classical,ptdm,ptdm-hybrid indoor
    echo "### $(date -u +%T) batch throughput"
    timeout 280 bash results/gpu_s34/gpu.sh batch 2>&1 | grep -v -i warp | tail -8 ;;
  *) echo "usage: gpu.sh ab|stages|cuboids|indoor"; exit 2 ;;
esac
ls -la "$OUT"
