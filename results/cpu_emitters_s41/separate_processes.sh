cd /work/main
for v in base "--xla_cpu_use_fusion_emitters=false" "--xla_cpu_multi_thread_eigen=false" base "--xla_cpu_enable_fast_math=true" "--xla_cpu_use_fusion_emitters=false"; do
  f=$v; [ "$v" = base ] && f=""
  echo "### $v"
  XLA_FLAGS="$f" PYTHONPATH=. python results/tp_profile_s41/profile_tp.py --family mixed --num 6 --repeats 3 2>&1 >/dev/null | grep -v Warn | tail -1
done
