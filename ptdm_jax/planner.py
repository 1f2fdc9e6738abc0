"""One planning API for every method: problems in, validated trajectories with timings out.

A method turns a batch of prepared problems (scene, start, goal, distance grids) into optimised
trajectories on the device; the planner then samples each at `dt` and confirms every state, either on
the exact scene geometry (`confirm="exact"`, the default: fast everywhere) or with the MJX referee
(`confirm="mjx"`: whole body against the scene and self-collision in MuJoCo's collision code), and
reports its verdict. Benchmarks always re-check plans with the MJX referee, outside the timing.

Planning time (T.P.) covers the method's device work (network, optimisation) and the confirmation,
after compilation, with `block_until_ready`. Building the scene's SDF grids (the map) is preparation and
is not counted, as in the paper, where the map is given; a learned method's point-cloud sampling is counted.
"""

from __future__ import annotations

import dataclasses
import functools
import os
import time
from typing import Any, Callable

import jax
import jax.numpy as jnp
import numpy as np

from ptdm_jax import checkpoint as checkpoint_lib
from ptdm_jax import classical
from ptdm_jax import clearance
from ptdm_jax import features
from ptdm_jax import learned
from ptdm_jax import ompl_fallback
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib
from ptdm_jax import sdf as sdf_lib
from ptdm_jax import trajectory as traj_lib
from ptdm_jax import trajopt
from ptdm_jax import validate

DT = 0.01
# A plan's 0.01 s states are confirmed in a buffer of this many (plans up to 40.96 s share one compiled program).
CONFIRM_BUFFER = 4096


@functools.partial(jax.jit, static_argnums=(1, 2))
def _states_of_rows(trajs: traj_lib.Trajectory, dt: float, num_states: int) -> jax.Array:
  """(n, num_states, 10) states every dt of n stacked trajectories, each repeating its final state past its end."""
  return jax.vmap(lambda traj: traj_lib.states_at_steps(traj, dt, num_states - 1))(trajs)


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


# Shared by every planner (and the benchmark's D.S. sweep): compiled once per batch shape, not once per planner.
prepare_batch = jax.jit(jax.vmap(prepare))


def vmap_unless_single(f: Callable, in_axes: tuple) -> Callable:
  """`jax.vmap(f, in_axes)` (each axis 0 or None), except that a batch of one calls f itself and adds the axis
  back: a single query (as T.P. is timed) then keeps real `lax.cond` branches (under vmap they become selects
  that run both) and while loops without a select per iteration."""
  if any(axis not in (0, None) for axis in in_axes):
    raise ValueError(f"in_axes: expected 0 or None each, got {in_axes}")
  batched = jax.vmap(f, in_axes)

  @functools.wraps(f)  # its name, not "call", names the compiled program (in traces and dumps)
  def call(*args):
    mapped = jax.tree.leaves([a for a, axis in zip(args, in_axes) if axis is not None])
    if any(x.ndim == 0 or x.shape[0] != 1 for x in mapped):
      return batched(*args)  # vmap itself reports mismatched or missing batch axes
    single = [a if axis is None else jax.tree.map(lambda x: x[0], a) for a, axis in zip(args, in_axes)]
    return jax.tree.map(lambda x: x[None], f(*single))

  return call


class Method:
  """A planning method: `solve(problems, attempt)` maps a batch of PlanningProblems to optimiser results.

  A method with `attempts` > 1 has other candidates to offer: the planner solves the problems that attempt 0
  failed again with attempt 1, and so on. A method of 2 `stages` splits an attempt in two: `stage=0` runs its
  optimiser's screened survivors alone, `stage=1` every candidate together, and the planner gives stage 1 only the
  problems that stage 0 failed.
  """

  name: str
  attempts: int = 1
  stages: int = 1

  @property
  def optimiser_config(self) -> trajopt.TrajOptConfig:
    """Its optimiser's settings (the acceptance test's tolerances)."""
    raise NotImplementedError

  def solve(self, problems: trajopt.PlanningProblem, attempt: int = 0,
            stage: int = 0) -> tuple[trajopt.Result, trajopt.Candidate]:
    raise NotImplementedError

  def replicate(self, sharding: jax.sharding.Sharding) -> None:
    """Keeps a copy of the method's own arrays (a network's weights) on every device of `sharding`, for
    batches split over those devices."""


class ClassicalMethod(Method):
  """Geodesic routes + arm seeds + vmapped optimisation (`ptdm_jax.classical`)."""

  name = "classical"

  def __init__(self, config: classical.ClassicalConfig = classical.ClassicalConfig()):
    self.config = config
    self._solve = jax.jit(vmap_unless_single(classical.plan, (0, None)), static_argnums=1)

  @property
  def optimiser_config(self) -> trajopt.TrajOptConfig:
    return self.config.trajopt

  def solve(self, problems, attempt=0, stage=0):
    out = self._solve(problems, self.config)
    return out.result, out.candidates


