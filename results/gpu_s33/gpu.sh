#!/usr/bin/env bash
# Session 33's GPU calls (run from the repository root on the GPU machine, carry [".whl"]), each issued as soon as
# the last returns on the same warm machine (its /tmp survives between calls):
#   data   the same-call A/B of the engine's threaded prefetch on Cuboids (batch 640, cap 140, seed 40, 90 s each
#          with --prefetch off and on, folders of their own; AB=0 skips it), then FAMILY's expert data (default
#          indoor, at batch 320; mixed at 640; cap 140, seed SEED, default 33, prefetch on) into /tmp/data_FAMILY
#          until DEADLINE s after the start. (Session 33 ran this step as at acb8eff, with DEADLINE=540: the same
#          runs; its index call then, without --seed, recorded seed 0 in index_indoor.json.)
#   bench  PTDM on BENCH_NUM held-out Indoor problems: the Indoor model of this session against the Mixed model it
#          was fine-tuned from, same call
#   batch  where a batch of PTDM queries spends its time: results/batch_rounds_s33/batch_profile.py on BATCH
#          (default 128) held-out Mixed problems, the classical planner and PTDM's optimiser variants, same call
# Training runs through experiments/gpu_session.sh (results/gpu_s33/README.md has the exact commands).
set -u -o pipefail
python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .whl/*.whl 2>&1 | tail -1
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=/tmp/jax_cache
export PTDM_JAX_COMMIT=${PTDM_JAX_COMMIT:-unknown}
python3 -c "import jax, mujoco, mujoco.mjx, trimesh, ml_collections
print(jax.__version__, mujoco.__version__, jax.devices())" 2>&1 | grep -v -i warp
nvidia-smi --query-gpu=name --format=csv,noheader | tee "$OUT/device.txt"
quiet() { tr '\r' '\n' | grep -v -i warp | grep -v '^\s*$'; }
engine() {  # engine FAMILY NAME SECONDS FOLDER ARGS...: data into FOLDER, summary to $OUT/engine_FAMILY_NAME.json
  local family=$1 name=$2 secs=$3 folder=$4; shift 4
  echo "### $(date -u +%T) engine $family $name ($secs s): $*"
  timeout $(( secs + 150 )) python3 -m envgen.generate --config="$family" --num 10000000 --out "$folder" \
    --max-seconds "$secs" --max-iterations 140 --summary "$OUT/engine_${family}_$name.json" "$@" \
    2>&1 | quiet | tail -3
}
case ${1:-} in
  data)
    if [ "${AB:-1}" != 0 ]; then
      engine cuboids off 90 /tmp/d_off --batch 640 --seed 40 --prefetch off
      engine cuboids on 90 /tmp/d_on --batch 640 --seed 40 --prefetch on
    fi
    left=$(( ${DEADLINE:-555} - SECONDS - 45 ))
    family=${FAMILY:-indoor}; batch=640; [ "$family" = indoor ] && batch=320  # Indoor's grids are larger
    [ "$left" -gt 20 ] && engine "$family" data "$left" "/tmp/data_$family" --batch $batch --seed "${SEED:-33}" \
      --prefetch on
    cp "/tmp/data_$family/index.json" "$OUT/index_$family.json"  # the engine's own index of the folder
    grep '"samples"' "$OUT/index_$family.json" | tail -1 ;;
  bench)
    # The benchmark finds a family's model as <checkpoints>/<family>: one folder per model under test.
    rm -rf /tmp/ck_indoor /tmp/ck_mixed && mkdir -p /tmp/ck_indoor /tmp/ck_mixed  # no model of an earlier call
    cp -r /tmp/models/indoor-recon /tmp/ck_indoor/indoor && cp -r assets/checkpoints/mixed /tmp/ck_mixed/indoor
    for m in indoor mixed; do
      echo "### $(date -u +%T) benchmark, the $m model on Indoor"
      timeout 250 python3 -m experiments.benchmark --families indoor --methods ptdm --num "${BENCH_NUM:-128}" \
        --batch 128 --attempts 2 --sample-counts "" --sweep-problems 0 --checkpoints /tmp/ck_$m \
        --out "$OUT/bench_${m}_model" 2>&1 | quiet | tail -4
    done ;;
  batch)
    timeout 540 python3 results/batch_rounds_s33/batch_profile.py --family mixed --batch "${BATCH:-128}" \
      --planners "classical,ptdm:2,ptdm:2:survivor_groups=1,ptdm:2:survivors=0,ptdm:2:survivors=0+polish_iterations=0" \
      --out "$OUT/batch" 2>&1 | quiet | tail -8 ;;
  *) echo "usage: gpu.sh data|bench|batch"; exit 2 ;;
esac
ls -la "$OUT"
