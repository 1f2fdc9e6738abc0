"""The plan command end to end: readable problems are planned, unreadable lines get an error line; the planner's
confirmation compiled ahead of timed plans."""

import json
import os
import subprocess
import sys

import jax
import jax.numpy as jnp
import numpy as np

from envgen import scene_io
from experiments import plan as plan_command
from ptdm_jax import clearance
from ptdm_jax import planner as planner_lib
from ptdm_jax import robot
from ptdm_jax import scene as scene_lib
from ptdm_jax import trajectory as traj_lib
from ptdm_jax import trajopt

Q0 = [0.0] * 7
ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _independent_check(scene, states, dt):
  """Limits by finite differences and collisions by the exact scene SDF, written apart from the planner."""
  states = np.asarray(states)
  vel = np.diff(states, axis=0) / dt
  acc = np.diff(vel, axis=0) / dt
  heading = np.stack([np.cos(states[:-1, 2]), np.sin(states[:-1, 2])], axis=1)
  forward = np.sum(vel[:, :2] * heading, axis=1)
  r = robot.DDMOMA
  assert np.max(np.abs(forward) / r.max_speed + np.abs(vel[:, 2]) / r.max_yaw_rate) <= 1.02
  assert np.max(np.abs(np.diff(forward) / dt)) <= r.max_accel * 1.05
  assert np.max(np.abs(vel[:, 3:])) <= r.max_joint_speed * 1.02
  assert np.max(np.abs(acc[:, 3:])) <= r.max_joint_accel * 1.05
  assert np.all(np.abs(states[:, 3:]) <= np.asarray(r.joint_limits) + 1e-4)
  centres = jax.vmap(robot.sphere_centres)(jnp.asarray(states, jnp.float32))
  clearance = jax.vmap(jax.vmap(scene_lib.scene_sdf, (None, 0)), (None, 0))(scene, centres)
  assert np.min(np.asarray(clearance) - np.asarray(r.sphere_radius)) > 0.0
  assert np.min(np.asarray(centres[..., 2]) - np.asarray(r.sphere_radius)) > 0.0
  base = jax.vmap(scene_lib.base_sdf, (None, 0, None))(scene, jnp.asarray(states[:, :2], jnp.float32), r.base_height)
  assert np.min(base) > r.base_radius


def test_plan_command_writes_checked_plans_and_error_lines(tmp_path):
  scene = scene_lib.make_scene(boxes=scene_lib.room_walls() + [((0.0, 0.0, 0.6), (1.0, 2.0, 1.2), 0.0)],
                               capacity=(8, 1, 1))
  scene_io.write_scene(tmp_path / "room.json", scene)
  # A bar from 0.35 m up across the room: under it fits the base, never the arm's fixed column (0.49 m).
  scene_io.write_scene(tmp_path / "bar.json", scene_lib.make_scene(
      boxes=scene_lib.room_walls() + [((0.0, 0.0, 0.85), (0.4, 9.9, 1.0), 0.0)], capacity=(8, 1, 1)))
  lines = [
      {"id": "around", "scene_file": "room.json", "start": [-2.5, 0.0, 0.0] + Q0, "goal": [2.5, 0.2, 0.0] + Q0},
      {"id": "bad-length", "scene_file": "room.json", "start": [0.0] * 9, "goal": [2.5, 0.2, 0.0] + Q0},
      {"id": "in-box", "scene_file": "room.json", "start": [0.0, 0.0, 0.0] + Q0, "goal": [2.5, 0.2, 0.0] + Q0},
      {"id": "straight", "scene_file": "room.json", "start": [-3.0, 3.0, 0.0] + Q0, "goal": [3.0, 3.0, 0.0] + Q0,
       "family": "test"},
      {"id": "under-bar", "scene_file": "bar.json", "start": [-2.0, 0.0, 0.0] + Q0, "goal": [2.0, 0.0, 0.0] + Q0},
  ]
  problems = tmp_path / "problems.jsonl"
  problems.write_text("\n".join(json.dumps(l) for l in lines) + "\nnot json\n")
  out = tmp_path / "plans.jsonl"
  assert plan_command.main(["--problems", str(problems), "--method", "classical", "--out", str(out),
                            "--batch-size", "3"]) == 0
  plans = [json.loads(l) for l in out.read_text().splitlines()]
  assert [p["id"] for p in plans] == ["around", "bad-length", "in-box", "straight", "under-bar", "line6"]
  by_id = {p["id"]: p for p in plans}
  for pid in ("around", "straight"):
    p = by_id[pid]
    assert p["success"], p
    assert p["method"] == "classical" and p["plan_time_ms"] > 0
    states = np.asarray(p["states"])
    assert abs(len(states) - (p["duration_s"] / p["dt"] + 1)) <= 1
    np.testing.assert_allclose(states[0], lines[0 if pid == "around" else 3]["start"], atol=1e-5)
    np.testing.assert_allclose(states[-1, :2], lines[0 if pid == "around" else 3]["goal"][:2], atol=0.011)
    _independent_check(scene, states, p["dt"])
  assert not by_id["bad-length"]["success"] and "start" in by_id["bad-length"]["error"]
  assert not by_id["in-box"]["success"] and "collision" in by_id["in-box"]["error"]
  assert not by_id["line6"]["success"] and "JSON" in by_id["line6"]["error"]
  assert not by_id["under-bar"]["success"] and "no base route" in by_id["under-bar"]["failure"]


