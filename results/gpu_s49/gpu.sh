#!/usr/bin/env bash
# Session 49's GPU calls (repository root on the GPU machine, carry [".whl"]), back to back on one warm machine:
#   a     PTDM with 6 rounds on the first 1,000 held-out Cuboids problems (98 % needs 2 of session 48's 22
#         failures more) and Mixed problems, then an XLA dump of one PTDM query (the optimiser's loop after
#         optimisation, gzipped; the trace files copied up, since they sit too deep to come back)
#   b     the classical planner and ATDM on the first 1,000 Mixed problems, then PTDM with 6 rounds on Indoor's
#   c     DDPM on Cuboids' and ATDM on Indoor's
#   kernels  (run in session 50) the L-BFGS direction's forms alone (results/lbfgs_gram_s49/micro.py), then a
#         learned query's parts as committed, with results/gpu_h200_s49/grad_barrier.patch (the gradient's leaves
#         materialised before flattening), and with results/lbfgs_gram_s49/gram.patch on top (the direction from one
#         Gram matrix); it patches the machine's copy of the package. Both patches, forced on this CPU, pass the
#         optimiser's tests (straight drive, screening, gradients, the BFGS direction)
# The benchmark rewrites its JSON after every row, so a time box that cuts a run keeps the rows it finished.
source experiments/gpu_env.sh
case ${1:-} in
  a)
    bench 200 cuboids ptdm 1000 cuboids_att6 --attempts 6
    bench 230 mixed ptdm 1000 mixed_att6 --attempts 6
    echo "### $(date -u +%T) XLA dump"
    XLA_FLAGS="--xla_dump_to=/tmp/hlo --xla_dump_hlo_as_text" timeout 100 python3 \
      results/learned_parts_s47/trace_query.py --methods ptdm --repeats 1 --out "$OUT/trace" 2>&1 | quiet 5
    ls /tmp/hlo | wc -l; du -sh /tmp/hlo
    (cd /tmp/hlo && ls -S *after_optimizations.txt | head -40 | tar czf "$OUT/hlo_after.tgz" -T -)
    find "$OUT/trace" -name "*.trace.json.gz" -exec cp {} "$OUT/" \; ;;
  b)
    bench 190 mixed classical 1000 mixed_classical
    bench 200 mixed atdm 1000 mixed_atdm
    bench 190 indoor ptdm 1000 indoor_att6 --attempts 6 ;;
  c)
    bench 190 cuboids ddpm 1000 cuboids_ddpm
    bench 190 indoor atdm 1000 indoor_atdm ;;
  kernels)  # run in session 50 (`results/gpu_h200_s50/`); its patches no longer apply: it stops after the base parts
    command -v patch || command -v git || { echo "neither patch nor git: the patches cannot be applied"; exit 1; }
    echo "### $(date -u +%T) the direction alone"
    timeout 60 python3 results/lbfgs_gram_s49/micro.py --kernels --out "$OUT" 2>&1 | quiet 2
    # PTDM alone on 10 problems: each run compiles afresh (the code differs), and parts.py writes only at its end.
    parts() { timeout 165 python3 results/learned_parts_s47/parts.py --family mixed --num 10 --methods ptdm \
      --out "$OUT/$1" 2>&1 | quiet 20; }
    apply() { patch -p1 < "$1" || git apply "$1" || exit 1; }
    echo "### $(date -u +%T) parts, as committed"; parts base
    apply results/gpu_h200_s49/grad_barrier.patch
    echo "### $(date -u +%T) parts, with the barrier"; parts barrier
    apply results/lbfgs_gram_s49/gram.patch
    echo "### $(date -u +%T) parts, with the barrier and the Gram direction"; parts barrier_gram ;;
  *) echo "usage: gpu.sh a|b|c|kernels"; exit 2 ;;
esac
ls -la "$OUT"
