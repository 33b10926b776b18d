"""``planner = "auto"``: exact where the first-order relation holds and its plan stays inside
every joint's range, else ocp; each choice with its reason.  The expected choice is
recomputed here from the physics (momentum conservation, the plan's joint excursions)."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pytest

from fsjf.coupling.first_order import first_order_coupling
from fsjf.coupling.partition import Partition
from fsjf.motion.first_order_planner import plan_first_order
from fsjf.scenarios.planner_choice import choose_planner, plan_leaves_joint_range
from fsjf.scenarios.runner import initial_configuration, scenario_robot
from fsjf.scenarios.spec import load_scenario
from fsjf.scenarios.task_reference import build_task


def _setup(scenario):
    robot = scenario_robot(scenario)
    return robot, Partition.for_robot(robot, scenario.passive), initial_configuration(robot, scenario)


def _regulate(passive: tuple[int, ...]):
    s = load_scenario("regulate-passive")
    return dataclasses.replace(
        s, passive=passive, plan={**s.plan, "passive_target_deg": (-30.0,) * len(passive)}
    )


def _exact_plan_extremes_deg(robot, partition, scenario, q0):
    """(lowest, highest) planned angle per joint [deg] and the limits [deg], independently."""
    rows, velocity, _, _ = build_task(robot, partition, scenario, q0)
    plan = plan_first_order(
        robot, partition, q0, rows, velocity, scenario.duration_s, form="exact",
        steps=scenario.plan["steps"], damping=scenario.plan["damping"],
    )  # fmt: skip
    cols = [robot.q_index(j) for j in robot.joint_numbers]
    q = np.degrees(plan.q[:, cols])
    limits = np.degrees(np.column_stack([robot.limits.lower_rad, robot.limits.upper_rad]))
    return q.min(axis=0), q.max(axis=0), limits


@pytest.mark.parametrize(
    "scenario",
    [_regulate((1,)), _regulate((7,)), load_scenario("regulate-fixed-attitude"), load_scenario("track-ee")],
    ids=["regulate-1", "regulate-7", "regulate-fixed-attitude", "track-ee"],
)
def test_auto_picks_exact_only_where_its_plan_conserves_and_stays_in_range(scenario):
    robot, partition, q0 = _setup(scenario)
    assert first_order_coupling(robot, partition, q0, "exact").exists  # joints 1 and 7 conserve
    low, high, limits = _exact_plan_extremes_deg(robot, partition, scenario, q0)
    outside = [
        j
        for j, lo, hi, (a, b) in zip(robot.joint_numbers, low, high, limits, strict=True)
        if lo < a or hi > b
    ]
    picked, why = choose_planner(robot, partition, scenario, q0)
    if outside:
        first = outside[0]
        assert f"joint {first} to" in why and "outside its range" in why
        # the OCP does not cost the ee orientation: a task with orientation rows keeps exact
        orientation = "ee_angular" in scenario.plan["rows"]
        assert picked == ("exact" if orientation else "ocp")
        assert ("does not cost the ee orientation" in why) == orientation
    else:
        assert picked == "exact" and "stays inside every joint's range" in why


def test_the_choice_covers_both_outcomes():
    """The cases above are not all one kind: joint 1 alone stays in range, joint 7 and
    track-ee do not (track-ee keeps exact for its orientation rows)."""
    inside = _regulate((1,))
    robot, partition, q0 = _setup(inside)
    assert choose_planner(robot, partition, inside, q0)[0] == "exact"
    for scenario, picked in ((_regulate((7,)), "ocp"), (load_scenario("track-ee"), "exact")):
        robot, partition, q0 = _setup(scenario)
        low, high, _ = _exact_plan_extremes_deg(robot, partition, scenario, q0)
        assert high.max() > 180.0 or low.min() < -180.0  # the known excursion (README)
        choice, why = choose_planner(robot, partition, scenario, q0)
        assert choice == picked and "outside its range" in why


def test_other_reasons_and_the_switch_that_skips_the_limit_check():
    s = load_scenario("regulate-passive")  # joints 1 and 4: joint 4 does not conserve
    robot, partition, q0 = _setup(s)
    picked, why = choose_planner(robot, partition, s, q0)
    assert picked == "ocp" and "no exact first-order plan" in why
    s = load_scenario("pd-regulate")
    robot, partition, q0 = _setup(s)
    assert choose_planner(robot, partition, s, q0)[0] == "exact"
    s = load_scenario("regulate-fixed-attitude")
    robot, partition, q0 = _setup(s)
    assert choose_planner(robot, partition, s, q0, tau_max=0.5)[0] == "ocp"
    assert "torque bound" in choose_planner(robot, partition, s, q0, tau_max=0.5)[1]
    picked, why = choose_planner(robot, partition, s, q0, check_limits=False)
    assert picked == "exact" and "range" not in why


def test_plan_leaves_joint_range_names_the_joint_and_its_angle():
    s = _regulate((1,))
    robot, _, q0 = _setup(s)
    q = np.tile(q0, (3, 1))
    assert plan_leaves_joint_range(robot, SimpleNamespace(q=q)) is None
    q[1, robot.q_index(3)] = math.radians(190.0)
    why = plan_leaves_joint_range(robot, SimpleNamespace(q=q))
    assert why.startswith("the exact first-order plan takes joint 3 to 190.0 deg") and "[-180, 180]" in why


def test_auto_plans_the_exact_plan_once(monkeypatch):
    """``auto`` makes the exact plan to check the joint ranges; the run replays that same plan
    instead of planning again (one call of the planner, and the replayed plan is it)."""
    import fsjf.scenarios.task_reference as task_reference
    from fsjf.scenarios.runner import run_scenario

    made = []
    real = task_reference.plan_first_order

    def counting(*args, **kwargs):
        made.append(real(*args, **kwargs))
        return made[-1]

    monkeypatch.setattr(task_reference, "plan_first_order", counting)
    scenario = dataclasses.replace(
        _regulate((1,)), duration_s=4.0, plan={**_regulate((1,)).plan, "steps": 40}
    )
    run = run_scenario(scenario, "auto")
    assert run.planner == "exact" and len(made) == 1 and run.plan is made[0]