def test_one_compiled_confirmation_covers_every_plan_length():
  """After compile_confirmation, confirming a batch's plans of up to CONFIRM_BUFFER states compiles nothing; a
  longer one compiles once more."""
  # Seven spheres in a corner: their capacity bucket (4, 8, 1) is one no other test plans in, so the compile counted
  # here is this test's own.
  corner = [((4.5, 4.5 - 0.2 * i, 0.1), 0.05) for i in range(7)]
  scene = scene_lib.make_scene(boxes=scene_lib.room_walls(), spheres=corner)
  p = planner_lib.Planner("classical")
  before = p._clearances._cache_size()
  p.compile_confirmation([scene, scene])
  assert p._clearances._cache_size() == before + 1
  batch = scene_lib.pad_and_stack([scene, scene])
  states = np.zeros((2, 2 * planner_lib.CONFIRM_BUFFER, robot.STATE_DIM), np.float32)
  states[..., 3:] = robot.DDMOMA.tucked_joints
  buffer = states[:, :planner_lib.CONFIRM_BUFFER]
  for counts in ((100, 301), (1, planner_lib.CONFIRM_BUFFER)):
    assert p._collisions(batch, buffer, np.array(counts)) == [None, None]
  assert p._clearances._cache_size() == before + 1
  assert p._collisions(batch, states, np.array([1, planner_lib.CONFIRM_BUFFER + 1])) == [None, None]
  assert p._clearances._cache_size() == before + 2
  # Rows are judged apart: the second robot standing on the corner's spheres, the first clear.
  buffer[1, :, :2] = (4.5, 3.9)
  reasons = p._collisions(batch, buffer, np.array([100, 100]))
  assert reasons[0] is None and reasons[1].startswith("exact check")
  exact = clearance.state_clearances(scene_lib.index_scene(batch, 1), jnp.asarray(buffer[1, 0]))
  assert min(float(c) for c in exact) < 0.0