# Compiled apart from the networks, and once for every learned method: PTDM, ATDM and DDPM with the same number of
# candidates and optimiser settings share one program, the bulk of a planner's compile time.
_optimize_candidates = jax.jit(vmap_unless_single(trajopt.optimize, (0, 0, 0, None)), static_argnums=3)


# Learned methods: (sampler, encoder and diffusion mode the checkpoint must have been trained with).
LEARNED_METHODS = {"ptdm": ("ptdm", "kse", "ptdm"), "ptdm-hybrid": ("ptdm", "kse", "ptdm"),
                   "ptdm-fast": ("ptdm", "kse", "ptdm"),
                   "ptdm-pspace": ("ptdm", "pspace", "ptdm"), "ptdm-attention": ("ptdm", "attention", "ptdm"),
                   "atdm": ("atdm", "kse", "ptdm"), "ddpm": ("ddpm", "kse", "ddpm")}
# ptdm-hybrid, ours beyond the paper: PTDM's model with the classical planner's routes among its first round's
# candidates and spread-out primitives. On 1,000 held-out Mixed problems on a CPU (session 32 model), 988 solved
# against PTDM's 928, the plans as long (results/spread_s38); T.P. 1.14-1.18x PTDM's median, p95 4x lower
# (results/defaults_s39). An option given to the method overrides its own value here. Its spread, 0.75 m since session
# 46 (0.5 before): the raw samples' D.S. above the DDPM baseline's at 2-6 samples on 100 Cuboids problems, as many
# solved on 100 Cuboids and 200 Mixed, plans as long (results/spread_ds_s46, results/check_every_s46).
# ptdm-fast, ours too: ptdm-hybrid without polishing the accepted plan, for latency on a GPU: on 1,000 held-out
# Mixed problems on an H200, 41.9 ms median T.P. against the hybrid's 67.5 ms, 80 iterations against 200, 99.1 %
# solved either way, plans 7 % longer (results/gpu_h200_s47). Not faster than PTDM on a CPU
# (results/learned_parts_s47).
HYBRID_OPTIONS = {"route_seeds": True, "spread": 0.75}
METHOD_OPTIONS = {"ptdm-hybrid": HYBRID_OPTIONS, "ptdm-fast": {**HYBRID_OPTIONS, "polish": 0}}
CHECKPOINT_DIR = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "assets", "checkpoints")


def given_options(method: str, route_seeds: bool | None = None, spread: float | None = None,
                  polish: int | None = None) -> dict:
  """The options a command line gives a learned method: those not None (the rest keep the method's own, e.g.
  ptdm-hybrid's), and `spread` only where the sampler is PTDM's, since a benchmark's flags go to all its methods."""
  options = {name: value for name, value in (("route_seeds", route_seeds), ("polish", polish)) if value is not None}
  return options | ({"spread": spread} if spread is not None and LEARNED_METHODS[method][0] == "ptdm" else {})


# Network samples start near an optimum: accepting a feasible candidate once its cost falls < 5 % per check
# stops after ~80 iterations instead of 300, for plans ~7 % longer than running on (results/termination_cpu.md).
# After the first check only the best 2 of the 10 candidates run on: 0.41x the CPU solve time, plans as short
# (results/survivors_cpu_s15). The accepted plan alone then runs on for up to 200 iterations, S.R. unchanged: on 50
# CPU problems P.R. 1.24 -> 1.11 for T.P. 185 -> 234 ms with 100 (running every candidate on instead lost 3 problems
# whose accepted plans stopped passing; results/polish_cpu_s17), then 1.13 -> 1.07 for 214 -> 254 ms with 200, and
# 1.06 when the polish keeps its checked points (results/polish_cpu_s23). While no survivor passes, the next 2 by
# cost run on, until every candidate has: on 150 CPU problems S.R. 0.89 -> 0.92, the same plans and median T.P.
# where the first 2 pass, a refusal ~2 s instead of ~0.5 s (results/survivor_groups_cpu_s18). Since session 44, where
# the first 2 pass none, every candidate runs on together from its seed instead (the method's stage 1): one query
# at a time on 200 CPU problems 183 against 181 solved, as fast, the tail's iterations 2,840 -> 1,200
# (results/single_together_s44; ptdm-hybrid, 16 candidates: 198 against 199, its tail slower on the CPU); in batches
# of 16 on the CPU 122 against 119 of 128 solved, at batch 128 on an H200 1.06x the plans/s (results/batch_stages_s43,
# results/gpu_h200_s44). Since session 46 the polish stops once it gains < 1 % a check (1e-3 before): on 40 CPU
# problems a family (30 Indoor), 60 iterations fewer (median 280 -> 220, 300 -> 240, 280 -> 220 on Mixed, Cuboids,
# Indoor) for plans 0.9-1.1 % longer, the same problems solved (results/check_every_s46); on a GPU at batch 1, T.P.
# follows iterations.
LEARNED_TRAJOPT = trajopt.TrajOptConfig(converged_fraction=0.05, survivors=2, polish_iterations=200,
                                        polish_fraction=1e-2)


