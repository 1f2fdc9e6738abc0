#!/usr/bin/env bash
# Session 40's GPU call after `results/gpu_s38/gpu.sh bench` (run from the repository root, carry [".whl"]):
#   chunks  the MJX referee's states/s against its chunk size on the GPU (results/referee_chunks_s40/chunks.py:
#           1,024-32,768 states a call, 65,536 states, 3 rounds; ~150 s with the compiles, not yet run): the data
#           engine's chunks spend most of their time in the referee (README), which calls it 4,096 states at a time
set -u -o pipefail
python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .whl/*.whl 2>&1 | tail -1
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=/tmp/jax_cache
nvidia-smi --query-gpu=name --format=csv,noheader | tee "$OUT/device.txt"
case ${1:-} in
  chunks)
    echo "### $(date -u +%T) referee chunk sizes"
    timeout 240 python3 results/referee_chunks_s40/chunks.py 2>&1 | grep -v -i warp | tail -25
    cp results/referee_chunks_s40/chunks_gpu.json "$OUT/" ;;
  *) echo "usage: gpu.sh chunks"; exit 2 ;;
esac
ls -la "$OUT"
