"""The data engine: its referee triage (which dense states MJX re-checks; host-side) and interrupted runs."""

import concurrent.futures
import dataclasses
import json
import os
import threading
import time

import numpy as np
import pytest

from envgen import generate
from experiments import configs
from ptdm_jax import classical
from ptdm_jax import data as data_lib
from ptdm_jax import trajopt


def test_referee_mask_checks_near_states_audit_steps_and_nothing_past_the_end():
  config = generate.EngineConfig(check_dt=0.02, max_duration=0.2, referee_band=0.03, referee_self_band=0.001,
                                 audit_every=4)
  assert config.check_steps == 10
  durations = np.array([0.05, 0.1])  # ends at steps 3 and 5 (0.1 / 0.02 is exactly 5 steps)
  clearances = np.full((2, 11, 2), [0.5, 0.0035])  # far from the scene, the fixed 3.5 mm sphere-pair gap
  clearances[0, 1, 0] = 0.01  # near the scene
  clearances[1, 3, 1] = 0.0005  # a sphere pair almost touching
  clearances[1, 7, 0] = 0.0  # past the end: never checked
  in_trajectory, checked, beyond = generate.referee_mask(durations, clearances, config)
  np.testing.assert_array_equal(in_trajectory.sum(axis=1), [4, 6])
  assert [np.nonzero(row)[0].tolist() for row in checked] == [[0, 1], [0, 3, 4]]
  assert not beyond[0, 1] and not beyond[1, 3] and beyond[0, 2]
  # Without a band every state of every trajectory is checked, and only those.
  full = generate.EngineConfig(check_dt=0.02, max_duration=0.2, referee_band=None)
  in_trajectory, checked, beyond = generate.referee_mask(durations, None, full)
  np.testing.assert_array_equal(checked, in_trajectory)
  assert not beyond.any()


def test_engine_rejects_a_zero_audit_step():
  with pytest.raises(ValueError, match="audit_every"):
    generate.Engine("cuboids", generate.EngineConfig(batch=4, audit_every=0))


def test_engine_rejects_fewer_iterations_than_one_check_block(capsys):
  with pytest.raises(SystemExit):
    generate.main(["--config", "cuboids", "--num", "1", "--out", "unused", "--max-iterations", "5"])
  assert "max_iterations: expected >= 20" in capsys.readouterr().err


def test_a_folder_made_with_other_iterations_is_not_resumed(tmp_path):
  """A folder from before the setting was recorded was made with the default cap: resuming it with another fails
  before any chunk runs."""
  (tmp_path / "engine.json").write_text(json.dumps({"family": "cuboids", "seed": 0, "batch": 4, "check_dt": 0.02,
                                                    "referee_triage": [0.03, 0.001, 8]}))
  expert = classical.ClassicalConfig(trajopt=dataclasses.replace(trajopt.TrajOptConfig(), max_iterations=140))
  engine = generate.Engine("cuboids", generate.EngineConfig(batch=4, classical=expert))
  with pytest.raises(ValueError, match="max_iterations"):
    engine.run(1, str(tmp_path))


def test_an_interrupted_run_keeps_its_shards_and_writes_index_and_summary(tmp_path, monkeypatch):
  """Ctrl-C in the second chunk: the first chunk's shard stays, and run() still returns the summary and indexes it."""
  shard = data_lib.read_shard(data_lib.shard_files(configs.get("cuboids:smoke").data.dir)[0])
  engine = generate.Engine("cuboids", generate.EngineConfig(batch=4))
  calls = []

  def finish(index, pending):
    calls.append(index)
    if len(calls) > 1:
      raise KeyboardInterrupt
    return shard

  monkeypatch.setattr(engine, "dispatch", lambda index: index)
  monkeypatch.setattr(engine, "finish", finish)
  summary = engine.run(10 * len(shard), str(tmp_path), progress=False)
  assert calls == [0, 1]
  assert summary["valid"] == summary["generated_now"] == len(shard) and summary["stopped"] == "interrupted"
  assert [os.path.basename(f) for f in data_lib.shard_files(str(tmp_path))] == ["shard-00000.npz"]
  with open(tmp_path / data_lib.INDEX_FILE) as f:
    assert json.load(f)["samples"] == len(shard)


