"""What bounds a scenario's task for any planner (fsjf.scenarios.planners.task_reference.task_bounds)."""

from __future__ import annotations

from fsjf.coupling.partition import Partition
from fsjf.scenarios.joint_inputs import initial_configuration, with_overrides
from fsjf.scenarios.planners.task_reference import build_task, task_bounds
from fsjf.scenarios.runner import scenario_robot
from fsjf.scenarios.spec import as_scenario


def _bounds(name: str, joint: int, max_wall_s=None):
    scenario = as_scenario(name)
    robot = scenario_robot(scenario)
    scenario = with_overrides(scenario, robot, passive=[joint])
    partition = Partition.for_robot(robot, scenario.passive)
    q0 = initial_configuration(robot, scenario)
    _, _, passive_ref, trajectory = build_task(robot, partition, scenario, q0)
    return task_bounds(robot, partition, scenario, q0, trajectory, passive_ref, {"max_wall_s": max_wall_s})


def test_track_ee_with_joint_7_free_carries_the_spin_bound_and_the_singular_task():
    records, warnings = _bounds("track-ee", 7)
    assert set(records) == {"spin_bound", "exact_tracking"}
    exact = records["exact_tracking"]
    assert exact["structural"] and exact["redundancy"] == 0
    assert not exact["rules_out_exact_tracking_in_range"]  # a rank loss, not a proof: no warning
    assert warnings == [warnings[0]] and "keeps the ee's spin" in warnings[0]


def test_a_task_with_redundancy_carries_nothing():
    """regulate-passive: one passive row on six active joints; no ee orientation reference."""
    assert _bounds("regulate-passive", 2) == ({}, [])


def test_without_time_left_of_the_run_only_the_ranks_are_checked():
    """The structural check needs no integration, so it does not depend on the budget."""
    assert _bounds("track-ee", 6, max_wall_s=0.5)[0]["exact_tracking"]["structural"]
    records, warnings = _bounds("track-ee", 2, max_wall_s=0.5)
    exact = records["exact_tracking"]
    assert exact["unique"] and exact["stop"] == "budget" and exact["t_stop_s"] == 0.0 and warnings == []
