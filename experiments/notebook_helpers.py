"""Helpers of the exploration notebook (`experiments/explore.ipynb`): planning with a warm-up call,
pictures and speed profiles.

Small glue around the library, so that the notebook's cells stay short. Pictures reuse `ptdm_jax.render`
and `experiments.visualize` (import `experiments.visualize` before anything that imports MuJoCo, so that
it can pick MuJoCo's OpenGL backend).
"""

from __future__ import annotations

import os

import jax
import jax.numpy as jnp
import matplotlib
import matplotlib.patches
import numpy as np
from mpl_toolkits.mplot3d.art3d import Poly3DCollection

from experiments import visualize
from ptdm_jax import data as data_lib
from ptdm_jax import learned
from ptdm_jax import planner as planner_lib
from ptdm_jax import render
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib
from ptdm_jax import trajectory as traj_lib

# The repository's root folder (assets/ lives there).
REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
# Index of the collision sphere at the end of the arm (on the last segment): drawn as the gripper's path.
GRIPPER_SPHERE = robot_lib.NUM_SPHERES - 1


# ----------------------------------------------------------------------------------------------------------
# Data


def has_shards(directory: str) -> bool:
  """Whether a folder holds dataset shards."""
  return bool(data_lib.shard_files(directory))


def task_length(problem) -> float:
  """Straight-line base distance (m) from a problem's start to its goal."""
  return float(np.hypot(*(np.asarray(problem.goal[:2]) - np.asarray(problem.start[:2]))))


# ----------------------------------------------------------------------------------------------------------
# Planning


def planner_scene(scene: scene_lib.Scene) -> scene_lib.Scene:
  """The scene padded as `Planner.plan` pads it (power-of-two capacities), so that programs run on it
  outside the planner see the same arrays as the planner does."""
  return scene_lib.pad_scene(scene, scene_lib.capacity_bucket(scene.counts()))


def prepare_batch(problem) -> object:
  """A batch of one prepared problem (`planner.prepare` on the padded scene), as `sample_paths` takes."""
  prepared = jax.jit(planner_lib.prepare)(planner_scene(problem.scene), jnp.asarray(problem.start, jnp.float32),
                                          jnp.asarray(problem.goal, jnp.float32))
  return jax.tree.map(lambda x: x[None], prepared)


def plan(planner: planner_lib.Planner, problem, warm_up: bool = True) -> planner_lib.PlanOutput:
  """Plans one problem; with `warm_up`, a first call compiles and the second one is timed (T.P.)."""
  args = ([problem.scene], [problem.start], [problem.goal], [problem.id])
  if warm_up:
    planner.plan(*args)
  return planner.plan(*args)[0]


def prune_all(paths, spacings, start, goal) -> np.ndarray:
  """(len(spacings) * S, 64, 10) the candidates the learned planner optimises: every raw path (S, 64, 10)
  pruned at each spacing (m), ends pinned to the start and the goal (as `LearnedMethod` does)."""
  prune = jax.jit(jax.vmap(learned.prune, (0, None)))  # one program for every spacing
  seeds = np.concatenate([np.asarray(prune(jnp.asarray(paths, jnp.float32), jnp.float32(s))) for s in spacings])
  seeds[:, 0], seeds[:, -1] = start, goal
  return seeds


def summary_row(name: str, out: planner_lib.PlanOutput) -> dict:
  """T.P. (ms), T.D. (s) and the verdict of one plan, as a table row."""
  return {"method": name, "success": bool(out.success), "T.P. (ms)": round(float(out.plan_time_ms)),
          "T.D. (s)": round(float(out.duration_s), 2) if out.success else None,
          "note": out.info.get("failure", "")}


def markdown_table(rows: list[dict]) -> str:
  """Rows of equal keys as a Markdown table (None shown as a dash)."""
  keys = list(rows[0])
  cells = [[("-" if row[k] is None else str(row[k])) for k in keys] for row in rows]
  lines = ["| " + " | ".join(keys) + " |", "|" + "---|" * len(keys)]
  return "\n".join(lines + ["| " + " | ".join(c) + " |" for c in cells])


def plan_line(out: planner_lib.PlanOutput) -> visualize.PlanLine:
  """A PlanOutput as the plan line the visualize command draws."""
  return visualize.PlanLine(out.id, out.method, bool(out.success), float(out.plan_time_ms), out.duration_s,
                            out.dt, None if out.states is None else np.asarray(out.states), out.info.get("failure"))


# ----------------------------------------------------------------------------------------------------------
# Pictures


def scene_view(scene: scene_lib.Scene, small: bool = False) -> render.SceneView:
  """A 3-D matplotlib view of a room (smaller and coarser with `small`)."""
  return render.SceneView(scene, size=(5.6, 4.5) if small else (9.0, 7.2), dpi=70 if small else 100)


def scene_picture(scene: scene_lib.Scene, small: bool = False) -> np.ndarray:
  """(H, W, 3) uint8 picture of a room's obstacles alone (no robot)."""
  view = scene_view(scene, small)
  quads, faces, edges = view.scene
  view.ax.add_collection3d(Poly3DCollection(quads, facecolors=faces, edgecolors=edges, linewidths=0.25, zorder=2,
                                            clip_on=False))
  return view.rgb()


