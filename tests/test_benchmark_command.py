"""The benchmark command end to end, and the capacity floor that lets it compile once per family."""

import json

import numpy as np
import pytest

from envgen import heldout, scene_io
from experiments import benchmark
from ptdm_jax import benchmarking
from ptdm_jax import planner as planner_lib
from ptdm_jax import robot as robot_lib
from ptdm_jax import scene as scene_lib

TUCKED = list(robot_lib.DDMOMA.tucked_joints)
RING = [((2.5, 1.0, 0.5), (2.0, 0.1, 1.0), 0.0), ((2.5, -1.0, 0.5), (2.0, 0.1, 1.0), 0.0),
        ((1.5, 0.0, 0.5), (0.1, 2.0, 1.0), 0.0), ((3.5, 0.0, 0.5), (0.1, 2.0, 1.0), 0.0)]
# An open room (4 boxes, bucket (4, 1, 1)) and a goal walled in (8 boxes, bucket (8, 1, 1)).
PROBLEMS = [scene_io.Problem("easy", scene_lib.make_scene(boxes=scene_lib.room_walls()),
                             np.array([-2.0, 0.5, 0.0] + TUCKED), np.array([2.0, -0.5, 0.3] + TUCKED)),
            scene_io.Problem("enclosed", scene_lib.make_scene(boxes=scene_lib.room_walls() + RING),
                             np.array([-2.5, 0.0, 0.0] + TUCKED), np.array([2.5, 0.0, 0.0] + TUCKED))]


def test_the_benchmark_command_end_to_end(tmp_path, monkeypatch, capsys):
  """Both problems planned by one compiled program (the family's capacity floor), the easy one solved and checked
  by the referee, the enclosed one refused; a method without a checkpoint skipped; the table and the plots."""
  assert scene_lib.common_capacity([PROBLEMS[0].scene]) != scene_lib.common_capacity([PROBLEMS[1].scene])
  monkeypatch.setattr(heldout, "heldout_problems", lambda family, num, seed: PROBLEMS[:num])
  buckets, warm_up = [], benchmarking.warm_up
  monkeypatch.setattr(benchmarking, "warm_up", lambda *args: buckets.append(warm_up(*args)) or buckets[-1])
  written, write_result = [], benchmarking.write_result

  def recording_write(name, payload, *args):
    written.append(payload["complete"])
    return write_result(name, payload, *args)

  monkeypatch.setattr(benchmarking, "write_result", recording_write)
  assert benchmark.main(["--families", "cuboids", "--methods", "classical,ptdm-pspace", "--num", "2",
                         "--checkpoints", str(tmp_path / "no-models"), "--out", str(tmp_path)]) == 0
  result = json.loads((tmp_path / "benchmark_cpu.json").read_text())
  assert result["num"] == 2 and result["wall_s"] > 0
  assert written == [False, True]  # after the one row planned (the skipped one is not), then the whole result
  rows = result["families"]["cuboids"]
  assert buckets == [1]  # one warm-up plan for both sizes
  classical = rows["classical"]
  assert classical["success_rate"] == 0.5 and classical["solved_by"] == {"classical": 1}
  assert classical["durations"][0] > 0 and np.isnan(classical["durations"][1])
  assert classical["plan_time_ms_median"] > 0 and classical["wall_s"] > 0 and classical["referee_s"] > 0
  assert np.median(classical["plan_times_ms"]) == pytest.approx(classical["plan_time_ms_median"])
  assert len(classical["iterations"]) == 2 and classical["iterations"][0] > 0
  assert list(classical["failures"]) == ["enclosed"] and "no base route" in classical["failures"]["enclosed"]
  assert "not a folder" in rows["ptdm-pspace"]["skipped"]
  assert "cuboids classical: 1 failed: 1 no base route from start to goal" in capsys.readouterr().out
  for plot in ("samples", "encoders"):
    assert (tmp_path / f"benchmark_cpu_{plot}.png").stat().st_size > 0


def test_a_plan_the_referee_refuses_is_a_failure_with_the_referees_reason():
  """A plan the planner calls a success, straight through the ring of walls: the row counts it failed, and says
  that the referee refused it."""
  problem = PROBLEMS[1]
  states = np.linspace(problem.start, problem.goal, 101)
  through = planner_lib.PlanOutput(id=problem.id, method="classical", success=True, plan_time_ms=1.0, duration_s=1.0,
                                   states=states)
  row = benchmark.row_of([problem], [through], (1, 1, 1))
  assert row["success_rate"] == 0.0 and row["failures"] == {"enclosed": benchmark.REFEREE_REFUSAL}


def test_failures_are_counted_by_the_first_clause_of_their_reasons(capsys):
  rows = {"ptdm": {"failures": {"a": "no candidate passed; the least bad candidate: x", "b": benchmark.REFEREE_REFUSAL,
                                "c": "no candidate passed; the least bad candidate: y"}},
          "classical": {"failures": {}}, "atdm": {"skipped": "no model"}}
  benchmark.print_failures({"families": {"mixed": rows}})
  assert capsys.readouterr().out == f"mixed ptdm: 3 failed: 2 no candidate passed; 1 {benchmark.REFEREE_REFUSAL}\n"


def test_a_bad_capacity_floor_is_refused():
  with pytest.raises(ValueError, match="min_capacity"):
    planner_lib.Planner("classical", min_capacity=(0, 1, 1))
  with pytest.raises(ValueError, match="min_capacity"):
    planner_lib.Planner("classical", min_capacity=(8, 1))


def test_families_share_a_capacity_only_where_it_costs_few_slots():
  capacities = {"cuboids": (64, 1, 1), "mixed": (16, 16, 32), "indoor": (64, 4, 8)}
  assert benchmark.shared_capacities(capacities, 16) == {"cuboids": (64, 4, 8), "mixed": (16, 16, 32),
                                                         "indoor": (64, 4, 8)}
  assert benchmark.shared_capacities(capacities, 9) == capacities  # Indoor's is 10 slots more than Cuboids'
  assert benchmark.shared_capacities(capacities, 0) == capacities
