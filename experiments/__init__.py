"""The command-line entry points: `python -m experiments.<name>`.

Importing the package turns on JAX's persistent compilation cache (in `~/.cache/ptdm_jax/xla`, or `$PTDM_JAX_CACHE`;
set that to an empty string to turn it off), unless one is configured already (the tests', or
`JAX_COMPILATION_CACHE_DIR`): on a CPU most of a first run's time is compiling, and a later run of the same
command reads the programs back instead.
"""

import os

import jax

CACHE_DIR = os.environ.get("PTDM_JAX_CACHE", os.path.join(os.path.expanduser("~"), ".cache", "ptdm_jax", "xla"))
if CACHE_DIR and jax.config.jax_compilation_cache_dir is None:
  jax.config.update("jax_compilation_cache_dir", CACHE_DIR)
