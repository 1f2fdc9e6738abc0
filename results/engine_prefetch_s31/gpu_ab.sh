# For the next GPU calls (run from the repository root, carry [".whl"]; results/gpu_requests.md, planned calls 1, 3):
#   bash results/engine_prefetch_s31/gpu_ab.sh engine  the engine's prefetch and audit step: Cuboids, one process,
#                                                      batch 640, cap 140, 90 s each on the same machine (~420 s)
#   bash results/engine_prefetch_s31/gpu_ab.sh loops   the optimiser's trace and the 256-problem PTDM benchmark with
#                                                      and without CUDA-graph command buffers for while loops and
#                                                      conditionals (~450 s)
python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .whl/*.whl 2>&1 | tail -1
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=/tmp/jax_cache PTDM_JAX_COMMIT=${PTDM_JAX_COMMIT:-unknown}
nvidia-smi --query-gpu=name --format=csv,noheader | tee $OUT/device.txt
engine() {  # engine NAME ARGS...: 90 s of Cuboids data into its own folder, summary to $OUT/engine_NAME.json
  local name=$1; shift
  timeout 200 python3 -m envgen.generate --config=cuboids --num 10000000 --out /tmp/d_$name --batch 640 \
    --max-seconds 90 --max-iterations 140 --seed 40 --summary $OUT/engine_$name.json "$@" 2>&1 | tr '\r' '\n' \
    | grep -v -i warp | tail -2
}
if [ "$1" = engine ]; then
  engine off --prefetch off
  engine on --prefetch on
  engine on_audit32 --prefetch on --audit-every 32
fi
[ "$1" = loops ] || { ls -la $OUT; exit 0; }
graphs=--xla_gpu_enable_command_buffer=FUSION,CUBLAS,CUBLASLT,CUSTOM_CALL,CUDNN,CONDITIONAL,WHILE
for variant in default graphs; do
  flags=""; [ $variant = graphs ] && flags=$graphs
  XLA_FLAGS=$flags timeout 150 python3 results/optimizer_trace_s28/trace_optimize.py --out /tmp/trace_$variant 2>&1 \
    | grep -v -i warp | tail -3
  mkdir -p $OUT/trace_$variant && cp /tmp/trace_$variant/summary.json $OUT/trace_$variant/
  XLA_FLAGS=$flags timeout 200 python3 -m experiments.benchmark --families cuboids --methods ptdm --num 256 \
    --batch 256 --attempts 2 --sample-counts "" --sweep-problems 0 --out $OUT/bench_$variant 2>&1 | tr '\r' '\n' \
    | grep -v -i warp | tail -4
done
ls -la $OUT
