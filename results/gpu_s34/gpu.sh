#!/usr/bin/env bash
# Session 34's GPU calls (run from the repository root on the GPU machine, carry [".whl"]), each issued as soon as
# the last returns on the same warm machine (its /tmp survives between calls):
#   data   scenes + SDF grids at batch 1,024 (experiments.bench_foundation) and the planar grid's A/B
#          (base_grid_ab.py: session 34's column-split construction against the pointwise one), then the Cuboids
#          engine for 90 s (batch 640, cap 140, seed 40, prefetch on: the 500 valid/s target on one H100), then
#          FAMILY's expert data (default mixed, batch 640, or 320 for indoor; cap 140, seed SEED, default 34) into
#          /tmp/data_FAMILY until DEADLINE s after the start. H100=0 (on an H200) skips the foundation and Cuboids
#          runs, whose targets name an H100; FOUNDATION=0 skips the foundation and the A/B (measured in session 34).
#   more   FAMILY's expert data continued into /tmp/data_FAMILY (the engine resumes a folder) until DEADLINE
#   bench  PTDM on BENCH_NUM held-out FAMILY problems: the model trained in this session (/tmp/models/FAMILY-recon)
#          against the shipped one, then the classical planner, same call
#   batch  where a batch of PTDM queries spends its time: results/batch_rounds_s33/batch_profile.py on BATCH
#          (default 128) held-out Mixed problems, the classical planner and PTDM's optimiser variants, same call
# Training runs through experiments/gpu_session.sh (results/gpu_s34/README.md has the exact commands).
set -u -o pipefail
python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .whl/*.whl 2>&1 | tail -1
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=/tmp/jax_cache
export PTDM_JAX_COMMIT=${PTDM_JAX_COMMIT:-unknown}
python3 -c "import jax, mujoco, mujoco.mjx, trimesh, ml_collections
print(jax.__version__, mujoco.__version__, jax.devices())" 2>&1 | grep -v -i warp
nvidia-smi --query-gpu=name --format=csv,noheader | tee "$OUT/device.txt"
quiet() { tr '\r' '\n' | grep -v -i warp | grep -v '^\s*$'; }
family=${FAMILY:-mixed}; batch=640; [ "$family" = indoor ] && batch=320  # Indoor's grids are larger
engine() {  # engine FAMILY NAME SECONDS FOLDER ARGS...: data into FOLDER, summary to $OUT/engine_FAMILY_NAME.json
  local fam=$1 name=$2 secs=$3 folder=$4; shift 4
  echo "### $(date -u +%T) engine $fam $name ($secs s): $*"
  timeout $(( secs + 150 )) python3 -m envgen.generate --config="$fam" --num 10000000 --out "$folder" \
    --max-seconds "$secs" --max-iterations 140 --summary "$OUT/engine_${fam}_$name.json" "$@" \
    2>&1 | quiet | tail -3
}
family_data() {  # family_data NAME: FAMILY's data into /tmp/data_FAMILY until DEADLINE, then the folder's index
  local left=$(( ${DEADLINE:-555} - SECONDS - 45 ))
  [ "$left" -gt 20 ] && engine "$family" "$1" "$left" "/tmp/data_$family" --batch $batch --seed "${SEED:-34}" \
    --prefetch on
  cp "/tmp/data_$family/index.json" "$OUT/index_$family.json"  # the engine's own index of the folder
  grep '"samples"' "$OUT/index_$family.json" | tail -1
}
case ${1:-} in
  data)  # H100=0 (an H200) skips the foundation and Cuboids engine runs, whose targets name an H100
    if [ "${H100:-1}" != 0 ] && [ "${FOUNDATION:-1}" != 0 ]; then
      echo "### $(date -u +%T) foundation at batch 1024"
      timeout 240 python3 -m experiments.bench_foundation --scene-batch 1024 --referee-states 4096 --repeats 5 \
        2>&1 | quiet | tail -6
      cp results/foundation_*.json "$OUT/"
    fi
    if [ "${FOUNDATION:-1}" != 0 ]; then
      echo "### $(date -u +%T) planar grid A/B at batch 1024"
      timeout 150 python3 results/gpu_s34/base_grid_ab.py --batch 1024 --out "$OUT" 2>&1 | quiet | tail -3
    fi
    [ "${H100:-1}" != 0 ] && engine cuboids on 90 /tmp/d_on --batch 640 --seed 40 --prefetch on
    family_data data ;;
  more) family_data more ;;
  bench)
    # The benchmark finds a family's model as <checkpoints>/<family>: one folder per model under test.
    rm -rf /tmp/ck_new /tmp/ck_shipped && mkdir -p /tmp/ck_new /tmp/ck_shipped  # no model of an earlier call
    cp -r "/tmp/models/$family-recon" "/tmp/ck_new/$family" && cp -r "assets/checkpoints/$family" /tmp/ck_shipped/
    for m in new shipped; do
      echo "### $(date -u +%T) benchmark, the $m model on $family"
      timeout 250 python3 -m experiments.benchmark --families "$family" --methods ptdm --num "${BENCH_NUM:-128}" \
        --batch 128 --attempts 2 --sample-counts "" --sweep-problems 0 --checkpoints /tmp/ck_$m \
        --out "$OUT/bench_${m}_model" 2>&1 | quiet | tail -4
    done
    echo "### $(date -u +%T) benchmark, the classical planner on $family"
    timeout 150 python3 -m experiments.benchmark --families "$family" --methods classical --num "${BENCH_NUM:-128}" \
      --batch 128 --attempts 2 --sample-counts "" --sweep-problems 0 --out "$OUT/bench_classical" 2>&1 | quiet | tail -4 ;;
  batch)
    timeout 540 python3 results/batch_rounds_s33/batch_profile.py --family mixed --batch "${BATCH:-128}" \
      --planners "classical,ptdm:2,ptdm:2:survivor_groups=1,ptdm:2:survivors=0,ptdm:2:survivors=0+polish_iterations=0" \
      --out "$OUT/batch" 2>&1 | quiet | tail -8 ;;
  *) echo "usage: gpu.sh data|more|bench|batch"; exit 2 ;;
esac
ls -la "$OUT"
