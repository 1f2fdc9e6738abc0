#!/usr/bin/env bash
# Session 45's GPU calls (repository root on the GPU machine, carry [".whl"]), issued back to back:
#   fast    ptdm-hybrid against ptdm-fast (the hybrid without polishing) on 100 held-out Mixed problems at batch 1,
#           same call; then ptdm-fast on 100 Cuboids and 100 Indoor problems (~9 min with the start)
#   trace   one PTDM query's optimiser traced (results/optimizer_trace_s28/trace_optimize.py: kernels per
#           iteration, where the ~0.18 ms an iteration goes on an H100), into $OUT/trace (~3 min)
# Session 45 ran both as one call with time boxes of 130 / 70 / 70 / 70 s on a fresh machine and every step was cut
# (nothing came back): with no compilation cache a 2-method benchmark of 100 problems takes over 130 s there (1.7 min
# on a machine whose cache another script had warmed). The boxes below allow for the cold compiles and sum to < 600 s.
source experiments/gpu_env.sh
bench() {  # bench SECONDS FAMILY METHODS
  echo "### $(date -u +%T) $2: $3, 100 problems"
  timeout "$1" python3 -m experiments.benchmark --families "$2" --methods "$3" --num 100 --attempts 2 \
    --sample-counts= --sweep-problems 0 --out "$OUT/${2}_fast" 2>&1 | quiet 6
}
case ${1:-} in
  fast)
    bench 260 mixed ptdm-hybrid,ptdm-fast
    bench 140 cuboids ptdm-fast
    bench 140 indoor ptdm-fast ;;
  trace)
    echo "### $(date -u +%T) trace"
    timeout 240 python3 results/optimizer_trace_s28/trace_optimize.py --out /tmp/trace 2>&1 | quiet 8
    mkdir -p "$OUT/trace" && cp /tmp/trace/summary.json "$OUT/trace/" ;;
  *) echo "usage: gpu.sh fast|trace"; exit 2 ;;
esac
ls -la "$OUT"
