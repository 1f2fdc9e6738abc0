"""Whether repeated planning compiles anew: one PTDM planner, no common capacity, the first N held-out Indoor problems
planned twice, counting jax's compile log lines (two a program: "Compiling ..." and "Finished XLA compilation").

  PYTHONPATH=. python results/check_every_s46/compiles.py 8
"""
import logging
import sys

import jax

from envgen import heldout
from ptdm_jax import planner as planner_lib


class CompileCounter(logging.Handler):
  def __init__(self):
    super().__init__()
    self.count = 0

  def emit(self, record):
    self.count += "compil" in record.getMessage().lower()


def main(num: int) -> None:
  jax.config.update("jax_log_compiles", True)
  counter = CompileCounter()
  for name in ("jax._src.interpreters.pxla", "jax._src.dispatch"):
    logging.getLogger(name).addHandler(counter)
  problems = heldout.heldout_problems("indoor", num)
  planner = planner_lib.Planner("ptdm", family="indoor", attempts=2)
  for rep in range(2):
    for i, problem in enumerate(problems):
      before = counter.count
      out = planner.plan([problem.scene], [problem.start], [problem.goal])[0]
      print(rep, i, "compile events", counter.count - before, "success", out.success, flush=True)


if __name__ == "__main__":
  main(int(sys.argv[1]))
