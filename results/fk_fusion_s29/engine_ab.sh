# Session 29 A/B on one GPU machine: the expert engine (Cuboids, 1 worker, batch 320, 60 s) with the FK frame
# barriers off (old) and on (new). Run from the repository root.
python3 -m pip install -q --no-index --no-deps --no-compile --target /tmp/site .whl/*.whl 2>&1 | tail -1
export PYTHONUNBUFFERED=1 JAX_COMPILATION_CACHE_DIR=/tmp/jax_cache PTDM_JAX_COMMIT=cd8e28b
mkdir -p /tmp/jax_cache && cp -rn .jax_cache/. /tmp/jax_cache/
rm -rf /tmp/old && cp -r . /tmp/old && sed -i 's/^_MATERIALISE_FRAME_EVERY = 3$/_MATERIALISE_FRAME_EVERY = 100/' /tmp/old/ptdm_jax/robot.py && grep -n "^_MATERIALISE" /tmp/old/ptdm_jax/robot.py
for v in old new; do d=$PWD; [ $v = old ] && d=/tmp/old
  (cd $d && PYTHONPATH=/tmp/site:$d timeout 110 python3 -m envgen.generate --config=cuboids --num 1000000 --out /tmp/d_$v --batch 320 --max-seconds 60 --summary $OUT/engine_fk_$v.json 2>&1 | tr '\r' '\n' | grep -v -i warp | tail -2); done
