"""Learned methods through the planner API: easy problems solved, impossible ones refused, batch ==
single, and clear errors for wrong checkpoints. Models are the tiny smoke runs of conftest."""

import dataclasses

import jax
import numpy as np
import pytest

from ptdm_jax import clearance, ompl_fallback
from ptdm_jax import planner as planner_lib
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib
from ptdm_jax import trajopt

CAPACITY = (8, 1, 1)
TUCKED = list(robot_lib.DDMOMA.tucked_joints)
RING = [((2.5, 1.0, 0.5), (2.0, 0.1, 1.0), 0.0), ((2.5, -1.0, 0.5), (2.0, 0.1, 1.0), 0.0),
        ((1.5, 0.0, 0.5), (0.1, 2.0, 1.0), 0.0), ((3.5, 0.0, 0.5), (0.1, 2.0, 1.0), 0.0)]


def _scene(boxes):
  return scene_lib.make_scene(boxes=scene_lib.room_walls() + boxes, capacity=CAPACITY)


EASY = (_scene([]), [-2.0, 0.5, 0.0] + TUCKED, [2.0, -0.5, 0.3] + TUCKED)
ENCLOSED = (_scene(RING), [-2.5, 0.0, 0.0] + TUCKED, [2.5, 0.0, 0.0] + TUCKED)


def _plan(planner, problems):
  return planner.plan([p[0] for p in problems], [p[1] for p in problems], [p[2] for p in problems])


# The optimiser's full-descent defaults rather than planner.LEARNED_TRAJOPT's mid-descent acceptance, so that
# stopping one check apart (batched and single arithmetic differ in the last bits) barely moves the plan. The
# baselines use them too: with as many samples, all three methods share one compiled optimiser.
FULL_DESCENT = trajopt.TrajOptConfig()


@pytest.fixture(scope="module")
def ptdm_planner(smoke_run):
  return planner_lib.Planner("ptdm", checkpoint=smoke_run[1], num_samples=3, trajopt_config=FULL_DESCENT)


def _check_plan(out, scene):
  assert out.success, out.info
  states = np.asarray(out.states)
  np.testing.assert_allclose(states[-1, :2], EASY[2][:2], atol=0.011)
  clear = jax.vmap(lambda s: clearance.state_clearances(scene, s))(states.astype(np.float32))
  assert all(float(np.min(v)) >= 0.0 for v in clear)


def test_ptdm_solves_easy_refuses_impossible_and_batch_equals_single(ptdm_planner):
  easy, enclosed = _plan(ptdm_planner, [EASY, ENCLOSED])
  _check_plan(easy, EASY[0])
  assert not enclosed.success and enclosed.states is None
  (alone,) = _plan(ptdm_planner, [EASY])
  assert alone.success
  # Seen on CI's CPU: 240 vs 260 iterations, 6.170 vs 6.176 s (0.1 %); the bound is the classical planner's.
  np.testing.assert_allclose(alone.duration_s, easy.duration_s, rtol=0.01)


def test_a_failure_names_the_checks_of_its_least_bad_candidate(ptdm_planner):
  """A refused plan's reason ends with the checks that its last call's least bad candidate fails: the same call,
  made here by hand (the batch of the test above, so its compiled programs serve)."""
  _, enclosed = _plan(ptdm_planner, [EASY, ENCLOSED])
  method = ptdm_planner.method
  problems, _, _ = ptdm_planner._stack(*zip(EASY, ENCLOSED))
  result, candidates = method.solve(problems, method.attempts - 1, stage=method.stages - 1)
  assert not bool(result.success[1])
  least_bad = jax.tree.map(lambda a: np.asarray(a)[1, int(result.best[1])], result.assessment)
  checks = trajopt.failed_checks(least_bad, method.optimiser_config)
  assert checks != "no failed check"
  assert enclosed.info["failure"] == ("no candidate passed the optimiser's acceptance test; the least bad candidate: "
                                      + checks)


