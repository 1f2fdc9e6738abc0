"""The held-out problem sets shipped in assets/heldout against a fresh draw of the same problems."""

import json
import os

import jax
import numpy as np
import pytest

from envgen import families, heldout


@pytest.mark.parametrize("family", families.FAMILIES)
def test_shipped_heldout_problems_equal_a_fresh_draw(family):
  path = os.path.join(heldout.SHIPPED_DIR, f"{family}.jsonl")
  with open(path) as f:
    assert sum(1 for line in f if line.strip()) == heldout.SHIPPED
  num = 24  # one draw of the sampler's batch
  drawn, read = heldout.heldout_problems(family, num, shipped=False), heldout.heldout_problems(family, num)
  assert [p.id for p in read] == [p.id for p in drawn]
  # Equal to float32 rounding, not bit for bit: the tests compile with LLVM's level-0 backend (conftest.py), whose
  # arithmetic can differ from the default build's, which wrote the files, in the last bit.
  close = lambda x, y: np.testing.assert_allclose(x, y, rtol=1e-6, atol=1e-6)
  for a, b in zip(drawn, read):
    assert a.extra == b.extra == {"family": family}
    close(a.start, b.start)
    close(a.goal, b.goal)
    for x, y in zip(jax.tree.leaves(a.scene), jax.tree.leaves(b.scene), strict=True):
      x, y = np.asarray(x), np.asarray(y)
      assert x.dtype == y.dtype and x.shape == y.shape
      np.testing.assert_array_equal(x, y) if x.dtype == bool else close(x, y)


def test_the_writer_and_other_seeds(tmp_path, monkeypatch):
  """`python -m envgen.heldout` writes what `heldout_problems` then reads; another seed is drawn, not read."""
  monkeypatch.setattr(heldout, "SHIPPED_DIR", str(tmp_path))
  monkeypatch.setattr(heldout, "SHIPPED", 3)
  assert heldout.main(["--families", "cuboids", "--out", str(tmp_path)]) == 0
  lines = (tmp_path / "cuboids.jsonl").read_text().splitlines()
  assert len(lines) == 3
  read = heldout.heldout_problems("cuboids", 3)
  assert [p.id for p in read] == [json.loads(line)["id"] for line in lines]
  other = heldout.heldout_problems("cuboids", 1, seed=heldout.HELDOUT_SEED + 1)[0]
  assert not np.array_equal(other.start, read[0].start)
