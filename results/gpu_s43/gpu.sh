#!/usr/bin/env bash
# Session 43's GPU calls (repository root on the GPU machine, carry [".whl"]):
#   batch    PTDM at batch 128 on 128 held-out Mixed problems, the batch's later work run apart (staged, session 43)
#            against the whole batch running it (fused, as before), one process (results/batch_stages_s43/ab.py);
#            VARIANTS=staged,together for the later groups' candidates running on together
#   stages   session 42's plan item 1 (results/gpu_s42/gpu.sh stages)
set -u -o pipefail
python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .whl/*.whl 2>&1 | tail -1
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=/tmp/jax_cache
export PTDM_JAX_COMMIT=${PTDM_JAX_COMMIT:-unknown}
nvidia-smi --query-gpu=name --format=csv,noheader | tee "$OUT/device.txt"
case ${1:-} in
  batch)
    echo "### $(date -u +%T) PTDM, batch ${BATCH:-128}, Mixed: ${VARIANTS:=fused,staged}"
    timeout ${LIMIT:-500} python3 results/batch_stages_s43/ab.py --family mixed --batch ${BATCH:-128} --chunks 1 \
      --repeats 2 --variants "$VARIANTS" --out "$OUT" 2>&1 | tr '\r' '\n' | grep -v -i warp | tail -12 ;;
  stages)
    bash results/gpu_s42/gpu.sh stages ;;
  *) echo "usage: gpu.sh batch|stages"; exit 2 ;;
esac
ls -la "$OUT"