def test_a_failed_round_is_retried_with_the_next_primitives(ptdm_planner, smoke_run, monkeypatch):
  """Round 0 made to fail: round 1 seeds from other primitives, solves the easy problem and refuses the
  enclosed one, with the time and iterations of both rounds counted."""
  method, solve, rounds = ptdm_planner.method, ptdm_planner.method.solve, []

  def first_round_fails(problems, attempt=0, stage=0):
    result, candidates = solve(problems, attempt, stage)
    params = np.concatenate([np.ravel(x) for x in jax.tree.leaves(result.params)])
    rounds.append((attempt, params, np.asarray(result.iterations)))
    return (result._replace(success=result.success & (attempt > 0)), candidates)

  explained, failed_checks = [], trajopt.failed_checks
  monkeypatch.setattr(trajopt, "failed_checks", lambda *args: explained.append(args) or failed_checks(*args))
  monkeypatch.setattr(method, "attempts", 2)
  monkeypatch.setattr(method, "solve", first_round_fails)
  easy, enclosed = _plan(ptdm_planner, [EASY, ENCLOSED])
  assert [r[0] for r in rounds] == [0, 1]
  assert len(explained) == 1  # the enclosed problem's last round alone says why it failed
  assert np.max(np.abs(rounds[0][1] - rounds[1][1])) > 1e-2  # other primitives, other plans
  _check_plan(easy, EASY[0])
  assert easy.info["attempt"] == 1 and easy.info["iterations"] == rounds[0][2][0] + rounds[1][2][0]
  assert not enclosed.success and enclosed.info["attempt"] == 1
  with pytest.raises(ValueError, match="attempts"):  # 2 rounds of 5 need 10 of the smoke model's 8 primitives
    planner_lib.LearnedMethod("ptdm", checkpoint=smoke_run[1], num_samples=5, attempts=2)


def test_route_seeds_join_the_first_round(smoke_run, monkeypatch):
  """ptdm-hybrid (PTDM with `route_seeds` and `spread`; ptdm-fast the same without polishing): the classical
  planner's 3 routes x 2 arm seeds follow the network's 3 x 2 candidates, active where a route exists and in the
  first round only; the easy problem is solved and the enclosed one refused."""
  planner = planner_lib.Planner("ptdm-hybrid", checkpoint=smoke_run[1], num_samples=3, attempts=2,
                                trajopt_config=FULL_DESCENT)
  method, solve, rounds = planner.method, planner.method.solve, []
  assert (method.route_seeds, method.spread) == (True, planner_lib.HYBRID_OPTIONS["spread"])
  alone = planner_lib.LearnedMethod("ptdm-hybrid", checkpoint=smoke_run[1], num_samples=3, spread=0.0)
  assert (alone.route_seeds, alone.spread) == (True, 0.0)  # built directly too; an option given overrides its own
  # The command lines' flags: only those given, spread only to PTDM's samplers (a benchmark's go to all methods).
  assert planner_lib.given_options("ptdm-hybrid") == {}
  assert planner_lib.given_options("ptdm-hybrid", False, 0.0) == {"route_seeds": False, "spread": 0.0}
  assert planner_lib.given_options("atdm", True, 0.5) == {"route_seeds": True}
  # ptdm-fast: ptdm-hybrid's options without the polish; `polish` given replaces any method's own.
  fast = planner_lib.LearnedMethod("ptdm-fast", checkpoint=smoke_run[1], num_samples=3)
  hybrid_spread = planner_lib.HYBRID_OPTIONS["spread"]
  assert (fast.route_seeds, fast.spread, fast.config.polish_iterations) == (True, hybrid_spread, 0)
  assert planner_lib.LearnedMethod("ptdm", checkpoint=smoke_run[1], num_samples=3,
                                   polish=40).config.polish_iterations == 40
  assert planner_lib.given_options("atdm", polish=0) == {"polish": 0}
  with pytest.raises(ValueError, match="polish"):
    planner_lib.LearnedMethod("ptdm", checkpoint=smoke_run[1], num_samples=3, polish=-1)

  def recorded(problems, attempt=0, stage=0):
    result, candidates = solve(problems, attempt, stage)
    rounds.append((attempt, np.asarray(candidates.active)))
    return result, candidates

  monkeypatch.setattr(method, "solve", recorded)
  easy, enclosed = _plan(planner, [EASY, ENCLOSED])
  _check_plan(easy, EASY[0])
  assert easy.info["attempt"] == 0 and not enclosed.success and enclosed.info["attempt"] == 1
  (first, active), (second, later) = rounds
  # the second round in a batch of one row: only the enclosed problem is left
  assert (first, second) == (0, 1) and active.shape == (2, 12) and later.shape == (1, 12)
  assert active[0, 6:].all() and not active[1, 6:].any()  # the enclosed goal has no base route
  assert active[:, :6].all() and not later[:, 6:].any()


