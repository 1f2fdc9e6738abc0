#!/usr/bin/env bash
# Session 49's GPU calls (repository root on the GPU machine, carry [".whl"]), back to back on one warm machine:
#   a     PTDM on the first 1,000 held-out Cuboids problems with 6 rounds (98 % needs 2 of session 48's 22
#         failures more), then `ptdm-hybrid` on them, then `ptdm-fast` on the first 1,000 Indoor problems
#   b     the classical planner and PTDM on the first 1,000 Mixed problems on an H100, then ATDM on Indoor
#   c     an XLA dump of one PTDM query (the optimiser's loop after optimisation, gzipped), then DDPM on Cuboids and
#         `ptdm-hybrid` on Indoor
# The benchmark rewrites its JSON after every row, so a time box that cuts a run keeps the rows it finished.
source experiments/gpu_env.sh
bench() {  # bench SECONDS FAMILY METHODS NUM OUT [flags]
  echo "### $(date -u +%T) $2: $3, $4 problems"
  timeout "$1" python3 -m experiments.benchmark --families "$2" --methods "$3" --num "$4" --attempts 2 \
    --sweep-problems 0 --sample-counts= --out "$OUT/$5" "${@:6}" 2>&1 | quiet 12
}
case ${1:-} in
  a)
    bench 200 cuboids ptdm 1000 cuboids_att6 --attempts 6
    bench 185 cuboids ptdm-hybrid 1000 cuboids_hybrid
    bench 185 indoor ptdm-fast 1000 indoor_fast ;;
  b)
    bench 380 mixed classical,ptdm 1000 mixed1000
    bench 190 indoor atdm 1000 indoor_atdm ;;
  c)
    echo "### $(date -u +%T) XLA dump"
    XLA_FLAGS="--xla_dump_to=/tmp/hlo --xla_dump_hlo_as_text" timeout 90 python3 \
      results/learned_parts_s47/trace_query.py --methods ptdm --repeats 1 --out "$OUT/trace" 2>&1 | quiet 5
    ls /tmp/hlo | wc -l; du -sh /tmp/hlo
    (cd /tmp/hlo && ls -S *after_optimizations.txt | head -40 | tar czf "$OUT/hlo_after.tgz" -T -)
    find "$OUT/trace" -name "*.trace.json.gz" -exec cp {} "$OUT/" \;  # the trace files sit too deep to come back
    bench 190 cuboids ddpm 1000 cuboids_ddpm
    bench 190 indoor ptdm-hybrid 1000 indoor_hybrid ;;
  *) echo "usage: gpu.sh a|b|c"; exit 2 ;;
esac
ls -la "$OUT"