def test_commands_turn_on_the_compilation_cache_unless_one_is_set(tmp_path):
  """`import experiments` sets JAX's persistent cache to $PTDM_JAX_CACHE (off when empty) and keeps one already set."""
  code = "import experiments, jax; print(jax.config.jax_compilation_cache_dir)"
  env = {k: v for k, v in os.environ.items() if k != "JAX_COMPILATION_CACHE_DIR"}
  for value, expected in ((str(tmp_path), str(tmp_path)), ("", "None")):
    out = subprocess.run([sys.executable, "-c", code], env=env | {"PTDM_JAX_CACHE": value}, capture_output=True,
                         text=True, check=True, cwd=ROOT).stdout.split()
    assert out[-1] == expected
  kept = env | {"PTDM_JAX_CACHE": str(tmp_path), "JAX_COMPILATION_CACHE_DIR": str(tmp_path / "mine")}
  out = subprocess.run([sys.executable, "-c", code], env=kept, capture_output=True, text=True, check=True, cwd=ROOT)
  assert out.stdout.split()[-1] == str(tmp_path / "mine")


def test_results_record_the_commit_they_were_told_else_the_checkout_s():
  code = "from ptdm_jax import benchmarking; print(benchmarking.SOURCE_COMMIT)"
  env = {k: v for k, v in os.environ.items() if k != "PTDM_JAX_COMMIT"}
  run = lambda extra: subprocess.run([sys.executable, "-c", code], env=env | extra, capture_output=True, text=True,
                                     check=True, cwd=ROOT).stdout.split()[-1]
  assert run({"PTDM_JAX_COMMIT": "abc1234"}) == "abc1234"  # the GPU machine's copy: its git metadata may be stale
  head = subprocess.run(["git", "-C", ROOT, "rev-parse", "--short", "HEAD"], capture_output=True, text=True)
  if head.returncode == 0:  # a git checkout: its hash, maybe with +changes
    assert run({}).startswith(head.stdout.strip())


def _straight_trajectory(length: float, duration: float = 3.0):
  """The base driving `length` m straight ahead from the origin, the arm tucked."""
  control = np.tile(np.concatenate([[0.0, 0.0], robot.DDMOMA.tucked_joints]), (12, 1))
  control[:, 0] = np.concatenate([np.zeros(3), np.linspace(0.0, length, 6), np.full(3, length)])
  return traj_lib.Trajectory(start_xy=np.zeros(2, np.float32), control=control.astype(np.float32),
                             duration=np.float32(duration))


FREE_ROOM = scene_lib.make_scene(boxes=scene_lib.room_walls())
BOX_AHEAD = scene_lib.make_scene(boxes=scene_lib.room_walls() + [((0.8, 0.0, 0.5), (0.4, 0.4, 1.0), 0.0)])


def test_a_batch_is_confirmed_row_by_row_as_one_plan_alone():
  """`_confirm` of a batch: an accepted row's states are `states_every`'s (to float32 rounding) and judged on its own
  scene; a row the optimiser did not accept is not measured and has no states."""
  traj = _straight_trajectory(1.0)
  trajs = jax.tree.map(lambda x: np.stack([x] * 3), traj)
  p = planner_lib.Planner("classical")
  confirmed = p._confirm(scene_lib.pad_and_stack([FREE_ROOM, BOX_AHEAD, FREE_ROOM]), trajs,
                         np.array([True, True, False]))
  (states, verdict, reason), (_, blocked_verdict, blocked_reason), unaccepted = confirmed
  expected = traj_lib.states_every(traj, p.dt)
  assert verdict and reason is None and states.shape == expected.shape == (301, robot.STATE_DIM)
  np.testing.assert_allclose(states, expected, atol=1e-5)
  assert not blocked_verdict and blocked_reason.startswith("exact check")
  assert unaccepted == (None, False, "no candidate passed the optimiser's acceptance test")