def test_the_summary_says_why_a_run_stopped(tmp_path, monkeypatch):
  """A run that reaches `num` says "done"; one time-boxed short of it says "max_seconds" after its first chunk."""
  shard = data_lib.read_shard(data_lib.shard_files(configs.get("cuboids:smoke").data.dir)[0])
  engine = generate.Engine("cuboids", generate.EngineConfig(batch=4))
  monkeypatch.setattr(engine, "dispatch", lambda index: index)
  monkeypatch.setattr(engine, "finish", lambda index, pending: shard)
  boxed = engine.run(2 * len(shard), str(tmp_path), progress=False, max_seconds=0.0)
  assert boxed["stopped"] == "max_seconds" and boxed["valid"] == len(shard)
  resumed = engine.run(2 * len(shard), str(tmp_path), progress=False)
  assert resumed["stopped"] == "done" and resumed["valid"] == 2 * len(shard) and resumed["generated_now"] == len(shard)


@pytest.mark.parametrize("prefetch", [True, False])
def test_the_next_chunk_is_planned_while_this_one_is_refereed(tmp_path, monkeypatch, prefetch):
  """With prefetch, chunk i + 1 is dispatched before chunk i is finished, except where chunk i is expected to
  complete the run (no chunk is planned for nothing); without it, each chunk after the last. Chunks already on
  disk are skipped either way."""
  shard = data_lib.read_shard(data_lib.shard_files(configs.get("cuboids:smoke").data.dir)[0])
  engine = generate.Engine("cuboids", generate.EngineConfig(batch=len(shard), prefetch=prefetch))
  events = []
  monkeypatch.setattr(engine, "dispatch", lambda index: events.append(("dispatch", index)) or index)
  monkeypatch.setattr(engine, "finish", lambda index, pending: events.append(("finish", pending)) or shard)
  data_lib.write_shard(data_lib.shard_path(str(tmp_path), 1), shard)  # chunk 1 exists: resumed past it
  engine.run(4 * len(shard), str(tmp_path), progress=False)
  if prefetch:
    assert events == [("dispatch", 0), ("dispatch", 2), ("finish", 0), ("dispatch", 3), ("finish", 2),
                      ("finish", 3)]
  else:
    assert events == [("dispatch", 0), ("finish", 0), ("dispatch", 2), ("finish", 2), ("dispatch", 3),
                      ("finish", 3)]


@pytest.mark.parametrize("prefetch", [True, False])
def test_prefetch_launches_the_device_work_from_a_helper_thread(monkeypatch, prefetch):
  """A GPU launch returns only once its while loops are nearly done, so with prefetch the launch runs on a helper
  thread and `dispatch` returns a future at once; without it, on the calling thread."""
  engine = generate.Engine("cuboids", generate.EngineConfig(batch=4, prefetch=prefetch))
  monkeypatch.setattr(engine, "_device_chunk", lambda *args: threading.current_thread().name)
  pending = engine.dispatch(0)
  if prefetch:
    assert isinstance(pending, concurrent.futures.Future) and pending.result().startswith("engine-launch")
  else:
    assert pending == threading.current_thread().name


def test_a_failed_launch_raises_in_finish_and_a_blocking_launch_counts_as_planning(monkeypatch):
  """An error on the helper thread reaches the caller; without prefetch, the time a launch blocks (all of the
  planning, on a GPU) is planning time."""
  def fail(*args):
    raise RuntimeError("out of device memory")

  engine = generate.Engine("cuboids", generate.EngineConfig(batch=4, prefetch=True))
  monkeypatch.setattr(engine, "_device_chunk", fail)
  with pytest.raises(RuntimeError, match="out of device memory"):
    engine.chunk(0)

  engine = generate.Engine("cuboids", generate.EngineConfig(batch=4, prefetch=False))
  monkeypatch.setattr(engine, "_device_chunk", lambda *args: time.sleep(0.05) or {})
  with pytest.raises(KeyError):  # the planning is counted before the (here empty) results are read
    engine.chunk(0)
  assert engine.seconds["planning"] >= 0.05


def test_index_only_keeps_the_folder_seed_and_refuses_another_family(tmp_path, capsys):
  with open(tmp_path / "engine.json", "w") as f:
    json.dump({"family": "indoor", "seed": 33, "batch": 320}, f)
  assert generate.main(["--config=indoor", "--num", "1", "--out", str(tmp_path), "--index-only"]) == 0  # no --seed
  with open(tmp_path / "index.json") as f:
    assert json.load(f)["seed"] == 33
  with pytest.raises(SystemExit):
    generate.main(["--config=mixed", "--num", "1", "--out", str(tmp_path), "--index-only"])
  assert "holds indoor data" in capsys.readouterr().err
