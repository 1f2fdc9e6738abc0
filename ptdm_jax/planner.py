"""One planning API for every method: problems in, validated trajectories with timings out.

A method turns a batch of prepared problems (scene, start, goal, distance grids) into optimised
trajectories on the device; the planner then samples each at `dt` and confirms every state, either on
the exact scene geometry (`confirm="exact"`, the default: fast everywhere) or with the MJX referee
(`confirm="mjx"`: whole body against the scene and self-collision in MuJoCo's collision code), and
reports its verdict. Benchmarks always re-check plans with the MJX referee, outside the timing.

Planning time (T.P.) covers the method's device work (network, optimisation) and the confirmation,
after compilation, with `block_until_ready`. Building the scene's SDF grids and point cloud (the map)
is preparation and is not counted, as in the paper, where the map is given.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any, Callable

import jax
import jax.numpy as jnp
import numpy as np

from ptdm_jax import classical
from ptdm_jax import clearance
from ptdm_jax import ompl_fallback
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib
from ptdm_jax import sdf as sdf_lib
from ptdm_jax import trajectory as traj_lib
from ptdm_jax import trajopt
from ptdm_jax import validate

DT = 0.01


@dataclasses.dataclass
class PlanOutput:
  """One problem's plan, in the plan file's fields (design.md)."""

  id: str
  method: str
  success: bool
  plan_time_ms: float
  duration_s: float | None = None
  dt: float = DT
  states: np.ndarray | None = None  # (M, 10) every dt from 0 to the duration
  error: str | None = None
  info: dict[str, Any] = dataclasses.field(default_factory=dict)

  def to_json(self) -> dict[str, Any]:
    out = {"id": self.id, "method": self.method, "success": bool(self.success),
           "plan_time_ms": round(float(self.plan_time_ms), 3)}
    if self.error is not None:
      out["error"] = self.error
    if self.states is not None:
      out["duration_s"] = round(float(self.duration_s), 6)
      out["dt"] = self.dt
      out["states"] = [[round(float(v), 7) for v in row] for row in self.states]
    out.update(self.info)
    return out


def prepare(scene: scene_lib.Scene, start: jax.Array, goal: jax.Array) -> trajopt.PlanningProblem:
  """The device-side problem: boundary states and the scene's 3-D and planar distance grids."""
  return trajopt.PlanningProblem(start, goal, scene, sdf_lib.build_sdf_grid(scene), sdf_lib.build_base_grid(scene))


class Method:
  """A planning method: `solve(problems)` maps a batch of PlanningProblems to optimiser results."""

  name: str

  def solve(self, problems: trajopt.PlanningProblem) -> tuple[trajopt.Result, trajopt.Candidate]:
    raise NotImplementedError


class ClassicalMethod(Method):
  """Geodesic routes + arm seeds + vmapped optimisation (`ptdm_jax.classical`)."""

  name = "classical"

  def __init__(self, config: classical.ClassicalConfig = classical.ClassicalConfig()):
    self.config = config
    self._solve = jax.jit(jax.vmap(classical.plan, (0, None)), static_argnums=1)

  def solve(self, problems):
    out = self._solve(problems, self.config)
    return out.result, out.candidates


METHODS: dict[str, Callable[..., Method]] = {"classical": ClassicalMethod}


def make_method(name: str, **kwargs) -> Method:
  if name not in METHODS:
    raise ValueError(f"method: unknown {name!r}; valid methods are {sorted(METHODS)}")
  return METHODS[name](**kwargs)


