#!/usr/bin/env bash
# Session 51's GPU calls (repository root on the GPU machine, carry [".whl"], PTDM_JAX_COMMIT set):
#   rows    PTDM (2 rounds) and the classical planner on the first 1,000 held-out Mixed problems, as committed
#   ptdm    the PTDM row alone (run in session 51: results/gpu_h100_s51/); classical: the classical row alone
#   steps   where a PTDM query's time goes (results/query_steps_s51/steps.py: the plan's device programs timed one
#           by one, the optimiser's cost split into an evaluation's and a check's, a traced plan by XLA program),
#           without and with (as committed) results/check_skip_s51/check_skip.patch (a check where no candidate
#           converged skips the acceptance test: the same plans, on every device)
#   steps2  the same with results/query_steps_s51/assess_vmap.patch (the acceptance test's exact clearances of all
#           candidates at once, not one loop trip each), then with confirm_block.patch on top (the confirmation's
#           states in one trip instead of blocks of 256); both act on GPUs only. It patches the machine's copy.
source experiments/gpu_env.sh
steps() { timeout "$1" python3 results/query_steps_s51/steps.py --family mixed --num 10 --repeats 3 \
  --out "$OUT/$2" "${@:3}" 2>&1 | quiet 12; }
apply() { patch -p1 < "$1" || git apply "$1" || exit 1; }
case ${1:-} in
  steps)
    patch -R -p1 < results/check_skip_s51/check_skip.patch || exit 1
    echo "### $(date -u +%T) without the skip"; steps 220 base
    apply results/check_skip_s51/check_skip.patch
    echo "### $(date -u +%T) as committed: checks skip the test where none converged"; steps 200 skip ;;
  steps2)  # the machine's copy is fresh each call: the GPU-only patches one by one on the committed code
    apply results/query_steps_s51/assess_vmap.patch
    echo "### $(date -u +%T) exact clearances of all candidates at once"; steps 200 assess_vmap
    apply results/query_steps_s51/confirm_block.patch
    echo "### $(date -u +%T) and the confirmation in one trip"; steps 150 both --parts steps ;;
  rows)  # the committed code (the variables scaled per channel) on the first 1,000 held-out Mixed problems
    bench 255 mixed ptdm 1000 mixed_ptdm
    bench 255 mixed classical 1000 mixed_classical ;;
  ptdm)  # the first of them alone, for a call with little device time left
    bench 270 mixed ptdm 1000 mixed_ptdm ;;
  classical)  # the second alone
    bench 270 mixed classical 1000 mixed_classical ;;
  *) echo "usage: gpu.sh rows|ptdm|classical|steps|steps2"; exit 2 ;;
esac
ls -la "$OUT"
