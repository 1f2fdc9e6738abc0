"""The visualize command: a PNG and a GIF per plan from hand-written problems and plans files."""

import json

import numpy as np
import pytest
from matplotlib import image as mpl_image
from PIL import Image

from experiments import visualize

Q0 = [0.0, -0.6, 0.0, 1.2, 0.0, 0.8, 0.0]
START = [-3.0, -2.5, 0.3] + Q0
GOAL = [3.0, 2.0, 1.2] + [0.5, 0.3, -0.2, 0.9, 0.1, -0.4, 0.0]
SCENE = {
    "format": "ptdm-scene/1",
    "bounds": {"min": [-5, -5, 0], "max": [5, 5, 1.6]},
    "boxes": [{"center": [-5, 0, 0.5], "size": [0.1, 10, 1], "yaw": 0},
              {"center": [5, 0, 0.5], "size": [0.1, 10, 1], "yaw": 0},
              {"center": [0, -5, 0.5], "size": [10, 0.1, 1], "yaw": 0},
              {"center": [0, 5, 0.5], "size": [10, 0.1, 1], "yaw": 0},
              {"center": [1.0, -1.5, 0.4], "size": [1.0, 0.6, 0.8], "yaw": 0.4}],
    "spheres": [{"center": [-1.5, 1.5, 0.9], "radius": 0.3}],
    "cylinders": [{"center": [2.5, -2.5, 0.5], "radius": 0.25, "height": 1.0, "axis": [0, 0, 1]}],
}


@pytest.fixture
def files(tmp_path):
  problems = tmp_path / "problems.jsonl"
  problems.write_text("".join(json.dumps({"id": pid, "scene": SCENE, "start": START, "goal": GOAL}) + "\n"
                              for pid in ("straight", "failed")))
  s = np.linspace(0.0, 1.0, 100)[:, None]
  states = (1 - s) * np.array(START) + s * np.array(GOAL)
  plans = tmp_path / "plans.jsonl"
  plans.write_text(json.dumps({"id": "straight", "method": "hand", "success": True, "plan_time_ms": 12.5,
                               "duration_s": 0.99, "dt": 0.01, "states": states.tolist()}) + "\n"
                   + json.dumps({"id": "failed", "method": "hand", "success": False, "plan_time_ms": 40.0,
                                 "states": None, "error": "no route"}) + "\n"
                   + json.dumps({"id": "unknown", "method": "hand", "success": False}) + "\n")
  return problems, plans


def test_writes_png_and_gif_per_plan(files, tmp_path, capsys):
  problems, plans = files
  out = tmp_path / "out"
  assert visualize.main(["--problems", str(problems), "--plans", str(plans), "--out", str(out),
                         "--renderer", "matplotlib", "--max-frames", "12", "--fps", "10"]) == 0
  for name in ("straight.png", "straight.gif", "failed.png"):
    assert (out / name).stat().st_size > 0, name
  assert not (out / "failed.gif").exists() and not (out / "unknown.png").exists()
  for name in ("straight.png", "failed.png"):
    picture = mpl_image.imread(out / name)
    assert picture.shape[0] >= 400 and picture.shape[1] >= 500 and picture.shape[2] in (3, 4)
    assert picture[..., :3].std() > 0.05  # not a blank canvas
  with Image.open(out / "straight.gif") as gif:
    assert gif.n_frames == 12
  err = capsys.readouterr().err
  assert "skipped unknown" in err and "wrote 2 PNG and 1 GIF" in err


def test_missing_plans_file_is_a_clear_error(files, tmp_path, capsys):
  problems, _ = files
  missing = tmp_path / "nope.jsonl"
  with pytest.raises(SystemExit) as exit_info:
    visualize.main(["--problems", str(problems), "--plans", str(missing), "--out", str(tmp_path / "out")])
  assert exit_info.value.code == 2
  assert str(missing) in capsys.readouterr().err


def test_no_matching_id_is_a_clear_error(files, tmp_path, capsys):
  problems, _ = files
  plans = tmp_path / "other.jsonl"
  plans.write_text(json.dumps({"id": "elsewhere", "method": "hand", "success": False}) + "\n")
  with pytest.raises(SystemExit):
    visualize.main(["--problems", str(problems), "--plans", str(plans), "--out", str(tmp_path / "out")])
  assert "no plan id" in capsys.readouterr().err