def shipped_checkpoint(method: str, family: str) -> str:
  """The checkpoint folder shipped in assets/ for a learned method and a scene family."""
  _, encoder, mode = LEARNED_METHODS[method]
  suffix = {"kse": "", "pspace": "-pspace", "attention": "-attention"}[encoder] + ("-ddpm" if mode == "ddpm" else "")
  return os.path.join(CHECKPOINT_DIR, family + suffix)


class LearnedMethod(Method):
  """Network samples -> pruned twice (0.5 m, 0.2 m) -> all candidates optimised in one vmapped call.

  `name` picks the sampler (ptdm: top-K primitives, 2 DDIM steps; atdm: all anchors denoised, best K kept;
  ddpm: Gaussian start, `ddpm_steps` DDIM steps, by default the checkpoint's `diffusion.ddpm_sample_steps`)
  and checks the checkpoint was trained for it.

  With `attempts` > 1, a problem none of whose candidates passes is tried again with the next `num_samples`
  primitives by probability (ATDM: the next anchors by score; DDPM: fresh noise), up to `attempts` rounds in
  all: a failure costs more time, a success as much as before.

  With `route_seeds`, the first round's candidates also include the classical planner's (every route with every
  arm seed, `classical.route_candidates`), screened with the network's: on 100 held-out Mixed problems on a CPU,
  98 solved in that round against 89 in two rounds without, the plans as long (results/hybrid_seeds_s37). Not
  the paper's method; off by default, on in `ptdm-hybrid` and `ptdm-fast`.

  With `spread` > 0 (m; PTDM's samplers), a round takes the most probable primitives whose base paths lie at least
  that far apart (mean distance) before the closer ones (`learned.spread_order`): more diverse samples, and with
  `route_seeds` 99 of 100 held-out Mixed problems on a CPU (results/spread_s38). Off by default; 0.75 in
  `ptdm-hybrid` and `ptdm-fast` (`HYBRID_OPTIONS`).

  `polish`, if given, replaces `trajopt_config.polish_iterations`; `ptdm-fast`'s own, 0, replaces it unless `polish`
  is given. Fewer iterations, longer plans.
  """

  def __init__(self, name: str = "ptdm", checkpoint: str | None = None, family: str = "cuboids",
               num_samples: int = 5, spacings: tuple[float, ...] = (0.5, 0.2), ddpm_steps: int | None = None,
               trajopt_config: trajopt.TrajOptConfig = LEARNED_TRAJOPT, seed: int = 0, attempts: int = 1,
               route_seeds: bool | None = None, spread: float | None = None, polish: int | None = None):
    sampler, encoder, mode = LEARNED_METHODS[name]
    own = METHOD_OPTIONS.get(name, {})  # None: the method's own value (ptdm-hybrid's, ptdm-fast's), else off
    route_seeds = own.get("route_seeds", False) if route_seeds is None else route_seeds
    spread = own.get("spread", 0.0) if spread is None else spread
    polish = own.get("polish", trajopt_config.polish_iterations) if polish is None else polish
    if spread < 0 or (spread and sampler != "ptdm"):
      raise ValueError(f"spread: {spread} m must be >= 0, and > 0 only for PTDM's samplers (method {name!r})")
    if not isinstance(polish, int) or polish < 0:  # a static loop length
      raise ValueError(f"polish: {polish!r} iterations must be an int >= 0")
    trajopt_config = dataclasses.replace(trajopt_config, polish_iterations=polish)
    checkpoint = checkpoint or shipped_checkpoint(name, family)
    self.name = name
    self.model, self.model_config = checkpoint_lib.load_model(
        checkpoint, {"model.encoder": encoder, "diffusion.mode": mode})
    library_size = self.model.library.paths.shape[0]
    if not 1 <= num_samples <= library_size:
      raise ValueError(f"num_samples: {num_samples} is not in 1..{library_size}")
    if attempts < 1 or (sampler != "ddpm" and attempts * num_samples > library_size):
      raise ValueError(f"attempts: {attempts} rounds of {num_samples} samples need 1 to {library_size} "
                       f"primitives; this model has {library_size}")
    self.sampler, self.num_samples, self.spacings, self.attempts = sampler, num_samples, tuple(spacings), attempts
    self.ddpm_steps = self.model_config.diffusion.ddpm_sample_steps if ddpm_steps is None else ddpm_steps
    self.config, self.key, self.route_seeds, self.spread = trajopt_config, jax.random.key(seed), route_seeds, spread
    routes = classical.ClassicalConfig()  # the candidates as `_seed_one` makes them
    num_candidates = num_samples * len(spacings) + (routes.num_base_paths * len(routes.arm_seeds) if route_seeds else 0)
    self.stages = 2 if 0 < trajopt_config.survivors < num_candidates else 1  # screened: stage 1, all together
    self._seed = jax.jit(vmap_unless_single(self._seed_one, (None, 0, None, None)))
    self._sample = jax.jit(lambda model, problems, key, n: jax.vmap(self._sample_one, (None, 0, None, None, None))(
        model, problems, key, n, 0), static_argnums=3)

  def _sample_one(self, model, problem: trajopt.PlanningProblem, key, num_samples: int, first):
    k_points, k_sample = jax.random.split(key)
    inputs = features.task_inputs(problem.scene, k_points, problem.start, problem.goal,
                                  self.model_config.num_points)
    args = (model, inputs, problem.start, problem.goal, k_sample, num_samples)
    if self.sampler == "ptdm":
      return learned.sample_ptdm(*args, num_steps=self.model_config.diffusion.sample_steps, first=first,
                                 spread=self.spread)
    if self.sampler == "atdm":
      return learned.sample_atdm(*args, num_steps=self.model_config.diffusion.sample_steps, scene=problem.scene,
                                 first=first)
    return learned.sample_ddpm(*args, num_steps=self.ddpm_steps)

  def _seed_one(self, model, problem: trajopt.PlanningProblem, key, first):
    """The optimiser's variables and candidates from the network's pruned samples."""
    paths = self._sample_one(model, problem, key, self.num_samples, first)
    seeds = jnp.concatenate([jax.vmap(learned.prune, (0, None))(paths, s) for s in self.spacings])
    seeds = seeds.at[:, 0].set(problem.start).at[:, -1].set(problem.goal)
    yaw, reverse = jax.vmap(classical.headings, (0, None, None))(seeds[..., :2], problem.start[2], problem.goal[2])
    params, candidates = jax.vmap(trajopt.initial_guess, (0, None, None, 0))(
        seeds.at[..., 2].set(yaw), problem, self.config, reverse)
    if self.route_seeds:  # in every round, so that rounds share a program; active in the first only
      route_params, routes, _, _ = classical.route_candidates(problem, classical.ClassicalConfig(trajopt=self.config))
      routes = routes.replace(active=routes.active & (first == 0))
      params, candidates = jax.tree.map(lambda a, b: jnp.concatenate([a, b]), (params, candidates),
                                        (route_params, routes))
    return params, candidates

  def solve(self, problems, attempt=0, stage=0):
    split = len(problems.start.sharding.device_set) > 1
    # A retry draws fresh noise as well (DDPM's only source of new candidates); the rank offset is traced,
    # so every attempt runs the same program.
    key = jax.random.fold_in(self.key, attempt) if attempt else self.key
    params, candidates = self._seed(self._replicated if split else self.model, problems, key,
                                    jnp.int32(attempt * self.num_samples))
    config = dataclasses.replace(self.config, survivors=0) if stage == 1 else self.config
    return _optimize_candidates(problems, params, candidates, config), candidates

  @property
  def optimiser_config(self) -> trajopt.TrajOptConfig:
    return self.config

  def replicate(self, sharding):
    self._replicated = jax.device_put(self.model, sharding)

  def sample_paths(self, problems: trajopt.PlanningProblem, num_samples: int) -> jax.Array:
    """(B, num_samples, 64, 10) the raw network paths of a batch of problems (before any optimisation)."""
    return self._sample(self.model, problems, self.key, num_samples)