def test_a_rejected_plan_gives_way_to_the_next_accepted_candidate():
  """Where the shortest accepted candidate fails the confirmation, the next shortest accepted one is confirmed; a
  row whose candidates all fail keeps the first failure."""
  straight, still = _straight_trajectory(1.0), _straight_trajectory(0.0)
  p = planner_lib.Planner("classical")
  # Candidate 0 drives into the box, candidate 1 stays clear of it; row 1's candidate 1 was not accepted.
  p._best = lambda result, candidates, problems: jax.tree.map(
      lambda a, b: np.where(np.asarray(result.best).reshape((-1,) + (1,) * (a.ndim - 1)) == 0, a, b),
      *[jax.tree.map(lambda x: np.stack([x] * 2), t) for t in (straight, still)])
  assessment = trajopt.Assessment(feasible=np.array([[True, True], [True, False]]),
                                  duration=np.array([[3.0, 3.5], [3.0, 3.5]]), **{
                                      f: np.zeros((2, 2)) for f in trajopt.Assessment._fields[2:]})
  result = trajopt.Result(params=None, assessment=assessment, best=np.array([0, 0]), success=np.array([True, True]),
                          iterations=np.zeros(2, int))
  scenes, accepted = scene_lib.pad_and_stack([BOX_AHEAD, BOX_AHEAD]), np.array([True, True])
  trajectories = p._best(result, None, None)
  confirmed = p._confirm(scenes, trajectories, accepted)
  assert not confirmed[0][1] and not confirmed[1][1]
  chosen = p._confirm_runners_up(result, None, None, scenes, trajectories, accepted, confirmed)
  assert confirmed[0][1] and confirmed[0][2] is None
  np.testing.assert_array_equal(chosen.control[0], still.control)
  assert not confirmed[1][1] and confirmed[1][2].startswith("exact check")
  np.testing.assert_array_equal(chosen.control[1], straight.control)


def test_a_routed_problem_left_unaccepted_is_explained_and_the_padding_row_is_dropped(monkeypatch):
  """One call of the classical planner (`_solve_rows`) for 2 problems padded to 3 rows, none accepted: the routed
  one's reason names the checks its least bad candidate fails (not the padding row's 9-fold limit), the unrouted
  one's says there is no route, and the padding row, failing too, is not among the problems returned unaccepted."""
  p = planner_lib.Planner("classical")
  nan = np.nan
  # Row 0: routed, its least bad candidate (best = 1) exceeds a limit 1.05-fold; row 1: no route; row 2: padding.
  assessment = trajopt.Assessment(
      feasible=np.zeros((3, 2), bool), duration=np.full((3, 2), 3.0),
      worst_limit_ratio=np.array([[1.2, 1.05], [1.0, 1.0], [9.0, 9.0]]), min_base_clearance=np.full((3, 2), nan),
      min_arm_clearance=np.full((3, 2), nan), max_self_overlap=np.zeros((3, 2)), goal_error=np.zeros((3, 2)))
  result = trajopt.Result(params=None, assessment=assessment, best=np.array([1, 0, 0]),
                          success=np.zeros(3, bool), iterations=np.array([300, 0, 300]))
  candidates = trajopt.Candidate(goal_yaw=np.zeros((3, 2)), active=np.array([[True, True], [False, False],
                                                                             [True, True]]))
  calls = []
  monkeypatch.setattr(p.method, "solve", lambda problems, attempt, stage=0: calls.append(attempt) or (result,
                                                                                                      candidates))
  monkeypatch.setattr(p, "_best", lambda result, candidates, problems: jax.tree.map(
      lambda x: np.stack([x] * 3), _straight_trajectory(1.0)))
  problems = trajopt.PlanningProblem(start=np.zeros((3, robot.STATE_DIM)), goal=None, scene=None, sdf_grid=None,
                                     base_grid=None)
  outcome = [planner_lib._Outcome(expert="classical") for _ in range(2)]
  unaccepted = p._solve_rows(problems, scene_lib.pad_and_stack([FREE_ROOM] * 3), [0, 1], 3, 0, 0, outcome, 1)
  assert calls == [0] and unaccepted == [0, 1]
  assert outcome[0].reason == ("no candidate passed the optimiser's acceptance test; the least bad candidate: a limit "
                               "exceeded 1.050-fold")
  assert outcome[1].reason.startswith("no base route from start to goal")
  assert not outcome[0].verdict and not outcome[1].verdict
  assert outcome[0].iterations == 300 and outcome[1].iterations == 0