def gripper_path(states) -> np.ndarray:
  """(T, 3) world positions of the arm's last collision sphere along states (T, 10)."""
  states = np.asarray(states)
  return render.robot_spheres(traj_lib.pad_to_power_of_two(states))[:len(states), GRIPPER_SPHERE]


def paths_view(problem, groups, title: str, small: bool = False) -> render.SceneView:
  """Paths on a problem's scene: `groups` is a list of (label, paths (S, T, 10), colour); each path's
  base is drawn on the floor and the gripper's path in 3-D (dotted), with the start and goal robots."""
  view = scene_view(problem.scene, small)
  view.show(np.stack([problem.start, problem.goal]), [visualize.START_RGBA, visualize.GOAL_RGBA])
  for label, paths, colour in groups:
    for i, path in enumerate(np.asarray(paths).reshape(-1, *np.shape(paths)[-2:])):
      view.path(path, rgb=colour, alpha=0.8, width=1.3)
      gripper = gripper_path(path)
      view.ax.plot(*gripper.T, ":", color=colour, lw=1.0, alpha=0.8, clip_on=False, zorder=5,
                   label=label if i == 0 else None)
  view.mark(problem.start, "o", "tab:green", "start")
  view.mark(problem.goal, "*", "tab:red", "goal")
  view.legend()
  view.title(title, "solid: base path on the floor; dotted: path of the gripper (last arm sphere)")
  return view


def draw_robot_top(ax, state, colour="tab:green", label: str = "start") -> None:
  """A top view of the robot at a state (10,) on a 2-D axes: base circle, heading, arm spheres."""
  spec = robot_lib.DDMOMA
  x, y, theta = (float(v) for v in np.asarray(state)[:3])
  ax.add_patch(matplotlib.patches.Circle((x, y), spec.base_radius, fill=False, color=colour, lw=1.5, label=label))
  ax.arrow(x, y, 0.6 * np.cos(theta), 0.6 * np.sin(theta), width=0.03, color=colour, length_includes_head=True)
  spheres = render.robot_spheres(np.asarray(state)[None])[0]
  ax.scatter(spheres[:, 0], spheres[:, 1], s=12, color=colour, edgecolors="k", linewidths=0.3, zorder=3)


def colours(count: int, cmap: str = "tab10") -> list:
  """`count` distinct RGB colours."""
  return [matplotlib.colormaps[cmap](i % 10)[:3] for i in range(count)]


def animation(problem, out: planner_lib.PlanOutput, path: str, max_frames: int) -> tuple[int, float]:
  """Writes a GIF of the robot moving along a successful plan (matplotlib frames, as the visualize
  command draws them): at most `max_frames` states evenly spaced in time, played about in real time
  (2 to 20 frames per second). Returns (frames, frames per second)."""
  line = plan_line(out)
  index = render.key_frames(len(line.states), max_frames)
  fps = float(np.clip(len(index) / max(float(out.duration_s), 1e-3), 2.0, 20.0))
  return render.write_gif(path, visualize.matplotlib_frames(problem, line, index), fps), fps


# ----------------------------------------------------------------------------------------------------------
# Speeds


def speed_profiles(states, dt: float) -> dict[str, np.ndarray]:
  """Finite differences of states (T, 10) sampled every `dt` s.

  Returns times (T - 1,) at interval midpoints, forward speed v (m/s, signed along the heading), yaw rate
  omega (rad/s), joint velocities qdot (T - 1, 7) (rad/s), and their rates (T - 2,) at the samples
  between: accel (m/s^2), yaw_accel (rad/s^2), qddot (T - 2, 7) (rad/s^2).
  """
  states = np.asarray(states, np.float64)
  delta = np.diff(states, axis=0)
  yaw = np.unwrap(states[:, 2])
  mid_yaw = 0.5 * (yaw[1:] + yaw[:-1])
  v = (delta[:, 0] * np.cos(mid_yaw) + delta[:, 1] * np.sin(mid_yaw)) / dt
  omega = np.diff(yaw) / dt
  qdot = delta[:, 3:] / dt
  return {"t": (np.arange(len(delta)) + 0.5) * dt, "v": v, "omega": omega, "qdot": qdot,
          "accel": np.diff(v) / dt, "yaw_accel": np.diff(omega) / dt, "qddot": np.diff(qdot, axis=0) / dt}


def limit_rows(profiles: dict[str, np.ndarray], robot: robot_lib.RobotSpec = robot_lib.DDMOMA) -> list[dict]:
  """Peak |value| of each profile against its limit in the robot spec, as table rows."""
  rows = []
  for key, name, limit in (("v", "base speed (m/s)", robot.max_speed),
                           ("accel", "base acceleration (m/s^2)", robot.max_accel),
                           ("omega", "yaw rate (rad/s)", robot.max_yaw_rate),
                           ("yaw_accel", "yaw acceleration (rad/s^2)", robot.max_yaw_accel),
                           ("qdot", "joint speed (rad/s)", robot.max_joint_speed),
                           ("qddot", "joint acceleration (rad/s^2)", robot.max_joint_accel)):
    peak = float(np.max(np.abs(profiles[key])))
    rows.append({"quantity": name, "peak": round(peak, 3), "limit": limit, "peak / limit": round(peak / limit, 3)})
  return rows