class OmplMethod(Method):
  """OMPL RRT-Connect in the full 10-D state space (host, one problem at a time), seeding our optimiser."""

  name = "ompl"

  def __init__(self, time_limit: float = 2.0):
    if not ompl_fallback.AVAILABLE:
      raise ValueError("method 'ompl': the ompl Python package is not installed (pip install ompl)")
    self.time_limit = time_limit


METHODS: dict[str, Callable[..., Method]] = {"classical": ClassicalMethod, "ompl": OmplMethod,
                                             **{name: functools.partial(LearnedMethod, name)
                                                for name in LEARNED_METHODS}}


def make_method(name: str, **kwargs) -> Method:
  if name not in METHODS:
    raise ValueError(f"method: unknown {name!r}; valid methods are {sorted(METHODS)}")
  return METHODS[name](**kwargs)


@dataclasses.dataclass
class _Outcome:
  """A problem's plan so far: the last attempt's trajectory and verdict, the time and iterations of all."""

  traj: traj_lib.Trajectory | None = None
  states: np.ndarray | None = None
  verdict: bool = False
  reason: str | None = None
  time_ms: float = 0.0
  iterations: int = 0
  attempt: int = 0
  expert: str = ""  # the method that made `traj`: the planner's own or a fallback


FALLBACKS = (None, "classical", "ompl")