def test_a_round_runs_every_candidate_together_only_where_its_survivors_fail(smoke_run, monkeypatch):
  """A round's screened survivors run for every problem, and every candidate together only for the problem they
  left without a plan: in a batch, in a batch of one row, compiled beforehand by `compile_later_work`; the plans
  and iterations are those of one problem at a time, which takes the same two stages."""
  config = dataclasses.replace(FULL_DESCENT, survivors=2)  # 3 x 2 candidates, 2 survivors
  planner = planner_lib.Planner("ptdm", checkpoint=smoke_run[1], num_samples=3, trajopt_config=config,
                                min_capacity=CAPACITY)  # the easy scene padded as the enclosed one: the same programs
  method, solve, calls = planner.method, planner.method.solve, []
  assert method.stages == 2
  _plan(planner, [EASY, EASY])  # a warm-up whose problems need no second stage
  planner.compile_later_work(*zip(EASY, EASY))
  compiled = planner_lib._optimize_candidates._cache_size()

  def recorded(problems, attempt=0, stage=0):
    result, candidates = solve(problems, attempt, stage)
    calls.append((stage, problems.start.shape[0], np.asarray(result.iterations)))
    return result, candidates

  monkeypatch.setattr(method, "solve", recorded)
  easy, enclosed = _plan(planner, [EASY, ENCLOSED])
  assert planner_lib._optimize_candidates._cache_size() == compiled
  assert [c[:2] for c in calls] == [(0, 2), (1, 1)]
  assert enclosed.info["iterations"] == calls[0][2][1] + calls[1][2][0]
  (easy_alone,), (enclosed_alone,) = _plan(planner, [EASY]), _plan(planner, [ENCLOSED])
  assert [c[:2] for c in calls[2:]] == [(0, 1), (0, 1), (1, 1)]
  _check_plan(easy, EASY[0])
  np.testing.assert_allclose(easy_alone.duration_s, easy.duration_s, rtol=0.01)
  assert not enclosed.success and not enclosed_alone.success
  # the same two stages either way: the screen and survivors, then all together from the seeds
  assert enclosed.info["iterations"] == enclosed_alone.info["iterations"] > config.max_iterations


def _every_round_fails(method, monkeypatch):
  """The method, its every round's verdict made a failure (its plans are still made)."""
  solve = method.solve

  def every_round_fails(problems, attempt=0, stage=0):
    result, candidates = solve(problems, attempt, stage)
    return result._replace(success=result.success & False), candidates

  monkeypatch.setattr(method, "solve", every_round_fails)
  return method


