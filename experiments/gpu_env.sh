# Sourced by the sessions' GPU scripts (results/gpu_sNN/gpu.sh), run from the repository root on the GPU machine
# with the wheels in .whl/ (`python -m experiments.gpu_wheels`): installs them, sets the environment (a compilation
# cache shared by the calls on one warm machine; PTDM_JAX_COMMIT, since the machine's copy has no .git), records
# the device in $OUT/device.txt, and defines `quiet [N]`: the last N lines of a log without progress bars or
# MuJoCo's warp notice, and `bench SECONDS FAMILY METHODS NUM OUT [flags]`: one time-boxed benchmark row (2 rounds,
# no sweep unless the flags say otherwise) into $OUT/OUT.
set -u -o pipefail
# Without the wheels nothing below would import (mujoco, ml_collections): stop at once rather than fail row by row.
compgen -G ".whl/*.whl" > /dev/null ||
  { echo "no wheels in .whl/: run python -m experiments.gpu_wheels here, then carry .whl" >&2; exit 1; }
python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .whl/*.whl 2>&1 | tail -1
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=/tmp/jax_cache
export PTDM_JAX_COMMIT=${PTDM_JAX_COMMIT:-unknown}
nvidia-smi --query-gpu=name --format=csv,noheader | tee "$OUT/device.txt"
quiet() { tr '\r' '\n' | grep -v -i warp | grep -v 'plan/s\|s/plan\|^\s*$' | tail -${1:-10}; }
bench() {  # bench SECONDS FAMILY METHODS NUM OUT [flags]
  echo "### $(date -u +%T) $2: $3, $4 problems"
  timeout "$1" python3 -m experiments.benchmark --families "$2" --methods "$3" --num "$4" --attempts 2 \
    --sweep-problems 0 --sample-counts= --out "$OUT/$5" "${@:6}" 2>&1 | quiet 12
}
