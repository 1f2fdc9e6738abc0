#!/usr/bin/env bash
# Session 37's GPU calls (run from the repository root on the GPU machine, carry [".whl"]), issued one after the
# other on one warm machine (its /tmp survives between calls):
#   data   Mixed expert data (batch 640, cap 140, prefetch on, seed SEED, default 37) into /tmp/data_mixed until the
#          folder holds TARGET samples (default 206,000: training holds 2 % out, so >= 200,000 train on) or the
#          engine's time box, DEADLINE s (default 585) after the start less 60 s, has run out
#   train  the folder topped up to TARGET if short (same seed: the engine resumes at its next chunk), then the
#          shipped Mixed model fine-tuned on it (experiments/gpu_session.sh train, the `recon` losses, batch 128,
#          learning rate 1e-4: session 35's Indoor recipe) for what DEADLINE leaves after ~190 s of compiling,
#          evaluation and export (at most 330 s); only the new model's tarball comes back
#   lbfgs  the L-BFGS direction's FORMS (default two_loop,compact; results/compact_lbfgs_s37/gpu_ab.py): for each,
#          one query's optimiser timed and traced, then METHODS (default ptdm,classical; may be empty) at batch 1 on
#          NUM (default 50) held-out FAMILY (default mixed) problems, one form after the other in one process
set -u -o pipefail
python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .whl/*.whl 2>&1 | tail -1
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=/tmp/jax_cache
export PTDM_JAX_COMMIT=${PTDM_JAX_COMMIT:-unknown}
nvidia-smi --query-gpu=name --format=csv,noheader | tee "$OUT/device.txt"
target=${TARGET:-206000}; deadline=${DEADLINE:-585}
top_up() {  # top_up NAME: the engine until /tmp/data_mixed holds $target samples or the box ends
  local box=$(( deadline - SECONDS - 60 ))
  echo "### $(date -u +%T) engine $1: to $target samples, box $box s"
  timeout $(( box + 120 )) python3 -m envgen.generate --config=mixed --num "$target" --out /tmp/data_mixed \
    --batch 640 --max-iterations 140 --prefetch on --seed "${SEED:-37}" --max-seconds "$box" \
    --summary "$OUT/engine_mixed_$1.json" 2>&1 | tr '\r' '\n' | grep -v -i warp | grep -v '^\s*$' | tail -3
  python3 -m envgen.generate --config=mixed --num 1 --out /tmp/data_mixed --index-only 2>&1 | grep -v -i warp \
    > /dev/null
  cp /tmp/data_mixed/index.json "$OUT/index_mixed_$1.json"; grep '"samples"' "$OUT/index_mixed_$1.json" | tail -1
}
case ${1:-} in
  data) top_up data ;;
  train)
    deadline=150 top_up more  # a short box: at ~400 valid/s a few thousand samples take seconds
    secs=$(( ${DEADLINE:-585} - SECONDS - 190 )); [ "$secs" -gt 330 ] && secs=330
    echo "### $(date -u +%T) training box $secs s"
    OUT=$OUT FAMILIES=mixed TRAIN_CONFIGS="mixed:recon" TRAIN_SECONDS=$secs TRAIN_ARGS="--config.train.batch_size=128
      --config.train.init_from=assets/checkpoints/mixed" bash experiments/gpu_session.sh train 2>&1 | tail -25
    cp /tmp/run_mixed-recon/eval.json /tmp/run_mixed-recon/metrics.jsonl /tmp/run_mixed-recon/loss.png "$OUT/"
    rm -f "$OUT"/model_{cuboids,cuboids-ddpm,indoor,mixed}.tgz "$OUT/jax_cache.tgz" ;;
  lbfgs)
    timeout 560 python3 results/compact_lbfgs_s37/gpu_ab.py --family "${FAMILY:-mixed}" --num "${NUM:-50}" \
      --forms "${FORMS:-two_loop,compact}" --methods "${METHODS-ptdm,classical}" --out "$OUT" 2>&1 | grep -v -i warp | tail -12 ;;
  *) echo "usage: gpu.sh data|train|lbfgs"; exit 2 ;;
esac
ls -la "$OUT"