def test_a_failed_plan_is_replanned_by_the_classical_fallback(ptdm_planner, monkeypatch):
  """Every PTDM round made to fail: the classical fallback solves the easy problem and refuses the enclosed
  one, whose failure gives both reasons."""
  method = _every_round_fails(ptdm_planner.method, monkeypatch)
  planner = planner_lib.Planner(method, fallback="classical")
  easy, enclosed = _plan(planner, [EASY, ENCLOSED])
  _check_plan(easy, EASY[0])
  assert easy.method == "ptdm" and easy.info["expert"] == "classical"
  assert not enclosed.success and enclosed.states is None
  why = enclosed.info["failure"]
  assert why.startswith("no candidate passed the optimiser's acceptance test; the least bad candidate: ")
  assert why.endswith("; the classical fallback: no base route from start to goal (every passage blocked for the "
                      "base or the arm's fixed column)")
  with pytest.raises(ValueError, match="is the method itself"):
    planner_lib.Planner("classical", fallback="classical")
  with pytest.raises(ValueError, match="fallback: expected one of"):
    planner_lib.Planner("classical", fallback=True)


@pytest.mark.skipif(not ompl_fallback.AVAILABLE, reason="OMPL is not installed")
def test_a_failed_plan_is_replanned_by_the_ompl_fallback(ptdm_planner, monkeypatch):
  """After a learned method, the OMPL fallback optimises its path with the classical planner's settings."""
  method = _every_round_fails(ptdm_planner.method, monkeypatch)
  # (a time limit well above what this easy problem needs: a loaded 2-core machine once ran out of the default 2 s)
  (easy,) = _plan(planner_lib.Planner(method, fallback="ompl", fallback_time=20.0), [EASY])
  _check_plan(easy, EASY[0])
  assert easy.method == "ptdm" and easy.info["expert"] == "ompl"


@pytest.mark.parametrize("method", ["atdm", "ddpm"])
def test_baselines_solve_an_easy_problem(method, smoke_run, smoke_ddpm_dir):
  checkpoint = smoke_ddpm_dir if method == "ddpm" else smoke_run[1]
  planner = planner_lib.Planner(method, checkpoint=checkpoint, num_samples=3, ddpm_steps=5, trajopt_config=FULL_DESCENT)
  easy, enclosed = _plan(planner, [EASY, ENCLOSED])
  _check_plan(easy, EASY[0])
  assert not enclosed.success


# ATDM is left out: it denoises every anchor whatever the count and keeps the best by score, so its first n are the
# n-sample draw by construction.
@pytest.mark.parametrize("method", ["ptdm", "ddpm"])
def test_fewer_samples_are_the_first_of_more(method, smoke_run, smoke_ddpm_dir):
  # The benchmark's D.S. sweep draws the most samples once and reads the first n of them as the n-sample draw:
  # PTDM takes its primitives' ranks in order, and JAX's noise along the sample axis does not depend on how many
  # samples are drawn.
  checkpoint = smoke_ddpm_dir if method == "ddpm" else smoke_run[1]
  sampler = planner_lib.LearnedMethod(method, checkpoint=checkpoint, ddpm_steps=5)
  scene, start, goal = ENCLOSED
  problems = jax.vmap(planner_lib.prepare)(scene_lib.pad_and_stack([scene, EASY[0]]),
                                           np.float32([start, EASY[1]]), np.float32([goal, EASY[2]]))
  more, fewer = sampler.sample_paths(problems, 4), sampler.sample_paths(problems, 2)
  assert more.shape == (2, 4, 64, 10)
  np.testing.assert_array_equal(more[:, :2], fewer)


def test_wrong_checkpoints_give_clear_errors(smoke_run, tmp_path):
  with pytest.raises(ValueError, match="not a folder"):
    planner_lib.Planner("ptdm", checkpoint=str(tmp_path / "nowhere"))
  with pytest.raises(ValueError, match="diffusion.mode"):
    planner_lib.Planner("ddpm", checkpoint=smoke_run[1])
  with pytest.raises(ValueError, match="model.encoder"):
    planner_lib.Planner("ptdm-pspace", checkpoint=smoke_run[1])
  with pytest.raises(ValueError, match="num_samples"):
    planner_lib.Planner("ptdm", checkpoint=smoke_run[1], num_samples=99)
  (tmp_path / "empty").mkdir()
  with pytest.raises(ValueError, match="config.json"):
    planner_lib.Planner("ptdm", checkpoint=str(tmp_path / "empty"))
