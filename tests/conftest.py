"""Test-session settings: a persistent compilation cache, so identical programs compiled by different
tests (or different jit wrappers of the same function) are compiled once per CI run."""

import os
import tempfile

import jax

jax.config.update("jax_compilation_cache_dir",
                  os.environ.get("PTDM_JAX_CACHE", os.path.join(tempfile.gettempdir(), "ptdm_jax_test_cache")))
jax.config.update("jax_persistent_cache_min_compile_time_secs", 0.5)
jax.config.update("jax_persistent_cache_min_entry_size_bytes", 0)
