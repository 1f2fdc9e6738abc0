"""Pictures and animations of plans: a PNG of key frames and a GIF of the robot moving, per plan.

  python -m experiments.visualize --problems P.jsonl --plans R.jsonl --out DIR [--frames 6] [--fps 20]
      [--max-frames 120] [--renderer auto|mujoco|matplotlib]

For every plan line whose id names a readable problem:
- DIR/<id>.png: a 3-D view of the scene (walls light and transparent), the base path on the floor and the
  robot (collision spheres, base cylinder outline) at --frames key frames evenly spaced in time, later
  ones darker; the title gives id, method, success, T.P. (planning time) and T.D. (trajectory duration).
  A plan without states (a failure) shows the start and goal robots instead.
- DIR/<id>.gif: the robot moving along the plan, at most --max-frames states (evenly subsampled) at --fps.

--renderer picks what draws the GIF frames: MuJoCo's offscreen renderer (OpenGL through EGL, e.g. on a GPU
machine, or OSMesa; MUJOCO_GL chooses, else EGL or OSMesa where the system has the library) or matplotlib;
auto tries MuJoCo and falls back to matplotlib. The PNG is always drawn with matplotlib (Agg).
"""

from __future__ import annotations

import argparse
import ctypes.util
import json
import os
import re
import sys
import warnings
from typing import NamedTuple

# MuJoCo picks its OpenGL backend when first imported; without a display only EGL or OSMesa can work.
if "MUJOCO_GL" not in os.environ and not os.environ.get("DISPLAY"):
  for _backend, _library in (("egl", "EGL"), ("osmesa", "OSMesa")):
    if ctypes.util.find_library(_library):
      os.environ["MUJOCO_GL"] = _backend
      break

import matplotlib  # noqa: E402

matplotlib.use("Agg")
import numpy as np  # noqa: E402

from experiments import plan as plan_command  # noqa: E402
from ptdm_jax import render  # noqa: E402
from ptdm_jax import robot as robot_lib  # noqa: E402

START_RGBA = (0.2, 0.65, 0.3, 0.9)
GOAL_RGBA = (0.85, 0.2, 0.2, 0.9)
ROBOT_RGBA = (0.95, 0.5, 0.1, 0.95)
NO_OPENGL = "visualize: no OpenGL backend for MuJoCo (set MUJOCO_GL=egl or osmesa); drawing with matplotlib"


class PlanLine(NamedTuple):
  """One line of a plans file; numbers are None where the line has none."""

  id: str
  method: str
  success: bool
  plan_time_ms: float | None
  duration_s: float | None
  dt: float | None
  states: np.ndarray | None  # (T, 10)
  error: str | None


def _number(value) -> float | None:
  return float(value) if isinstance(value, (int, float)) and not isinstance(value, bool) else None


def read_plans(path: str) -> list[PlanLine]:
  """The non-blank lines of a plans file. Raises ValueError naming the file and line for a malformed one."""
  out = []
  with open(path) as f:
    for number, text in enumerate(f, start=1):
      if not text.strip():
        continue
      where = f"{path}: line {number}"
      try:
        data = json.loads(text)
      except json.JSONDecodeError as err:
        raise ValueError(f"{where}: not valid JSON ({err.msg})") from err
      if not isinstance(data, dict) or "id" not in data:
        raise ValueError(f"{where}: expected a plan object with an 'id'")
      states = data.get("states") or None
      if states is not None:
        try:
          states = np.asarray(states, np.float64)
        except (TypeError, ValueError) as err:
          raise ValueError(f"{where}: states: expected a list of [x, y, theta, q1..q7] rows") from err
        if states.ndim != 2 or states.shape[1] != robot_lib.STATE_DIM or not np.all(np.isfinite(states)):
          raise ValueError(f"{where}: states: expected finite rows of {robot_lib.STATE_DIM} numbers "
                           f"[x, y, theta, q1..q7], got shape {states.shape}")
      error = data.get("error")
      out.append(PlanLine(str(data["id"]), str(data.get("method", "?")), data.get("success") is True,
                          _number(data.get("plan_time_ms")), _number(data.get("duration_s")),
                          _number(data.get("dt")), states, None if error is None else str(error)))
  if not out:
    raise ValueError(f"{path}: empty file (no plans)")
  return out


def title(plan: PlanLine) -> str:
  """Two lines: id, method and verdict; T.P. and T.D."""
  verdict = "success" if plan.success else "failed"
  tp = "n/a" if plan.plan_time_ms is None else f"{plan.plan_time_ms:.0f} ms"
  td = f"{plan.duration_s:.2f} s" if plan.success and plan.duration_s is not None else "n/a"
  return f"{plan.id}  |  {plan.method}  |  {verdict}\nT.P. {tp}    T.D. {td}"


def picture(problem, plan: PlanLine, frames: int) -> render.SceneView:
  """The key-frame picture of one plan (or of its start and goal, without states)."""
  view = render.SceneView(problem.scene)
  if plan.states is not None:
    view.path(plan.states)
    index = render.key_frames(len(plan.states), frames)
    view.show(plan.states[index], render.shades(len(index)))
    note = f"robot at {len(index)} key frames evenly spaced in time, light to dark (collision spheres, base outline)"
  else:
    view.show(np.stack([problem.start, problem.goal]), [START_RGBA, GOAL_RGBA])
    note = "failed: no trajectory; start robot green, goal robot red"
    if plan.error:
      note += f"; {plan.error[:120]}"
  view.mark(problem.start, "o", "tab:green", "start")
  view.mark(problem.goal, "*", "tab:red", "goal")
  view.legend()
  view.title(title(plan), note)
  return view


