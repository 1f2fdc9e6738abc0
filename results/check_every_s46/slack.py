"""How far below its limits an accepted plan runs: the uniform time scale that would bring its tightest limit to 1.

  PYTHONPATH=. python results/check_every_s46/slack.py ptdm-fast mixed 12

A plan's x, y come from its arc length and yaw in normalised time, so scaling the duration by f keeps the path and
divides speeds by f and accelerations by f^2. From the planned 0.01 s states by finite differences: base speed
along the heading, yaw rate, joint speeds, and their rates of change, each over the robot's limit.
"""
import sys

import numpy as np

from envgen import heldout
from ptdm_jax import planner as planner_lib, robot as robot_lib

ROBOT = robot_lib.DDMOMA
DT = planner_lib.DT


def limit_ratios(states: np.ndarray) -> tuple[float, float]:
  """(worst speed ratio, worst acceleration ratio) of (T, 10) states sampled every DT."""
  xy, yaw, joints = states[:, :2], np.unwrap(states[:, 2]), states[:, 3:]
  step = np.diff(xy, axis=0) / DT
  speed = step[:, 0] * np.cos(yaw[:-1]) + step[:, 1] * np.sin(yaw[:-1])
  yaw_rate = np.diff(yaw) / DT
  joint_speed = np.diff(joints, axis=0) / DT
  speeds = max(np.max(np.abs(speed) / ROBOT.max_speed + np.abs(yaw_rate) / ROBOT.max_yaw_rate),
               np.max(np.abs(joint_speed)) / ROBOT.max_joint_speed)
  accels = max(np.max(np.abs(np.diff(speed))) / DT / ROBOT.max_accel,
               np.max(np.abs(np.diff(yaw_rate))) / DT / ROBOT.max_yaw_accel,
               np.max(np.abs(np.diff(joint_speed, axis=0))) / DT / ROBOT.max_joint_accel)
  return float(speeds), float(accels)


def main(method: str, family: str, num: int) -> None:
  planner = planner_lib.Planner(method, family=family, attempts=2)
  for i, problem in enumerate(heldout.heldout_problems(family, num)):
    out = planner.plan([problem.scene], [problem.start], [problem.goal])[0]
    if not out.success:
      print(i, "failed", flush=True)
      continue
    speeds, accels = limit_ratios(np.asarray(out.states))
    print(i, f"T {out.duration_s:.2f}  vel ratio {speeds:.3f}  acc ratio {accels:.3f}  "
          f"uniform scale {max(speeds, np.sqrt(accels)):.3f}", flush=True)


if __name__ == "__main__":
  main(sys.argv[1], sys.argv[2], int(sys.argv[3]))
