"""Hard constraints: validation (one-line errors), the joint box, and the constraint rows
Crocoddyl evaluates at each knot against forward kinematics (two routes)."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_Q_DEG

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.ocp import OcpTask, torque_bounds
from fsjf.motion.ocp_constraints import (
    EE_BOX_FRACTION,
    HardConstraints,
    constraint_builder,
    joint_box,
    plan_violations,
)
from fsjf.motion.ocp_costs import build_problem
from fsjf.robot.state import make_configuration

TARGET = [4.0, 2.0, 3.0]


@pytest.mark.parametrize(
    "kwargs, name",
    [
        ({"position_margin_rad": -1e-3}, "position_margin_rad"),
        ({"position_margin_rad": 4.0}, "position_margin_rad"),
        ({"position_lower_rad": 1.0, "position_upper_rad": -1.0}, "position_lower_rad"),
        ({"ee_path_tolerance_m": 0.0}, "ee_path_tolerance_m"),
        ({"ee_path_tolerance_m": -0.01}, "ee_path_tolerance_m"),
        ({"velocity_bound_rad_s": float("nan")}, "velocity_bound_rad_s"),
        ({"passive_tolerance_rad": 0.0}, "passive_tolerance_rad"),
        ({"ee_box_fraction": 1.5}, "ee_box_fraction"),
        ({"rest_tolerance_rad_s": 0.0}, "rest_tolerance_rad_s"),
        ({"rest": "yes"}, "rest"),
    ],
)
def test_bad_constraints_raise_one_line(kwargs, name):
    with pytest.raises(InvalidArgumentError) as err:
        HardConstraints(**kwargs)
    assert err.value.name == name and "\n" not in str(err.value)


def test_joint_box_sits_the_margin_inside_the_range(ssrms_light):
    lo, hi = joint_box(ssrms_light, HardConstraints(position_margin_rad=math.radians(0.1)))
    assert np.allclose(np.degrees(hi), 179.9) and np.allclose(np.degrees(lo), -179.9)


@pytest.fixture(scope="module")
def line_task(ssrms_light):
    robot = ssrms_light
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    pin.framesForwardKinematics(robot.model, robot.data, q0)
    p0 = robot.data.oMf[robot.ee_frame_id].translation.copy()
    task = OcpTask(
        duration_s=40.0,
        knots=6,
        ee_target_m=TARGET,
        ee_path=lambda t: p0 + (np.asarray(TARGET) - p0) * (t / 40.0),
        passive_targets_rad={1: 0.0},
    )
    return robot, Partition.for_robot(robot, [1]), q0, task


def test_tolerance_without_its_target_raises(line_task):
    robot, partition, q0, task = line_task
    bare = OcpTask(duration_s=40.0, knots=6)
    x0 = np.concatenate([q0, np.zeros(robot.nv)])
    lb, ub = torque_bounds(robot, partition, bare)
    for kwargs in (
        {"ee_path_tolerance_m": 0.01},
        {"passive_tolerance_rad": 0.001},
        {"base_attitude_tolerance_rad": 0.01},
    ):
        with pytest.raises(InvalidArgumentError, match="None"):
            constraint_builder(robot, bare, HardConstraints(**kwargs), x0, lb, ub)


def test_knot_rows_are_the_knot_state_residuals(line_task, rng):
    """The RK4 knot's constraint rows are evaluated at x_k: ee - reference(t_k) by forward
    kinematics, the joint angles and rates; the bounds are the inscribed box and the range."""
    robot, partition, q0, task = line_task
    hard = HardConstraints(velocity_bound_rad_s=0.5, ee_path_tolerance_m=0.01, passive_tolerance_rad=0.002)
    x0 = np.concatenate([q0, np.zeros(robot.nv)])
    lb, ub = torque_bounds(robot, partition, task)
    problem, _ = build_problem(
        robot, partition, x0, task, lb, ub, constraints=constraint_builder(robot, task, hard, x0, lb, ub)
    )
    xs = [x0.copy()]
    for _ in range(task.knots):
        q = pin.integrate(robot.model, q0, 0.3 * rng.standard_normal(robot.nv))
        xs.append(np.concatenate([q, 0.2 * rng.standard_normal(robot.nv)]))
    us = [rng.standard_normal(len(partition.active)) for _ in range(task.knots)]
    problem.calc(xs, us)
    refs = task.ee_references()
    nv = robot.nv
    joints_v = np.array([robot.v_index(j) for j in robot.joint_numbers])
    joints_q = np.array([robot.q_index(j) for j in robot.joint_numbers])
    for k in range(1, task.knots + 1):
        model = problem.terminalModel if k == task.knots else problem.runningModels[k]
        data = problem.terminalData if k == task.knots else problem.runningDatas[k]
        pin.framesForwardKinematics(robot.model, robot.data, xs[k][: robot.model.nq])
        ee = robot.data.oMf[robot.ee_frame_id].translation
        ref = np.asarray(TARGET) if k == task.knots else refs[k]
        g = np.asarray(data.g)
        # constraints are stored by name: "ee" (3 rows), then "state" (2 nv rows)
        assert np.allclose(g[:3], ee - ref, atol=1e-12)
        assert np.allclose(g[3 + joints_v], xs[k][joints_q], atol=1e-12)
        assert np.allclose(g[3 + nv + joints_v], xs[k][robot.model.nq + joints_v], atol=1e-12)
        assert np.allclose(np.asarray(model.g_ub)[:3], EE_BOX_FRACTION * 0.01)
    # the terminal knot: joint 1 within half of its tolerance of 0, joint rates at rest
    ub_t = np.asarray(problem.terminalModel.g_ub)
    assert ub_t[3 + robot.v_index(1)] == pytest.approx(0.001)
    assert np.allclose(ub_t[3 + nv + joints_v], hard.rest_tolerance_rad_s)
    # and the second route flags what these random states break
    found = plan_violations(robot, np.array(xs), np.array(us), task, hard)
    assert found["ee_box"] > 0.0 and found["joint_rate"] > 0.0
