# Session 30, first GPU call (run from the repository root): the expert engine's iteration cap A/B
# (Cuboids, 1 worker, batch 320, 60 s each, cap 300 then 140), then the PTDM benchmark with plans/s in batch
# (256 problems, batch 256), then the optimiser trace after session 29's FK fix.
python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .whl/*.whl 2>&1 | tail -1
export PYTHONPATH=/tmp/site:$PWD PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=/tmp/jax_cache PTDM_JAX_COMMIT=${PTDM_JAX_COMMIT:-unknown}
mkdir -p /tmp/jax_cache && cp -rn .jax_cache/. /tmp/jax_cache/
nvidia-smi --query-gpu=name --format=csv,noheader | tee $OUT/device.txt
for cap in 300 140; do
  timeout 120 python3 -m envgen.generate --config=cuboids --num 1000000 --out /tmp/d_$cap --batch 320 --max-seconds 60 \
    --max-iterations $cap --summary $OUT/engine_cap$cap.json 2>&1 | tr '\r' '\n' | grep -v -i warp | tail -2
done
timeout 240 python3 -m experiments.benchmark --families cuboids --methods ptdm --num 256 --batch 256 --attempts 2 \
  --sample-counts "" --sweep-problems 0 --out $OUT/bench 2>&1 | tr '\r' '\n' | grep -v -i warp | tail -25
timeout 150 python3 results/optimizer_trace_s28/trace_optimize.py --out /tmp/trace 2>&1 | grep -v -i warp | tail -5
mkdir -p $OUT/trace && cp /tmp/trace/summary.json /tmp/trace/optimize_hlo.txt.gz /tmp/trace/trace/plugins/profile/*/perfetto_trace.json.gz $OUT/trace/
tar czf $OUT/jax_cache.tgz -C /tmp/jax_cache . ; [ "$(du -m $OUT/jax_cache.tgz | cut -f1)" -lt 15 ] || rm -f $OUT/jax_cache.tgz
ls -la $OUT
