"""CSQP's infeasible last iterate runs only where it is nearly feasible and its knots hold
(fsjf.scenarios.planners.ocp_near_feasible): each test that refuses it, the FDDP gains of
the one that runs, and the order in which HardPlan picks the plan that runs."""

from __future__ import annotations

import dataclasses
import math
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_Q_DEG

from fsjf.coupling.partition import Partition
from fsjf.motion.ocp import OcpTask
from fsjf.motion.ocp_constrained import FEASIBILITY_TOLERANCE
from fsjf.motion.ocp_constraints import EE_BOX_FRACTION, HardConstraints, plan_violations
from fsjf.motion.ocp_gains import riccati_gains
from fsjf.motion.ocp_two_stage import plan_two_stage
from fsjf.motion.trajectories import LinePath, QuarticSpeedProfile, Trajectory
from fsjf.robot.state import make_configuration
from fsjf.scenarios.planners.ocp_hard import HardPlan
from fsjf.scenarios.planners.ocp_near_feasible import (
    NEAR_GAP_NORM,
    NEAR_VIOLATION_FRACTION,
    NearlyFeasible,
    bound_scales,
    nearly_feasible,
    relative_violation,
)
from fsjf.sim.knot_defects import knot_defects
from fsjf.sim.replay import ee_positions

TARGET = np.array([4.0, 2.0, 3.0])
TUBE_M = 0.01
HARD = HardConstraints(
    velocity_bound_rad_s=0.5, ee_path_tolerance_m=TUBE_M, passive_tolerance_rad=math.radians(0.1)
)


@pytest.fixture(scope="module")
def feasible(ssrms_light):
    """A feasible CSQP plan of track-ee-and-regulate (joint 1 passive, 40 knots of 1 s)."""
    robot = ssrms_light
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    pin.framesForwardKinematics(robot.model, robot.data, q0)
    line = LinePath(robot.data.oMf[robot.ee_frame_id].translation.copy(), TARGET)
    trajectory = Trajectory(line, QuarticSpeedProfile(40.0, line.length))
    task = OcpTask(
        duration_s=40.0, knots=40, ee_target_m=TARGET, ee_path=lambda t: trajectory(t).position,
        passive_targets_rad={1: 0.0}, velocity_bound_rad_s=0.5, max_iterations=300,
    )  # fmt: skip
    partition = Partition.for_robot(robot, [1])
    plan = plan_two_stage(robot, partition, q0, np.zeros(robot.nv), task, HARD).plan
    assert plan.status.feasible and plan.status.gains == "csqp"  # converged: CSQP's own gains
    return robot, partition, plan


def _tighter(plan, robot, over: float):
    """HARD with the tube shrunk so that ``plan``'s ee box is broken by ``over`` x the new
    box's half-width, and ``plan`` with the violations it then has."""
    norm = plan_violations(robot, plan.xs, plan.us, plan.task, HARD)
    refs = np.vstack([plan.task.ee_references(), plan.task.ee_target_m])

    reach = np.abs(ee_positions(robot, plan.q) - refs).max()  # the largest per-axis excursion [m]
    assert norm["ee_box"] <= FEASIBILITY_TOLERANCE and reach > 0.0
    half = reach / (1.0 + over)  # reach = half (1 + over)
    hard = dataclasses.replace(HARD, ee_path_tolerance_m=half / EE_BOX_FRACTION)
    violations = plan_violations(robot, plan.xs, plan.us, plan.task, hard)
    return hard, dataclasses.replace(
        plan, status=dataclasses.replace(plan.status, violations=violations, feasible=False)
    )


def test_an_iterate_a_little_over_its_box_runs_with_fddp_gains(feasible):
    robot, partition, plan = feasible
    hard, near_plan = _tighter(plan, robot, over=0.01)
    assert relative_violation(robot, hard, near_plan, near_plan.status.violations) == pytest.approx(
        0.01, rel=1e-6
    )
    near = nearly_feasible(robot, partition, hard, near_plan)
    assert near.plan is not None and near.worst == "ee_box" and "so it runs" in near.reason
    assert near.plan.status.gains == "fddp"
    # the gains are those of an FDDP backward pass about the iterate, not CSQP's
    assert np.allclose(near.plan.K, riccati_gains(robot, partition, near_plan))
    assert not np.allclose(near.plan.K, plan.K)
    assert np.array_equal(near.plan.xs, plan.xs) and np.array_equal(near.plan.us, plan.us)
    assert near.defects.max_com_drift_m == knot_defects(robot, partition, plan).max_com_drift_m < 0.01
    record = near.as_dict()
    assert record["runs"] and record["gap_norm"] == plan.status.gap_norm