def matplotlib_frames(problem, plan: PlanLine, index: np.ndarray):
  """(H, W, 3) uint8 frames of the robot at states[index], with the path travelled so far."""
  view = render.SceneView(problem.scene, size=(6.4, 5.12), dpi=100)
  view.path(plan.states, alpha=0.3)
  view.mark(problem.goal, "*", "tab:red", "goal")
  num = len(plan.states)
  dt = plan.dt if plan.dt is not None else (plan.duration_s / (num - 1) if plan.duration_s and num > 1 else None)
  for i in index:
    view.clear()
    view.path(plan.states[:i + 1], keep=False)
    view.show(plan.states[i:i + 1], [ROBOT_RGBA])
    clock = f"t = {i * dt:.2f} / {(num - 1) * dt:.2f} s" if dt is not None else f"state {i + 1} / {num}"
    view.title(f"{plan.id}  |  {plan.method}    {clock}")
    yield view.rgb()


def _mujoco_renderer(scene):
  """A `render.MujocoFrames` for the scene, or the error that stopped it (no OpenGL, most often)."""
  try:
    with warnings.catch_warnings():
      warnings.simplefilter("ignore")  # GLFW warns before failing when there is no display
      return render.MujocoFrames(scene)
  except Exception as err:  # noqa: BLE001  MuJoCo's FatalError, PyOpenGL's errors, ...: all mean no OpenGL here
    return err


def _file_stem(pid: str, used: dict[str, int]) -> str:
  """A file name for a plan id: unsafe characters replaced, a repeated id numbered (-2, -3, ...)."""
  stem = re.sub(r"[^A-Za-z0-9._-]+", "_", pid) or "plan"
  used[stem] = used.get(stem, 0) + 1
  return stem if used[stem] == 1 else f"{stem}-{used[stem]}"


def main(argv: list[str] | None = None) -> int:
  parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
  parser.add_argument("--problems", required=True, help="problems file (JSON Lines)")
  parser.add_argument("--plans", required=True, help="plans file (JSON Lines, as experiments.plan writes)")
  parser.add_argument("--out", required=True, help="folder for <id>.png and <id>.gif")
  parser.add_argument("--frames", type=int, default=6, help="key frames in the PNG")
  parser.add_argument("--fps", type=float, default=20.0, help="GIF frames per second")
  parser.add_argument("--max-frames", type=int, default=120, help="at most this many GIF frames")
  parser.add_argument("--renderer", choices=("auto", "mujoco", "matplotlib"), default="auto",
                      help="what draws the GIF frames")
  args = parser.parse_args(argv)
  if args.frames < 1 or args.max_frames < 1 or not args.fps > 0:
    parser.error("--frames and --max-frames must be >= 1 and --fps > 0")
  for flag, path in (("--problems", args.problems), ("--plans", args.plans)):
    if not os.path.isfile(path):
      parser.error(f"{flag}: no such file {path!r}")
  try:
    plans = read_plans(args.plans)
    entries = plan_command.read_problem_lines(args.problems)
  except (OSError, UnicodeDecodeError, ValueError) as err:
    parser.error(str(err))
  problems, unreadable = {}, {}
  for pid, problem, error in entries:
    if problem is not None:
      problems.setdefault(pid, problem)
    else:
      unreadable.setdefault(pid, error)
  if not any(plan.id in problems for plan in plans):
    ids = sorted({plan.id for plan in plans})
    shown = ", ".join(ids[:5]) + (", ..." if len(ids) > 5 else "")
    parser.error(f"{args.plans}: no plan id ({shown}) matches a readable problem of {args.problems}")
  try:
    os.makedirs(args.out, exist_ok=True)
  except OSError as err:
    parser.error(f"--out: cannot create folder {args.out!r}: {err}")

  renderer, used, pngs, gifs, skipped = args.renderer, {}, 0, 0, 0
  for plan in plans:
    problem = problems.get(plan.id)
    if problem is None:
      reason = unreadable.get(plan.id, f"no problem with this id in {args.problems}")
      print(f"visualize: skipped {plan.id}: {reason}", file=sys.stderr)
      skipped += 1
      continue
    stem = os.path.join(args.out, _file_stem(plan.id, used))
    mujoco_frames = None
    if plan.states is not None and renderer != "matplotlib":
      mujoco_frames = _mujoco_renderer(problem.scene)
      if isinstance(mujoco_frames, Exception):
        if renderer == "mujoco":
          parser.error(f"--renderer mujoco: no OpenGL backend for MuJoCo (set MUJOCO_GL=egl or osmesa): "
                       f"{type(mujoco_frames).__name__}: {mujoco_frames}")
        print(NO_OPENGL, file=sys.stderr)
        renderer, mujoco_frames = "matplotlib", None
    picture(problem, plan, args.frames).save(stem + ".png")
    pngs += 1
    if plan.states is None:
      print(f"{plan.id}: wrote {stem}.png (failed plan, no states: no GIF)", file=sys.stderr)
      continue
    index = render.key_frames(len(plan.states), args.max_frames)
    if mujoco_frames is not None:
      with mujoco_frames:
        count = render.write_gif(stem + ".gif", mujoco_frames.frames(plan.states[index]), args.fps)
    else:
      count = render.write_gif(stem + ".gif", matplotlib_frames(problem, plan, index), args.fps)
    gifs += 1
    drawn_by = "matplotlib" if mujoco_frames is None else "mujoco"
    print(f"{plan.id}: wrote {stem}.png, {stem}.gif ({count} frames, {drawn_by})", file=sys.stderr)
  print(f"wrote {pngs} PNG and {gifs} GIF files to {args.out}; {skipped} of {len(plans)} plans skipped",
        file=sys.stderr)
  return 0


if __name__ == "__main__":
  sys.exit(main())
