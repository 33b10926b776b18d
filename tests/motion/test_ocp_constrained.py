"""CSQP with hard constraints on track-ee-and-regulate (joint 1 passive, 20 knots, a +-175 deg
range that the soft plan breaks): the constraints hold at every knot of the plan, and the
plan executed on fsjf's zero-torque physics stays inside the range and meets the targets."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_Q_DEG

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.ocp import OcpTask
from fsjf.motion.ocp_constrained import (
    FEASIBILITY_TOLERANCE,
    CsqpOptions,
    CsqpStatus,
    plan_ocp_constrained,
)
from fsjf.motion.ocp_constraints import HardConstraints
from fsjf.motion.ocp_two_stage import plan_two_stage
from fsjf.motion.trajectories import LinePath, QuarticSpeedProfile, Trajectory
from fsjf.robot.state import make_configuration
from fsjf.sim.ocp_execution import execute_ocp
from fsjf.sim.replay import ee_positions

TARGET = np.array([4.0, 2.0, 3.0])
RANGE_DEG = 175.0  # joint 6 starts at 170 deg; the soft plan takes it to 179 deg
TUBE_M = 0.01
#: 2 s knots keep the test fast; at 30 knots with this range CSQP did not converge (KKT 2e4,
#: QP iterations at their cap): a hard case, not this test's subject
KNOTS = 20
PASSIVE_TOL_RAD = math.radians(0.1)
HARD = HardConstraints(
    position_lower_rad=-math.radians(RANGE_DEG),
    position_upper_rad=math.radians(RANGE_DEG),
    velocity_bound_rad_s=0.5,
    ee_path_tolerance_m=TUBE_M,
    passive_tolerance_rad=PASSIVE_TOL_RAD,
)


@pytest.fixture(scope="module")
def solved(ssrms_light):
    robot = ssrms_light
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    pin.framesForwardKinematics(robot.model, robot.data, q0)
    p0 = robot.data.oMf[robot.ee_frame_id].translation.copy()
    line = LinePath(p0, TARGET)
    trajectory = Trajectory(line, QuarticSpeedProfile(40.0, line.length))
    task = OcpTask(
        duration_s=40.0,
        knots=KNOTS,
        ee_target_m=TARGET,
        ee_path=lambda t: trajectory(t).position,
        passive_targets_rad={1: 0.0},
        position_bound_rad=math.radians(179.0),
        use_robot_limits=True,
        velocity_bound_rad_s=0.5,
        max_iterations=300,
    )
    partition = Partition.for_robot(robot, [1])
    result = plan_two_stage(robot, partition, q0, np.zeros(robot.nv), task, HARD)
    return robot, partition, q0, task, result


def _joints(robot, q):
    return np.degrees(q[:, [robot.q_index(j) for j in robot.joint_numbers]])


def test_constraints_hold_at_every_knot_where_the_soft_plan_breaks_them(solved):
    robot, partition, q0, task, result = solved
    plan, soft = result.plan, result.soft
    assert isinstance(plan.status, CsqpStatus)
    assert plan.status.converged and plan.status.feasible, plan.status.message
    assert max(v for k, v in plan.status.violations.items() if k != "ee_path_norm_m") <= FEASIBILITY_TOLERANCE
    # the soft plan leaves the range and the tube, so the constraints do work here
    assert np.abs(_joints(robot, soft.q)).max() > RANGE_DEG
    refs = np.vstack([task.ee_references(), TARGET])
    assert np.abs(ee_positions(robot, soft.q) - refs).max() > 0.55 * TUBE_M
    # by forward kinematics, at every knot of the CSQP plan
    bound = RANGE_DEG - 0.1 + 1e-4
    assert np.abs(_joints(robot, plan.q)).max() <= bound
    rates = plan.v[:, [robot.v_index(j) for j in robot.joint_numbers]]
    assert np.abs(rates).max() <= 0.5 + 1e-5
    assert np.abs(ee_positions(robot, plan.q) - refs).max() <= 0.55 * TUBE_M + 1e-5
    # ADMM meets a bound to about its eps_abs (2e-6): what "feasible" allows
    assert abs(plan.q[-1, robot.q_index(1)]) <= 0.5 * PASSIVE_TOL_RAD + FEASIBILITY_TOLERANCE
    assert np.abs(rates[-1]).max() <= HARD.rest_tolerance_rad_s + FEASIBILITY_TOLERANCE


def test_executed_plan_stays_in_range_and_meets_the_targets(solved):
    robot, partition, q0, task, result = solved
    t_eval = np.linspace(0.0, task.duration_s, 401)
    run = execute_ocp(robot, partition, result.plan, t_eval=t_eval)
    assert run.success, run.message
    assert np.abs(_joints(robot, run.q)).max() < RANGE_DEG  # the margin absorbs the drift
    assert abs(math.degrees(run.q[-1, robot.q_index(1)])) < 0.1
    ee = ee_positions(robot, run.q)
    assert np.linalg.norm(ee[-1] - TARGET) < 0.01
    at_knots = np.isin(np.round(run.t, 9), np.round(task.times, 9))
    refs = np.array([task.ee_path(float(t)) for t in run.t[at_knots]])
    # the plan's box (0.55 x the tube per axis) holds 0.953 cm in norm; 2 s knots let the
    # execution drift about 0.5 mm from the plan (measured 1.005 cm at worst), hence the 10 %
    # (at 50 knots the drift is smaller: 0.957 cm over the whole run, scripts/bench_csqp.py)
    assert np.linalg.norm(ee[at_knots] - refs, axis=1).max() < 1.1 * TUBE_M
    assert np.abs(run.tau[:, :6]).max() == 0.0 and np.abs(run.tau[:, partition.passive_indices]).max() == 0.0
    assert run.metadata["ocp"]["solver"] == "CSQP" and run.metadata["ocp"]["kkt"] < 1e-3


def test_an_unconverged_solve_says_so(solved):
    robot, partition, q0, task, result = solved
    plan = plan_ocp_constrained(
        robot, partition, q0, np.zeros(robot.nv), task, HARD, warm_start=result.soft,
        options=CsqpOptions(max_iterations=1),
    )  # fmt: skip
    assert plan.status.converged is False and "did not converge" in plan.status.message
    assert not plan.status.stopped_by_budget  # the iteration cap stopped it
    cut = plan_ocp_constrained(
        robot, partition, q0, np.zeros(robot.nv), task, HARD, warm_start=result.soft,
        options=CsqpOptions(max_wall_s=1e-6),
    )  # fmt: skip
    assert cut.status.stopped_by_budget and "stopped by the wall-time budget" in cut.status.message


def test_bad_inputs_raise_one_line(solved):
    robot, partition, q0, task, result = solved
    v0 = np.zeros(robot.nv)
    cases = [
        lambda: plan_ocp_constrained(robot, partition, q0, v0, task, HARD, warm_start=None),
        lambda: plan_ocp_constrained(
            robot, partition, q0, v0, task, HARD, warm_start=(np.zeros((3, 27)), np.zeros((2, 6)))
        ),
        lambda: plan_ocp_constrained(robot, partition, q0, v0, task, {"margin": 0.1}, warm_start=result.soft),
        lambda: plan_two_stage(robot, partition, q0, v0, task, HARD, warm_velocity_weight=-1.0),
        lambda: CsqpOptions(max_iterations=0),
        lambda: CsqpOptions(termination_tolerance=-1e-3),
        lambda: CsqpOptions(max_wall_s=0.0),
        lambda: CsqpOptions(merit_penalty=0.0),
    ]
    for case in cases:
        with pytest.raises(InvalidArgumentError) as err:
            case()
        assert "\n" not in str(err.value)
