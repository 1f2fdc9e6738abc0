"""Data parallelism on 4 simulated CPU devices (a subprocess, since the device count is fixed at start-up):
training, checkpoints across meshes, the data engine and batch planning."""

import json
import os
import subprocess
import sys


def test_four_devices_match_one_and_checkpoints_cross_meshes(tmp_path):
  env = dict(os.environ, XLA_FLAGS=f"{os.environ.get('XLA_FLAGS', '')} --xla_force_host_platform_device_count=4",
             JAX_PLATFORMS="cpu")
  script = os.path.join(os.path.dirname(__file__), "scripts", "scaleout_check.py")
  root = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
  proc = subprocess.run([sys.executable, script, str(tmp_path)], env=env, cwd=root, capture_output=True,
                        text=True, timeout=900)
  assert proc.returncode == 0, proc.stderr[-3000:]
  out = json.loads(proc.stdout.strip().splitlines()[-1])
  assert out["devices"] == 4
  assert out["batch_spec"][0] == "data" and out["shard_devices"] == 4
  assert out["shard_rows"] == [2]  # batch 8 split over 4 devices
  assert out["batch_equal"]
  assert out["params_max_abs_diff"] < 1e-5 * out["params_max_abs"], out
  assert abs(out["loss_4"] - out["loss_1"]) < 1e-4 * max(1.0, abs(out["loss_1"]))
  assert out["checkpoint_4to1"] == {"equal": True, "devices": [1]}
  assert out["checkpoint_1to4"] == {"equal": True, "devices": [4]}
  assert out["engine_kept"] >= 3, out  # of 4 easy Cuboids problems (session 36: all 4)
  assert out["plan_devices"] == [4]
  assert all(out["plan_success"]), out["plan_success"]  # the engine kept (solved) every one of these problems
  # The two shardings agree up to float rounding, which L-BFGS amplifies over hundreds of steps (as between a
  # batched and a single solve).
  assert out["plan_duration_max_rel_diff"] < 0.05, out