@pytest.mark.parametrize("over", [0.98 * NEAR_VIOLATION_FRACTION, 1.02 * NEAR_VIOLATION_FRACTION, 0.1])
def test_the_box_may_be_broken_by_at_most_the_near_fraction(feasible, over):
    robot, partition, plan = feasible
    hard, over_plan = _tighter(plan, robot, over=over)
    near = nearly_feasible(robot, partition, hard, over_plan)
    assert near.relative_violation == pytest.approx(over, rel=1e-6)
    if over <= NEAR_VIOLATION_FRACTION:
        assert near.plan is not None
    else:
        assert near.plan is None and near.defects is None
        assert f"breaks ee_box by {over:.3g} x its bound" in near.reason


@pytest.mark.parametrize(
    ("family", "excess"), [("joint_range", 1e-3), ("joint_rate", 1e-3), ("torque", 5e-3)]
)
def test_a_robot_limit_broken_at_all_is_refused(feasible, family, excess):
    """The joint range, the rates and the torques are the robot's limits (which the physics
    judges, and which the execution's clipping would break): there the rule is feasibility's
    own tolerance, not 5 % of the bound (5 % of half the joint range would be 9 deg)."""
    robot, partition, plan = feasible
    assert excess > FEASIBILITY_TOLERANCE and excess < 0.01 * bound_scales(robot, HARD, plan)[family]
    violations = {**plan.status.violations, family: excess}
    broken = dataclasses.replace(
        plan, status=dataclasses.replace(plan.status, violations=violations, feasible=False)
    )
    near = nearly_feasible(robot, partition, HARD, broken)
    assert near.plan is None and near.worst == family and f"breaks the robot's {family}" in near.reason


@pytest.mark.parametrize("gap", [10.0 * NEAR_GAP_NORM, float("nan")])
def test_an_iterate_with_open_gaps_is_refused(feasible, gap):
    robot, partition, plan = feasible
    gapped = dataclasses.replace(plan, status=dataclasses.replace(plan.status, gap_norm=gap, feasible=False))
    near = nearly_feasible(robot, partition, HARD, gapped)
    assert near.plan is None and "gap norm" in near.reason
    assert near.as_dict()["gap_norm"] == (None if math.isnan(gap) else gap)


def test_an_aborted_solve_is_refused(feasible):
    robot, partition, plan = feasible
    aborted = dataclasses.replace(plan, status=dataclasses.replace(plan.status, aborted="signal 6 (SIGABRT)"))
    near = nearly_feasible(robot, partition, HARD, aborted)
    assert near.plan is None and "aborted" in near.reason


def test_an_iterate_whose_knots_the_physics_does_not_follow_is_refused(feasible):
    """Every bound met and the gaps closed, but torques 30 N m off the ones its states were
    planned with: the physics leaves the knots, so it is no plan to track."""
    robot, partition, plan = feasible
    off = dataclasses.replace(
        plan, us=plan.us + 30.0, status=dataclasses.replace(plan.status, feasible=False)
    )
    assert knot_defects(robot, partition, off).coarse
    near = nearly_feasible(robot, partition, HARD, off)
    assert near.plan is None and near.defects is not None and "do not hold under the physics" in near.reason


def test_bound_scales_are_the_constraints_half_widths(feasible):
    robot, _, plan = feasible
    scales = bound_scales(robot, HARD, plan)
    assert scales["ee_box"] == pytest.approx(EE_BOX_FRACTION * TUBE_M)
    assert scales["passive_final"] == pytest.approx(HARD.terminal_fraction * math.radians(0.1))
    assert scales["joint_rate"] == 0.5 and scales["rest"] == HARD.rest_tolerance_rad_s
    assert relative_violation(robot, HARD, plan, {"ee_box": scales["ee_box"], "rest": 0.0}) == pytest.approx(
        1.0
    )


def _hard_plan(near_plan=None, tube_plan=None, feasible=False):
    stages = SimpleNamespace(plan="csqp plan")
    near = None if feasible else NearlyFeasible(near_plan, "why", 0.0, None, 0.0)
    tube = None if tube_plan is None else SimpleNamespace(plan=tube_plan)
    return HardPlan(stages, feasible, None if feasible else "failed", {}, tube, near)


@pytest.mark.parametrize(
    ("kwargs", "runs", "executed"),
    [
        ({"feasible": True}, "csqp plan", "csqp"),
        ({"near_plan": "near", "tube_plan": "tube"}, "near", "csqp-nearly-feasible"),
        ({"tube_plan": "tube"}, "tube", "csqp-widened-tube"),
        ({}, None, "soft-only"),
    ],
)
def test_the_plan_that_runs_feasible_then_nearly_feasible_then_a_wider_tube(kwargs, runs, executed):
    hard = _hard_plan(**kwargs)
    assert hard.runnable_plan == runs and hard.executed == executed
