"""The exploration notebook runs top to bottom in its small setting (PTDM_NOTEBOOK_SMALL=1).

It is executed with nbclient on a copy in a temporary folder (the repository's notebook keeps no outputs),
with the repository root as its working folder; any cell that raises fails the test. The kernel shares the
test session's persistent JAX compilation cache, so programs other tests compiled are not compiled again.
"""

import os
import shutil
import sys
import time

import jax
import pytest

nbformat = pytest.importorskip("nbformat")
nbclient = pytest.importorskip("nbclient")
pytest.importorskip("ipykernel")

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
NOTEBOOK = os.path.join(ROOT, "experiments", "explore.ipynb")
CELL_TIMEOUT_S = 900


def test_notebook_runs_in_the_small_setting(tmp_path, monkeypatch):
  copy = tmp_path / "explore.ipynb"
  shutil.copy(NOTEBOOK, copy)
  monkeypatch.setenv("PTDM_NOTEBOOK_SMALL", "1")
  monkeypatch.setenv("PTDM_NOTEBOOK_WORKDIR", str(tmp_path / "work"))
  # The kernel shares the test session's compilation cache (set up in conftest.py).
  for option in ("jax_compilation_cache_dir", "jax_persistent_cache_min_compile_time_secs",
                 "jax_persistent_cache_min_entry_size_bytes"):
    monkeypatch.setenv(option.upper(), str(getattr(jax.config, option)))
  # The kernel imports the package from the working folder even where it is not installed.
  monkeypatch.setenv("PYTHONPATH", os.pathsep.join([ROOT] + [p for p in [os.environ.get("PYTHONPATH")] if p]))

  notebook = nbformat.read(str(copy), as_version=4)
  client = nbclient.NotebookClient(notebook, timeout=CELL_TIMEOUT_S, kernel_name="python3",
                                   resources={"metadata": {"path": ROOT}})
  begin = time.perf_counter()
  try:
    client.execute()
  finally:
    nbformat.write(notebook, str(copy))  # the executed copy, outputs included, for a look after a failure
  elapsed = time.perf_counter() - begin
  print(f"notebook executed in {elapsed:.0f} s", file=sys.stderr)

  outputs = [o for cell in notebook.cells if cell.cell_type == "code" for o in cell.get("outputs", [])]
  assert not [o for o in outputs if o.get("output_type") == "error"]
  text = "".join(o.get("text", "") for o in outputs if o.get("output_type") == "stream")
  assert "PTDM: success" in text
  assert "small setting: True" in text
  images = [o for o in outputs if "image/png" in o.get("data", {})]
  gifs = [o for o in outputs if "image/gif" in o.get("data", {})]
  assert len(images) >= 6
  if "no method found a trajectory" not in text:
    assert gifs, "the animation cell displayed no GIF"
