"""Test-session settings: a persistent compilation cache, so identical programs compiled by different
tests (or different jit wrappers of the same function) are compiled once per CI run, and the grouping of
tests over pytest-xdist's workers."""

import os
import tempfile

# Tests compile far more than they compute: LLVM's level-0 backend compiles CPU programs ~30 % faster (the
# 4-device check: 155 s instead of 206 s), and the results agree within the tests' tolerances. Set before
# JAX starts its backend; subprocesses (the 4-device check, the notebook) inherit it.
os.environ["XLA_FLAGS"] = f"{os.environ.get('XLA_FLAGS', '')} --xla_backend_optimization_level=0".strip()

import jax  # noqa: E402
import pytest
from jax.extend import core as jax_core

from envgen import synthetic

jax.config.update("jax_compilation_cache_dir",
                  os.environ.get("PTDM_JAX_CACHE", os.path.join(tempfile.gettempdir(), "ptdm_jax_test_cache")))
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)


# Files whose tests share one xdist group, and so one worker:
# - the two that use the session's smoke models, so that the models are trained once;
# - the 4-device check (~220 s cold) and the notebook (~145 s) join the optimiser's large group. xdist hands out the
#   groups with the most tests first, so a file of one long test ran last while the other worker idled (session 27).
GROUPS = {"test_learned": "smoke_models", "test_planner_learned": "smoke_models",
          "test_scaleout": "test_trajopt", "test_notebook": "test_trajopt"}


def pytest_configure(config):
  # Registered here as well, so that runs without pytest-xdist know the mark.
  config.addinivalue_line("markers", "xdist_group(name): tests that pytest-xdist's loadgroup runs in one worker")


def pytest_collection_modifyitems(items):
  """Under pytest-xdist's `--dist loadgroup` (the README's test command), a file's tests run in one worker, so
  its module fixtures are built once (the files of a shared group run there together)."""
  for item in items:
    name = item.path.stem
    item.add_marker(pytest.mark.xdist_group(GROUPS.get(name, name)))


@pytest.fixture(scope="session")
def smoke_run(tmp_path_factory):
  """(config, workdir, summary) of a 60-step cuboids:smoke run on a synthetic dataset, shared by the tests."""
  from experiments import configs
  from ptdm_jax import train
  root = tmp_path_factory.mktemp("learned")
  synthetic.synthetic_dataset(str(root / "data"))
  config = configs.get("cuboids:smoke")
  config.data.dir = str(root / "data")
  config.train.num_steps = 60
  config.train.checkpoint_every = 30
  config.train.eval_batch_size = 8
  workdir = str(root / "run")
  first = train.train_and_evaluate(config, workdir, progress=False)
  return config, workdir, first


@pytest.fixture(scope="session")
def smoke_ddpm_dir(smoke_run, tmp_path_factory):
  """A model folder of a short cuboids:smoke:ddpm run on the same synthetic dataset."""
  from experiments import configs
  from ptdm_jax import train
  config = configs.get("cuboids:smoke:ddpm")
  config.data.dir = smoke_run[0].data.dir
  config.train.num_steps = 20
  config.train.checkpoint_every = 20
  workdir = str(tmp_path_factory.mktemp("ddpm") / "run")
  train.train_and_evaluate(config, workdir, progress=False)
  return workdir


def _product_precisions(jaxpr: jax_core.Jaxpr) -> list:
  """The `precision` of every dot_general in a jaxpr, its loops, branches, inner jits and derivative rules."""
  found = []
  for eqn in jaxpr.eqns:
    if eqn.primitive.name == "dot_general":
      found.append(eqn.params["precision"])
    for value in eqn.params.values():
      for sub in value if isinstance(value, (tuple, list)) else (value,):
        if isinstance(sub, (jax_core.ClosedJaxpr, jax_core.Jaxpr)):
          found += _product_precisions(getattr(sub, "jaxpr", sub))
  return found


@pytest.fixture(scope="session")
def product_precisions():
  """f, *args -> the precisions of the float32 products that tracing f(*args) makes (f jitted or not)."""
  return lambda f, *args: _product_precisions((f.trace(*args).jaxpr if hasattr(f, "trace")
                                               else jax.make_jaxpr(f)(*args)).jaxpr)
