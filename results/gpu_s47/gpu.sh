#!/usr/bin/env bash
# Session 47's GPU calls (repository root on the GPU machine, carry [".whl"]), issued back to back on one warm
# machine at commit 2e27a6c (results/gpu_h200_s47/README.md has what each gave; the preamble, inline then, has been
# in experiments/gpu_env.sh since 52be495):
#   mixed     the benchmark on the first 1,000 held-out Mixed problems at batch 1: the classical planner, PTDM,
#             ptdm-hybrid, ptdm-fast and ATDM in one run, D.S. at 2-6 samples over all 1,000, no T.P.-by-samples
#             sweep (500 s box: only the classical row finished); then the referee A/B
#             (results/referee_batch_s47/ab.py) on 100 of them (80 s box: it got none)
#   learned   PTDM, ptdm-fast and ptdm-hybrid on the same 1,000, no D.S. (570 s box: 8.1 min)
#   last      ATDM on the same 1,000 (250 s box: 3.8 min), then ptdm-fast and PTDM on 1,000 Cuboids problems
#             (270 s box: the ptdm-fast row only)
# The benchmark rewrites its JSON after every row, so a time box that cuts a run keeps the rows it finished.
source experiments/gpu_env.sh
bench() {  # bench SECONDS FAMILY METHODS OUT [flags]
  echo "### $(date -u +%T) $2: $3, 1000 problems"
  timeout "$1" python3 -m experiments.benchmark --families "$2" --methods "$3" --num 1000 --attempts 2 \
    --sweep-problems 0 --out "$OUT/$4" "${@:5}" 2>&1 | quiet 12
}
case ${1:-} in
  mixed)
    bench 500 mixed classical,ptdm,ptdm-hybrid,ptdm-fast,atdm mixed1000
    echo "### $(date -u +%T) referee A/B"
    timeout 80 python3 results/referee_batch_s47/ab.py --family mixed --num 100 --method ptdm-fast --out "$OUT" \
      2>&1 | quiet 4 ;;
  learned) bench 570 mixed ptdm,ptdm-fast,ptdm-hybrid mixed1000b --sample-counts= ;;
  last)
    bench 250 mixed atdm mixed1000c --sample-counts=
    bench 270 cuboids ptdm-fast,ptdm cuboids1000 --sample-counts= ;;
  *) echo "usage: gpu.sh mixed|learned|last"; exit 2 ;;
esac
ls -la "$OUT"
