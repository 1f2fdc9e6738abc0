#!/usr/bin/env bash
# Session 48's GPU calls (repository root on the GPU machine, carry [".whl"]; results/gpu_h100_s48/ and
# results/lbfgs_compact_s48/ have what each gave). The first three ran back to back on one warm H100 at 8c6681a:
#   parts     a learned query split into its parts and traced (results/learned_parts_s47/), then the classical
#             planner and PTDM on the first 1,000 held-out Cuboids problems (250 s box: the classical row only)
#   rows      PTDM and ATDM on the same Cuboids problems, then the classical planner and PTDM on the first 1,000
#             held-out Indoor problems (280 s box: the classical row only). The third call ran that PTDM row alone:
#             `bench 250 indoor ptdm 1000 indoor1000b`
# The fourth ran on an H200, with results/lbfgs_compact_s48/compact.patch applied (reverted since):
#   ab        the compact L-BFGS direction against the two-loop recursion, carrying [".whl", ".baseline"]:
#             .baseline/ is commit 8c6681a's package (`git archive 8c6681a ptdm_jax | tar -x -C .baseline`, a link
#             .baseline/assets -> ../assets, git-ignored). The direction alone in a loop
#             (results/lbfgs_compact_s48/micro.py --baseline .baseline/ptdm_jax/trajopt.py), a PTDM query's parts
#             on 10 Mixed problems with each form (the two-loop run was cut while compiling), then PTDM with the
#             compact form on the first 300 held-out Mixed problems
# The benchmark rewrites its JSON after every row, so a time box that cuts a run keeps the rows it finished.
source experiments/gpu_env.sh
case ${1:-} in
  parts)
    echo "### $(date -u +%T) parts"
    timeout 200 python3 results/learned_parts_s47/parts.py --family mixed --num 20 --methods ptdm,ptdm-fast \
      --out "$OUT" 2>&1 | quiet 30
    echo "### $(date -u +%T) trace"
    timeout 120 python3 results/learned_parts_s47/trace_query.py --methods ptdm,ptdm-fast --out "$OUT" 2>&1 | quiet 40
    bench 250 cuboids classical,ptdm 1000 cuboids1000 ;;
  rows)
    bench 300 cuboids ptdm,atdm 1000 cuboids1000b
    bench 280 indoor classical,ptdm 1000 indoor1000 ;;
  ab)
    echo "### $(date -u +%T) micro"
    timeout 45 python3 results/lbfgs_compact_s48/micro.py --baseline .baseline/ptdm_jax/trajopt.py --out "$OUT" 2>&1 \
      | quiet 2
    for form in base new; do
      echo "### $(date -u +%T) parts, $form"
      path=$PYTHONPATH; [ $form = base ] && path=$PWD/.baseline:$PYTHONPATH
      PYTHONPATH=$path python3 -c "import ptdm_jax.trajopt as t; print(t.__file__)"
      PYTHONPATH=$path timeout 75 python3 results/learned_parts_s47/parts.py --family mixed --num 10 --methods ptdm \
        --out "$OUT/$form" 2>&1 | quiet 2
    done
    bench 120 mixed ptdm 300 mixed300 ;;
  *) echo "usage: gpu.sh parts|rows|ab"; exit 2 ;;
esac
ls -la "$OUT"