class Planner:
  """Plans batches of problems with one method; compiled once per (capacity bucket, batch size), and in a batch for
  the smaller batches its later work runs in (`_rounds`).

  A batch of at least `devices` problems (default: all local devices) is split over them: the problems are
  placed along a 1-D mesh and the compiler partitions the method's vmapped solve; a batch that does not
  divide evenly is padded with copies of its last problem, dropped from the outputs. Smaller batches (a
  single query, as T.P. is timed) run on one device.

  `fallback` re-plans the problems the method failed: "classical" with the classical planner, in one batch (a
  learned planner's safety net: the two fail on different problems), "ompl" with OMPL-seeded optimisation. A
  plan's `info["expert"]` names the method that made it (and `attempt`, that method's round); its time includes the
  failed rounds before. The classical fallback is a planner of its own, `backup`, compiled when first needed.

  `min_capacity` pads every scene to at least these (boxes, spheres, cylinders) slots: a benchmark gives its
  largest scene's, so that a family's problems share one compiled program whatever their sizes.
  """

  def __init__(self, method: str | Method = "classical", dt: float = DT, confirm: str = "exact",
               fallback: str | None = None, fallback_time: float = 2.0, devices: int | None = None,
               min_capacity: tuple[int, int, int] = (1, 1, 1), **method_kwargs):
    if confirm not in ("exact", "mjx"):
      raise ValueError(f"confirm: expected 'exact' or 'mjx', got {confirm!r}")
    if fallback not in FALLBACKS:
      raise ValueError(f"fallback: expected one of {FALLBACKS}, got {fallback!r}")
    if len(min_capacity) != 3 or min(min_capacity) < 1:
      raise ValueError(f"min_capacity: expected (boxes, spheres, cylinders) >= 1 each, got {min_capacity}")
    available = jax.local_device_count()
    if devices is not None and not 1 <= devices <= available:
      raise ValueError(f"devices: {devices} is not in 1..{available} (this host's devices)")
    self.method = make_method(method, **method_kwargs) if isinstance(method, str) else method
    if fallback == self.method.name:
      raise ValueError(f"fallback: {fallback!r} is the method itself; a failure would be planned again the same way")
    mesh = jax.sharding.Mesh(np.asarray(jax.local_devices()[:devices or available]), ("data",))
    self._split = jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec("data"))
    if mesh.size > 1:
      self.method.replicate(jax.sharding.NamedSharding(mesh, jax.sharding.PartitionSpec()))
    self.dt = dt
    self.confirm = confirm
    self.min_capacity = tuple(int(c) for c in min_capacity)
    self._best = jax.jit(jax.vmap(trajopt.best_trajectory))
    self._clearances = jax.jit(jax.vmap(clearance.path_clearances))
    # A classical fallback re-plans a batch's failures in one batch. The OMPL one re-plans them on the host, one at
    # a time, then optimises its path as a single candidate; without the ompl package it is left out.
    self.fallback = fallback if fallback != "ompl" or ompl_fallback.AVAILABLE else None
    self.backup = (Planner("classical", dt, confirm, devices=devices, min_capacity=min_capacity)
                   if fallback == "classical" else None)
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
    """(success, trajectory) of the OMPL-seeded optimisation of one problem, or (False, None) without a path."""
    time_limit = self.method.time_limit if isinstance(self.method, OmplMethod) else self.fallback_time
    path = ompl_fallback.plan_path(problem.scene, np.asarray(problem.start), np.asarray(problem.goal), time_limit)
    if path is None:
      return False, None
    # The classical planner's optimiser settings: a learned method's stop early, trusting seeds near an optimum.
    config = (self.method.config if isinstance(self.method, ClassicalMethod) else classical.ClassicalConfig()).trajopt
    result, traj = self._optimize_one(problem, jnp.asarray(path, jnp.float32), config)
    return bool(result.success), traj

  def _collisions(self, scenes: scene_lib.Scene, states: jax.Array, counts: np.ndarray) -> list[str | None]:
    """Why each row's first `counts` states collide, or None where they are all clear (or `counts` is 0: not
    measured); rows of stacked scenes and states (n, M, 10), M a multiple of CONFIRM_BUFFER, all measured in one
    call (exact) or one row at a time (mjx)."""
    if self.confirm == "mjx":
      referee, states = validate.make_referee(scenes.capacity), np.asarray(jax.device_get(states))
      reasons = []
      for i, count in enumerate(counts):
        scene_hit, self_hit = (referee.check(scene_lib.index_scene(scenes, i), states[i, :count], check_limits=False)
                               if count else (False, False))
        reasons.append("the referee found a collision with the scene" if np.any(scene_hit) else
                       "the referee found a self-collision" if np.any(self_hit) else None)
      return reasons
    # A row of count 0 is measured for its first state only (a while loop's first block), its result dropped.
    least = jax.device_get(self._clearances(scenes, states, np.asarray(counts, np.int32)))._asdict()
    return [next((f"exact check: {name} clearance {float(value[i]):.4f} m < 0" for name, value in least.items()
                  if value[i] < 0.0), None) if counts[i] else None for i in range(len(counts))]

  def _confirm(self, scenes: scene_lib.Scene, trajs: traj_lib.Trajectory, solved: np.ndarray):
    """[(states every dt, verdict, failure reason)] of each row of stacked scenes and host-side trajectories, all
    rows at once: the optimiser's acceptance (`solved`), then the confirmation of every state of the accepted
    (states None elsewhere). Rows not `solved` cost one state each and never set the buffer's length."""
    checked = np.asarray(solved, bool) & np.isfinite(trajs.duration)  # acceptance implies a finite duration
    durations = np.where(checked, np.asarray(trajs.duration, np.float64), 0.0)
    counts = np.where(checked, traj_lib.steps_to_end(durations, self.dt) + 1, 0)
    buffer = CONFIRM_BUFFER * max(1, -(-int(counts.max()) // CONFIRM_BUFFER))
    trajs = trajs.replace(duration=np.where(checked, durations, 1.0).astype(np.float32))  # unused rows kept finite
    states = _states_of_rows(trajs, float(self.dt), buffer)
    reasons = self._collisions(scenes, states, counts)
    states = jax.device_get(states)  # float32; only each checked row's own states are widened to float64
    return [(states[i, :counts[i]].astype(np.float64), reasons[i] is None, reasons[i]) if checked[i] else
            (None, False, "no candidate passed the optimiser's acceptance test") for i in range(len(counts))]

  def _confirm_runners_up(self, result: trajopt.Result, candidates: trajopt.Candidate,
                          problems: trajopt.PlanningProblem, scenes: scene_lib.Scene, trajectories: traj_lib.Trajectory,
                          accepted: np.ndarray, confirmed: list) -> traj_lib.Trajectory:
    """Where the chosen candidate passed the optimiser's acceptance but not the confirmation (a contact between the
    acceptance test's samples), confirms the next shortest accepted candidate instead, and so on, all such rows at
    once: a row's plan becomes the shortest candidate that passes both. Updates `confirmed` in place; returns the
    trajectories with those rows replaced."""
    feasible = np.asarray(result.assessment.feasible)  # (rows, candidates)
    duration = np.where(feasible, np.asarray(result.assessment.duration), np.inf)
    best, rows = np.asarray(result.best), np.arange(len(accepted))
    tried = np.zeros_like(feasible)
    tried[rows, best] = True
    while True:
      rejected = accepted & ~np.array([verdict for _, verdict, _ in confirmed])
      retry = rejected & np.any(feasible & ~tried, axis=1)
      if not retry.any():
        return trajectories
      pick = np.argmin(np.where(tried, np.inf, duration), axis=1)
      tried[rows[retry], pick[retry]] = True
      again = jax.device_get(self._best(result._replace(best=np.where(retry, pick, best)), candidates, problems))
      rechecked = self._confirm(scenes, again, retry)
      passed = retry & np.array([verdict for _, verdict, _ in rechecked])
      for j in np.flatnonzero(passed):
        confirmed[j] = rechecked[j]
      trajectories = jax.tree.map(lambda old, new: np.where(passed.reshape((-1,) + (1,) * (old.ndim - 1)), new, old),
                                  trajectories, again)

  def _confirm_one(self, scene: scene_lib.Scene, traj: traj_lib.Trajectory, solved: bool):
    """`_confirm` of a single problem."""
    one = lambda x: np.asarray(x)[None]
    return self._confirm(jax.tree.map(one, scene), jax.tree.map(one, traj), np.array([solved]))[0]

  def _batch_size(self, n: int) -> int:
    """The rows a batch of n problems is solved in: n, or a multiple of the devices it is split over."""
    devices = self._split.mesh.size
    return n + (-n % devices if n >= devices else 0)

  def compile_confirmation(self, scenes: list[scene_lib.Scene]) -> None:
    """Compiles the exact confirmation of a batch of `scenes`, padded as `plan` pads them, so that a timed plan
    includes no compile (~2 s on a 2-core CPU) even where every plan before it failed the optimiser and was never
    confirmed."""
    if self.confirm == "exact":
      size = self._batch_size(len(scenes))
      # The OMPL fallback confirms its plans one at a time; a batch's later work, in `_smaller_rows`.
      smaller = self._later_rows(size, self._devices(len(scenes)))
      capacity = scene_lib.common_capacity(scenes, self.min_capacity)  # the whole batch's, in fewer rows too
      for rows in {size, *smaller, *((1,) if self.fallback == "ompl" else ())}:
        batch = scene_lib.pad_and_stack((scenes + scenes[-1:] * rows)[:rows], capacity)
        self._collisions(batch, np.zeros((rows, CONFIRM_BUFFER, robot_lib.STATE_DIM), np.float32), np.ones(rows, int))

  def compile_later_work(self, scenes: list[scene_lib.Scene], starts, goals) -> None:
    """Compiles the programs of a batch's later work (`_rounds`) that planning this batch once need not have run:
    the later stage in the batch's rows, and every stage that may run in `_smaller_rows`; it plans the first
    problems to do so, its outcomes dropped."""
    size, devices = self._batch_size(len(scenes)), self._devices(len(scenes))
    stages, later_rounds = range(self.method.stages), self.method.attempts > 1
    work = [(size, stage) for stage in stages[1:]]
    for rows in self._later_rows(size, devices):  # a later stage, and with later rounds the first stage too
      work += [(rows, stage) for stage in stages if stage or later_rounds]
    if not work:
      return
    problems, batch, _ = self._stack(scenes, starts, goals)
    scratch = [_Outcome() for _ in range(size)]
    for rows, stage in work:
      self._solve_rows(problems, batch, list(range(rows)), rows, 0, stage, scratch, devices)

  def _stack(self, scenes, starts, goals) -> tuple[trajopt.PlanningProblem, scene_lib.Scene, int]:
    """(prepared problems, padded scenes, devices the batch is split over) of problems i = 0..n-1, both with the
    batch's rows (`_batch_size`)."""
    n = len(scenes)
    starts = np.stack([robot_lib.check_state(s, "start") for s in starts]).astype(np.float32)
    goals = np.stack([robot_lib.check_state(g, "goal") for g in goals]).astype(np.float32)
    batch = scene_lib.pad_and_stack(scenes, self.min_capacity)
    inputs = (batch, starts, goals)
    devices = self._devices(n)
    if devices > 1:  # padded to a multiple of the devices with copies of the last problem
      repeat_last = lambda x: jnp.concatenate([x, jnp.repeat(x[-1:], self._batch_size(n) - n, 0)])
      inputs = jax.tree.map(repeat_last, inputs)
      batch, inputs = inputs[0], jax.device_put(inputs, self._split)
    return jax.block_until_ready(prepare_batch(*inputs)), batch, devices

  def plan(self, scenes: list[scene_lib.Scene], starts, goals, ids: list[str] | None = None) -> list[PlanOutput]:
    """Plans problems i = 0..n-1 (scene i, start i, goal i) in one batch; all scenes padded alike."""
    n = len(scenes)
    ids = [str(i) for i in range(n)] if ids is None else [str(i) for i in ids]
    problems, batch, devices = self._stack(scenes, starts, goals)
    if isinstance(self.method, OmplMethod):
      return [self._plan_ompl(jax.tree.map(lambda x: x[i], problems), scene_lib.index_scene(batch, i), ids[i])
              for i in range(n)]
    outcome = [_Outcome(expert=self.method.name) for _ in range(n)]
    todo = self._rounds(problems, batch, list(range(n)), outcome, devices)
    if todo and self.backup is not None:
      failed = {i: outcome[i].reason for i in todo}
      for i in self.backup._rounds(problems, batch, todo, outcome, devices):
        outcome[i].reason = f"{failed[i]}; the classical fallback: {outcome[i].reason}"
    for i in todo if self.fallback == "ompl" else ():
      self._ompl_round(jax.device_get(jax.tree.map(lambda x: x[i], problems)), scene_lib.index_scene(batch, i),
                       outcome[i])
    return [PlanOutput(
        id=ids[i], method=self.method.name, success=o.verdict, plan_time_ms=o.time_ms,
        duration_s=float(o.traj.duration) if o.traj is not None and np.isfinite(o.traj.duration) else None,
        dt=self.dt, states=o.states if o.verdict else None,
        info={"iterations": o.iterations, "expert": o.expert, "devices": devices}
        | ({"attempt": o.attempt} if self.method.attempts > 1 else {})
        | ({} if o.verdict else {"failure": o.reason})) for i, o in enumerate(outcome)]

  def _rounds(self, problems: trajopt.PlanningProblem, batch: scene_lib.Scene, todo: list[int],
              outcome: list[_Outcome], devices: int) -> list[int]:
    """Solves problems `todo` with the method, round after round (its attempts), each round the ones still failing;
    updates their outcomes (times and iterations add up) and returns the ones that failed every round.

    A round of a 2-stage method runs its screened survivors for all its problems, then every candidate together
    for only those the first left without an accepted candidate. In a batch the later work (that, and rounds after
    the first) runs in a smaller batch where it fits (`_smaller_rows`): under a vmap every loop runs as long as its
    slowest problem, so one problem that needs it would otherwise hold the whole batch for it."""
    size, method = problems.start.shape[0], self.method
    for attempt in range(method.attempts):
      unaccepted = todo
      for stage in range(method.stages):
        rows = size if attempt == 0 and stage == 0 else self._call_rows(len(unaccepted), size, devices)
        unaccepted = self._solve_rows(problems, batch, unaccepted, rows, attempt, stage, outcome, devices)
        if not unaccepted:
          break
      todo = [i for i in todo if not outcome[i].verdict]
      if not todo:
        break
    return todo

  def _devices(self, n: int) -> int:
    """The devices a batch of n problems is split over: all of the mesh's, or one for fewer problems than that."""
    return self._split.mesh.size if n >= self._split.mesh.size else 1

  def _later_rows(self, size: int, devices: int) -> list[int]:
    """`_smaller_rows` where the method has later work in a batch (a later stage or round), else none."""
    later = self.method.stages > 1 or self.method.attempts > 1
    return self._smaller_rows(size, devices) if later else []  # none for a batch of one

  @staticmethod
  def _smaller_rows(size: int, devices: int) -> list[int]:
    """The smaller batches (rows, whole per device) a batch of `size` runs its later work in, smallest first. On a
    CPU an evaluation costs about linearly in rows, so a quarter and a sixteenth of the batch; on a GPU a loop trip
    costs about as much for a few rows as for a few dozen, so one size, an eighth, and fewer programs to compile."""
    fractions = (16, 4) if jax.default_backend() == "cpu" else (8,)
    rows = (-(-size // f) for f in fractions)
    return sorted({r + (-r % devices) for r in rows} - {size})

  def _call_rows(self, count: int, size: int, devices: int) -> int:
    """The rows to solve `count` of a batch's `size` problems in: the smallest of `_smaller_rows` they fit, else
    the batch's."""
    return next((rows for rows in self._smaller_rows(size, devices) if count <= rows), size)

  def _solve_rows(self, problems: trajopt.PlanningProblem, batch: scene_lib.Scene, todo: list[int], rows: int,
                  attempt: int, stage: int, outcome: list[_Outcome], devices: int) -> list[int]:
    """One call of the method on problems `todo` (padded to `rows` with copies of the last), confirmed; updates
    their outcomes and returns the ones the optimiser accepted no candidate for."""
    size = problems.start.shape[0]
    index = np.array(todo + todo[-1:] * (rows - len(todo)))  # repeated to a compiled shape: the same programs
    # Rows are gathered only where the call's are not the batch's (never for a single query): an eager gather
    # costs ~0.3 ms a leaf on a CPU, 3.7-6.2 ms for a Mixed scene's 14 (results/planner_parts_s44).
    gather = rows != size or todo != list(range(len(todo)))
    batch_problems = problems
    if gather:
      batch_problems = jax.tree.map(lambda x: x[index], problems)
      if devices > 1:
        batch_problems = jax.device_put(batch_problems, self._split)
    begin = time.perf_counter()
    result, candidates = self.method.solve(batch_problems, attempt, stage=stage)
    # On the host, so that the per-problem work below runs once, not on every device of a split batch.
    trajectories = jax.device_get(self._best(result, candidates, batch_problems))
    solve_ms = 1e3 * (time.perf_counter() - begin) / len(todo)
    success, iterations = np.asarray(result.success), np.asarray(result.iterations)
    routed = np.any(np.asarray(candidates.active), axis=-1)  # only the classical planner leaves candidates out
    begin = time.perf_counter()
    # (rows past len(todo) are the batch's padding: never confirmed)
    scenes = jax.tree.map(lambda x: x[index], batch) if gather else batch
    accepted = success & (np.arange(rows) < len(todo))
    confirmed = self._confirm(scenes, trajectories, accepted)
    trajectories = self._confirm_runners_up(result, candidates, batch_problems, scenes, trajectories, accepted,
                                            confirmed)
    confirm_ms = 1e3 * (time.perf_counter() - begin) / len(todo)
    # Why a problem failed the method's last call: its least bad candidate's checks (untimed; a reason only).
    last = attempt == self.method.attempts - 1 and stage == self.method.stages - 1
    explain = last and not success[:len(todo)].all()
    assessment, best = jax.device_get((result.assessment, result.best)) if explain else (None, None)
    for j, i in enumerate(todo):
      states, verdict, reason = confirmed[j]
      if not routed[j]:
        reason = "no base route from start to goal (every passage blocked for the base or the arm's fixed column)"
      elif not success[j] and assessment is not None:
        least_bad = jax.tree.map(lambda a: a[j, best[j]], assessment)
        reason = f"{reason}; the least bad candidate: {trajopt.failed_checks(least_bad, self.method.optimiser_config)}"
      o = outcome[i]
      outcome[i] = _Outcome(jax.tree.map(lambda x: x[j], trajectories), states, verdict, reason,
                            o.time_ms + solve_ms + confirm_ms, o.iterations + int(iterations[j]), attempt,
                            self.method.name)
    return [i for j, i in enumerate(todo) if not success[j]]

  def _ompl_round(self, problem: trajopt.PlanningProblem, scene: scene_lib.Scene, o: _Outcome):
    """Re-plans a failed problem with the OMPL-seeded optimiser, in place; a failure keeps both reasons."""
    begin = time.perf_counter()
    solved, traj = self._ompl_plan(problem)
    if traj is None:
      why = f"no path within {self.fallback_time:g} s"
    else:
      states, verdict, why = self._confirm_one(scene, jax.device_get(traj), solved)
      if verdict:
        o.traj, o.states, o.verdict, o.reason, o.expert = traj, states, verdict, why, "ompl"
    if not o.verdict:
      o.reason = f"{o.reason}; the OMPL fallback: {why}"
    o.time_ms += 1e3 * (time.perf_counter() - begin)

  def _plan_ompl(self, problem: trajopt.PlanningProblem, scene: scene_lib.Scene, problem_id: str) -> PlanOutput:
    """The `ompl` method on one problem: sampling-based path, our optimiser, the same confirmation."""
    begin = time.perf_counter()
    solved, traj = self._ompl_plan(problem)
    states, ok, reason = (self._confirm_one(scene, jax.device_get(traj), True) if solved
                          else (None, False, "OMPL found no path, or its optimisation failed"))
    elapsed = time.perf_counter() - begin
    return PlanOutput(id=problem_id, method="ompl", success=ok, plan_time_ms=1e3 * elapsed,
                      duration_s=float(traj.duration) if solved else None, dt=self.dt,
                      states=states if ok else None, info={"expert": "ompl"} | ({} if ok else {"failure": reason}))
