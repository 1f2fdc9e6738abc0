"""Why the first timed batch of 8 takes ~20 s when later ones take ~3 s: compile logging on, the same batch planned
again. Usage: PYTHONPATH=. python results/polish_batch_s24/probe_batch0.py"""
import json, time
import jax
from envgen import heldout
from ptdm_jax import planner as planner_lib
bench = json.load(open("/work/main/results/base_column_s22/benchmark_50/benchmark_cpu.json"))
problems = heldout.heldout_problems("cuboids", 8, bench["seed"])
planner = planner_lib.Planner("ptdm", num_samples=5, attempts=2)
plan = lambda ps: planner.plan([p.scene for p in ps], [p.start for p in ps], [p.goal for p in ps])
t = time.perf_counter(); outs = plan(problems); print("first", time.perf_counter() - t, [o.info for o in outs], flush=True)
jax.config.update("jax_log_compiles", True)
t = time.perf_counter(); outs = plan(problems); print("second", time.perf_counter() - t, [o.info for o in outs], flush=True)
t = time.perf_counter(); outs = plan(problems); print("third", time.perf_counter() - t, flush=True)
