"""The homotopy on the passive targets (fsjf.motion.ocp_homotopy): each step aims at its
fraction of the swing, the last is the task itself, and where both converge it reaches the
same optimum as the solve from rest; its budget and bad input; how plan_two_stage uses it."""

from __future__ import annotations

import dataclasses
import math
import time

import numpy as np
import pytest
from conftest import PAPER_Q_DEG

from fsjf.coupling.partition import Partition
from fsjf.errors import FsjfError, InvalidArgumentError
from fsjf.motion.ocp import OcpTask, plan_ocp
from fsjf.motion.ocp_constraints import HardConstraints
from fsjf.motion.ocp_homotopy import HOMOTOPY_FRACTIONS, check_fractions, passive_homotopy
from fsjf.motion.ocp_two_stage import plan_two_stage
from fsjf.robot.state import make_configuration

TARGET_DEG = -30.0  # joint 1 starts at -50 deg (the paper's q0)
FRACTIONS = (0.0, 0.5, 1.0)


@pytest.fixture(scope="module")
def setup(ssrms_light):
    robot = ssrms_light
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    task = OcpTask(
        duration_s=10.0,
        knots=10,
        passive_targets_rad={1: math.radians(TARGET_DEG)},
        rest_at_end=True,
        max_iterations=200,
    )
    return robot, Partition.for_robot(robot, [1]), q0, np.zeros(robot.nv), task


@pytest.fixture(scope="module")
def homotopy(setup):
    robot, partition, q0, v0, task = setup
    return passive_homotopy(robot, partition, q0, v0, task, fractions=FRACTIONS)


def test_each_step_aims_at_its_fraction_of_the_swing_and_the_last_is_the_task(setup, homotopy):
    robot, partition, q0, v0, task = setup
    start_deg = math.degrees(q0[robot.q_index(1)])
    assert [s["fraction"] for s in homotopy.steps] == list(FRACTIONS)
    for step in homotopy.steps:
        expected = start_deg + step["fraction"] * (TARGET_DEG - start_deg)
        assert math.degrees(step["passive_targets_rad"]["1"]) == pytest.approx(expected, abs=1e-9)
    assert homotopy.steps[-1]["passive_targets_rad"]["1"] == task.passive_targets_rad[1]  # exactly
    assert homotopy.complete and homotopy.converged, homotopy.steps
    assert homotopy.plan.task.passive_targets_rad == task.passive_targets_rad
    # the plan meets the task's own terminal target (a soft cost of weight 1e6: to ~1e-3 deg)
    final_deg = math.degrees(homotopy.plan.xs[-1][robot.q_index(1)])
    assert final_deg == pytest.approx(TARGET_DEG, abs=0.01)
    assert homotopy.wall_s == pytest.approx(sum(s["wall_s"] for s in homotopy.steps))
    assert homotopy.as_dict()["iterations"] == sum(s["iterations"] for s in homotopy.steps)


def test_the_homotopy_reaches_the_optimum_of_the_solve_from_rest(setup, homotopy):
    """Two routes to one quantity: on a problem that converges from rest, the continuation
    ends at the same optimum (cost and final state)."""
    robot, partition, q0, v0, task = setup
    direct = plan_ocp(robot, partition, q0, v0, task)
    assert direct.status.converged, direct.status.message
    assert homotopy.plan.status.cost == pytest.approx(direct.status.cost, rel=1e-6)
    assert np.allclose(homotopy.plan.xs[-1], direct.xs[-1], atol=1e-6)


def test_a_spent_budget_stops_before_the_first_step(setup):
    robot, partition, q0, v0, task = setup
    out = passive_homotopy(robot, partition, q0, v0, task, deadline=time.perf_counter())
    assert out.steps == [] and out.plan is None and not out.complete and not out.converged
    assert "wall-time budget ran out before the step at 0 of the swing" in out.stopped
    assert out.as_dict()["stopped"] == out.stopped


@pytest.mark.parametrize(
    "fractions", [(), (0.5, 0.25, 1.0), (0.0, 0.5), (-0.5, 1.0), (0.0, 1.0, 1.0), (0.0, float("nan"), 1.0)]
)
def test_bad_fractions_are_refused_by_name(fractions):
    with pytest.raises(InvalidArgumentError, match="fractions"):
        check_fractions(fractions)