class Planner:
  """Plans batches of problems with one method; compiled once per (capacity bucket, batch size)."""

  def __init__(self, method: str | Method = "classical", dt: float = DT, confirm: str = "exact",
               fallback: bool = False, fallback_time: float = 2.0, **method_kwargs):
    if confirm not in ("exact", "mjx"):
      raise ValueError(f"confirm: expected 'exact' or 'mjx', got {confirm!r}")
    self.method = make_method(method, **method_kwargs) if isinstance(method, str) else method
    self.dt = dt
    self.confirm = confirm
    self._prepare = jax.jit(jax.vmap(prepare))
    self._best = jax.jit(jax.vmap(trajopt.best_trajectory))
    self._clearances = jax.jit(jax.vmap(clearance.state_clearances, (None, 0)))
    # The OMPL fallback re-plans failures on the host, then optimises its path as a single candidate.
    self.fallback = fallback and ompl_fallback.AVAILABLE
    self.fallback_time = fallback_time
    self._optimize_one = jax.jit(self._optimize_seed, static_argnums=2)

  @staticmethod
  def _optimize_seed(problem: trajopt.PlanningProblem, seed: jax.Array, config: trajopt.TrajOptConfig):
    yaw, reverse = classical.headings(seed[:, :2], problem.start[2], problem.goal[2])
    seed = seed.at[:, 2].set(yaw)
    params, candidate = trajopt.initial_guess(seed, problem, config, reverse)
    params, candidate = jax.tree.map(lambda x: x[None], (params, candidate))
    result = trajopt.optimize(problem, params, candidate, config)
    return result, trajopt.best_trajectory(result, candidate, problem)

  def _ompl_plan(self, problem: trajopt.PlanningProblem):
    """(success, trajectory) of the OMPL-seeded optimisation of one problem, or (False, None)."""
    path = ompl_fallback.plan_path(problem.scene, np.asarray(problem.start), np.asarray(problem.goal),
                                   self.fallback_time)
    if path is None:
      return False, None
    config = getattr(self.method, "config", classical.ClassicalConfig()).trajopt
    result, traj = self._optimize_one(problem, jnp.asarray(path, jnp.float32), config)
    return bool(result.success), traj

  def _collision(self, scene: scene_lib.Scene, states: np.ndarray) -> str | None:
    """Why the sampled states collide, or None if they are all clear."""
    if self.confirm == "mjx":
      scene_hit, self_hit = validate.make_referee(tuple(scene.capacity)).check(scene, states, check_limits=False)
      if np.any(scene_hit):
        return "the referee found a collision with the scene"
      return "the referee found a self-collision" if np.any(self_hit) else None
    # Pad to a power of two so trajectories of any length share a compiled check.
    padded = np.concatenate([states, np.repeat(states[-1:], (1 << (len(states) - 1).bit_length()) - len(states), 0)])
    c = jax.device_get(self._clearances(scene, jnp.asarray(padded, jnp.float32)))
    for name, value in c._asdict().items():
      if np.min(value) < 0.0:
        return f"exact check: {name} clearance {float(np.min(value)):.4f} m < 0"
    return None

  def plan(self, scenes: list[scene_lib.Scene], starts, goals, ids: list[str] | None = None) -> list[PlanOutput]:
    """Plans problems i = 0..n-1 (scene i, start i, goal i) in one batch; all scenes padded alike."""
    n = len(scenes)
    ids = [str(i) for i in range(n)] if ids is None else [str(i) for i in ids]
    starts = np.stack([robot_lib.check_state(s, "start") for s in starts]).astype(np.float32)
    goals = np.stack([robot_lib.check_state(g, "goal") for g in goals]).astype(np.float32)
    counts = np.max(np.array([s.counts() for s in scenes]), axis=0)
    capacity = scene_lib.capacity_bucket(tuple(int(c) for c in counts))
    batch = scene_lib.stack_scenes([scene_lib.pad_scene(s, capacity) for s in scenes])
    problems = jax.block_until_ready(self._prepare(batch, jnp.asarray(starts), jnp.asarray(goals)))

    begin = time.perf_counter()
    result, candidates = self.method.solve(problems)
    trajectories = jax.block_until_ready(self._best(result, candidates, problems))
    solve_time = time.perf_counter() - begin

    outputs = []
    success = np.asarray(result.success)
    for i in range(n):
      begin = time.perf_counter()
      traj = jax.tree.map(lambda x: x[i], trajectories)
      states = traj_lib.states_every(traj, self.dt) if np.isfinite(float(traj.duration)) else None
      verdict, reason = bool(success[i]), None if success[i] else "no candidate passed the optimiser's acceptance test"
      expert = self.method.name
      if not verdict and self.fallback:
        solved, fallback_traj = self._ompl_plan(jax.tree.map(lambda x: x[i], problems))
        if solved:
          traj, verdict, reason, expert = fallback_traj, True, None, "ompl"
          states = traj_lib.states_every(traj, self.dt)
      if verdict:
        reason = self._collision(scene_lib.index_scene(batch, i), states)
        verdict = reason is None
      confirm_time = time.perf_counter() - begin
      outputs.append(PlanOutput(
          id=ids[i], method=self.method.name, success=verdict,
          plan_time_ms=1e3 * (solve_time / n + confirm_time),
          duration_s=float(traj.duration) if states is not None else None,
          dt=self.dt, states=states if verdict else None,
          info={"iterations": int(np.asarray(result.iterations)[i]), "expert": expert}
          | ({} if verdict else {"failure": reason})))
    return outputs
