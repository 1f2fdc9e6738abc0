#!/usr/bin/env bash
# Session 32's GPU calls (run from the repository root on the GPU machine, carry [".whl"]), each issued as soon as
# the last returns on the same warm machine (its /tmp survives between calls):
#   data   Mixed expert data at batch 640, cap 140, seed SEED (default 32), into /tmp/data_mixed: --prefetch off,
#          on (90 s each, resuming one folder), on --audit-every 32 (90 s, a folder of its own: a folder keeps its
#          triage settings), then on until DEADLINE s after the start: the same-machine A/B of the engine's
#          prefetch and audit step. (Session 32 ran the audit run into the shared folder, which refused it.)
#   bench  PTDM on 256 held-out Mixed problems: the Mixed model of this session against the Cuboids model it was
#          fine-tuned from, same call (BENCH_NUM problems)
# Training runs through experiments/gpu_session.sh (see results/gpu_h100_s32/README.md for the exact commands).
set -u -o pipefail
python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .whl/*.whl 2>&1 | tail -1
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=/tmp/jax_cache
export PTDM_JAX_COMMIT=${PTDM_JAX_COMMIT:-unknown}
python3 -c "import jax, mujoco, mujoco.mjx, trimesh, ml_collections; print(jax.__version__, mujoco.__version__, jax.devices())" \
  2>&1 | grep -v -i warp
nvidia-smi --query-gpu=name --format=csv,noheader | tee "$OUT/device.txt"
quiet() { tr '\r' '\n' | grep -v -i warp | grep -v '^\s*$'; }
engine() {  # engine NAME SECONDS FOLDER ARGS...: Mixed data into FOLDER, summary to $OUT/engine_mixed_NAME.json
  local name=$1 secs=$2 folder=$3; shift 3
  echo "### $(date -u +%T) engine $name ($secs s): $*"
  timeout $(( secs + 150 )) python3 -m envgen.generate --config=mixed --num 10000000 --out "$folder" \
    --batch 640 --max-seconds "$secs" --max-iterations 140 --seed "${SEED:-32}" \
    --summary "$OUT/engine_mixed_$name.json" "$@" \
    2>&1 | quiet | tail -3
}
case ${1:-} in
  data)
    engine off 90 /tmp/data_mixed --prefetch off
    engine on 90 /tmp/data_mixed --prefetch on
    # its own folder: a folder keeps the audit step it was started with (session 32's run here was refused)
    engine on_audit32 90 /tmp/data_mixed_audit32 --prefetch on --audit-every 32
    left=$(( ${DEADLINE:-555} - SECONDS - 45 ))
    [ "$left" -gt 20 ] && engine on_rest "$left" /tmp/data_mixed --prefetch on
    python3 -m envgen.generate --config=mixed --num 1 --out /tmp/data_mixed --index-only 2>&1 | grep -v -i warp \
      | tee "$OUT/index_mixed.json" | grep '"samples"' ;;
  bench)
    # The benchmark finds a family's model as <checkpoints>/<family>: one folder per model under test.
    mkdir -p /tmp/ck_mixed /tmp/ck_cuboids
    cp -r /tmp/models/mixed-recon /tmp/ck_mixed/mixed && cp -r assets/checkpoints/cuboids /tmp/ck_cuboids/mixed
    for m in mixed cuboids; do
      echo "### $(date -u +%T) benchmark, the $m model on Mixed"
      timeout 250 python3 -m experiments.benchmark --families mixed --methods ptdm --num "${BENCH_NUM:-256}" \
        --batch 256 --attempts 2 --sample-counts "" --sweep-problems 0 --checkpoints /tmp/ck_$m \
        --out "$OUT/bench_${m}_model" 2>&1 | quiet | tail -4
    done ;;
  *) echo "usage: gpu.sh data|bench"; exit 2 ;;
esac
ls -la "$OUT"