def test_default_fractions_are_valid_and_end_at_the_task():
    assert check_fractions(HOMOTOPY_FRACTIONS) == HOMOTOPY_FRACTIONS
    assert HOMOTOPY_FRACTIONS[-1] == 1.0


def test_a_task_without_passive_targets_or_a_bad_start_is_refused(setup):
    robot, partition, q0, v0, task = setup
    with pytest.raises(InvalidArgumentError, match="passive_targets_rad"):
        passive_homotopy(robot, partition, q0, v0, dataclasses.replace(task, passive_targets_rad={}))
    with pytest.raises(FsjfError) as err:  # a short q0: one line from the OCP's own checks
        passive_homotopy(robot, partition, q0[:5], v0, task)
    assert "\n" not in str(err.value)


HARD = HardConstraints(velocity_bound_rad_s=0.5, passive_tolerance_rad=math.radians(0.1))


def test_plan_two_stage_runs_no_homotopy_where_the_solve_from_rest_converges(setup):
    robot, partition, q0, v0, task = setup
    stages = plan_two_stage(robot, partition, q0, v0, task, HARD, hard_start="homotopy")
    assert stages.soft.status.converged
    assert stages.homotopy is None and stages.from_rest is None
    assert stages.hard_start() == {"warm_start_from": "rest"}


def test_plan_two_stage_runs_the_homotopy_where_the_solve_from_rest_does_not_converge(setup):
    robot, partition, q0, v0, task = setup
    capped = dataclasses.replace(task, max_iterations=2)  # no solve converges in 2 iterations
    stages = plan_two_stage(robot, partition, q0, v0, capped, HARD, hard_start="homotopy")
    assert not stages.from_rest.status.converged
    assert [s["fraction"] for s in stages.homotopy.steps] == list(HOMOTOPY_FRACTIONS)
    # the homotopy did not converge either, so CSQP started from the plan from rest
    assert not stages.homotopy.converged and stages.soft is stages.from_rest
    record = stages.hard_start()
    assert record["warm_start_from"] == "rest" and len(record["homotopy"]["steps"]) == len(HOMOTOPY_FRACTIONS)
    expected = stages.from_rest.status.wall_s + stages.homotopy.wall_s + stages.plan.status.wall_s
    assert stages.wall_s == pytest.approx(expected)
    never = plan_two_stage(robot, partition, q0, v0, capped, HARD)  # the default: "rest"
    assert never.homotopy is None and never.hard_start() == {"warm_start_from": "rest"}


def test_plan_two_stage_refuses_an_unknown_hard_start(setup):
    robot, partition, q0, v0, task = setup
    with pytest.raises(InvalidArgumentError, match="hard_start"):
        plan_two_stage(robot, partition, q0, v0, task, HARD, hard_start="homotopy-first")


def test_plan_two_stage_starts_csqp_from_a_converged_homotopy(setup, monkeypatch):
    """The solve from rest is made to fail (its status says not converged); the homotopy,
    solved for real, converges, and CSQP starts from its plan."""
    import fsjf.motion.ocp_two_stage as two_stage

    robot, partition, q0, v0, task = setup

    def failing_from_rest(*args, **kwargs):
        plan = plan_ocp(*args, **kwargs)
        return dataclasses.replace(plan, status=dataclasses.replace(plan.status, converged=False))

    monkeypatch.setattr(two_stage, "plan_ocp", failing_from_rest)
    stages = plan_two_stage(robot, partition, q0, v0, task, HARD, hard_start="homotopy")
    assert stages.homotopy.converged and stages.soft is stages.homotopy.plan
    assert stages.hard_start()["warm_start_from"] == "homotopy"
    assert stages.plan.status.feasible, stages.plan.status.message
    final_deg = math.degrees(stages.plan.xs[-1][robot.q_index(1)])
    assert abs(final_deg - TARGET_DEG) <= 0.05 + 1e-3  # the terminal bound: half the 0.1 deg tolerance
