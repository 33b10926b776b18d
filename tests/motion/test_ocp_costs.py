"""The shooting problem: torque bounds on every knot (mid-chain passive joint), costs present
as the task asks, ee references at t_k, running costs scaled by dt, and the ee orientation
cost equal to the squared rotation angle to its reference."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import PAPER_Q_DEG

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.ocp_costs import build_problem
from fsjf.motion.ocp_spec import OcpTask, OcpWeights
from fsjf.robot.state import make_configuration


@pytest.fixture(scope="module")
def case(ssrms_light):
    robot = ssrms_light
    partition = Partition.for_robot(robot, [4])  # mid-chain: effortLimit.tail(nu) would be wrong
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    return robot, partition, np.concatenate([q0, np.zeros(robot.nv)])


def _costs(model):
    return dict(model.differential.costs.costs.todict())


def test_bounds_and_costs(case):
    robot, partition, x0 = case
    path = lambda t: np.array([t, 2.0 * t, 0.5])  # noqa: E731
    task = OcpTask(
        10.0, knots=5, passive_targets_rad={4: math.radians(-30.0)}, ee_target_m=[4.0, 2.0, 3.0],
        ee_path=path, hold_base_attitude=True,
    )  # fmt: skip
    lb, ub = -np.arange(1.0, 7.0), np.arange(1.0, 7.0)
    problem, _ = build_problem(robot, partition, x0, task, lb, ub)
    assert problem.T == 5
    for k, model in enumerate(problem.runningModels):
        np.testing.assert_array_equal(model.u_lb, lb)
        np.testing.assert_array_equal(model.u_ub, ub)
        assert model.dt == pytest.approx(2.0)
        costs = _costs(model)
        assert {"control", "velocity", "limits", "base_attitude", "ee_path"} <= set(costs)
        np.testing.assert_allclose(costs["ee_path"].cost.residual.reference, path(2.0 * k))
    terminal = _costs(problem.terminalModel)
    assert problem.terminalModel.dt == 0.0 and {"goal", "ee_final"} <= set(terminal)
    goal = terminal["goal"].cost.residual.reference
    assert goal[robot.q_index(4)] == pytest.approx(math.radians(-30.0))
    assert np.all(goal[robot.nq :] == 0.0)  # rest at the end


def test_ee_orientation_costs_follow_their_references_and_measure_the_angle(case):
    """With an orientation path and target, each running knot carries the reference at t_k
    and the terminal one the target; at x0 the terminal orientation cost is
    w 0.5 |log3(R_target^T R_ee)|^2 with the 30 deg rotation angle built here independently."""
    import pinocchio as pin

    robot, partition, x0 = case
    pin.framesForwardKinematics(robot.model, robot.data, x0[: robot.nq])
    r_ee = robot.data.oMf[robot.ee_frame_id].rotation.copy()
    axis = np.array([1.0, 2.0, -0.5]) / np.linalg.norm([1.0, 2.0, -0.5])
    turn = lambda t: r_ee @ pin.exp3(axis * math.radians(3.0 * t))  # noqa: E731
    task = OcpTask(10.0, knots=5, ee_rotation_path=turn, ee_target_rotation=turn(10.0))
    problem, _ = build_problem(robot, partition, x0, task, -np.ones(6), np.ones(6))
    for k, model in enumerate(problem.runningModels):
        ref = _costs(model)["ee_orientation_path"].cost.residual.reference
        np.testing.assert_allclose(ref, turn(2.0 * k), atol=1e-12)
    terminal = problem.terminalModel
    assert "ee_orientation_final" in _costs(terminal)
    data = terminal.createData()
    terminal.calc(data, x0)
    angle = math.radians(30.0)
    weight = OcpWeights().ee_orientation_final
    final = data.differential[0].costs.costs.todict()["ee_orientation_final"].cost  # unweighted
    assert final == pytest.approx(0.5 * angle**2, rel=1e-9)
    assert data.cost == pytest.approx(weight * final, rel=1e-9)  # the rest-at-end goal is 0 at rest


def test_zero_path_weight_and_no_bounds_drop_those_costs(case):
    robot, partition, x0 = case
    task = OcpTask(
        10.0, knots=5, ee_target_m=[4.0, 2.0, 3.0], ee_path=lambda t: np.zeros(3),
        weights=OcpWeights(ee_path=0.0), position_bound_rad=None,
    )  # fmt: skip
    problem, _ = build_problem(robot, partition, x0, task, -np.ones(6), np.ones(6))
    costs = _costs(problem.runningModels[0])
    assert "ee_path" not in costs and "limits" not in costs and "base_attitude" not in costs


def test_barrier_bounds_follow_each_robots_own_limits(ssrms_light):
    """With ``use_robot_limits`` the joint barrier is the task's symmetric bound intersected with
    the robot's limits, one degree inside each (panda: asymmetric ranges such as joint 4's)."""
    from fsjf.motion.ocp_costs import LIMIT_MARGIN_RAD, barrier_bounds
    from fsjf.robot.catalog import example_robot_data_dir
    from fsjf.robot.model import load_robot

    bound = math.radians(179.0)
    plain = OcpTask(10.0, knots=5, position_bound_rad=bound, velocity_bound_rad_s=0.5)
    limited = OcpTask(10.0, knots=5, position_bound_rad=bound, use_robot_limits=True)
    joints = [ssrms_light.v_index(j) for j in ssrms_light.joint_numbers]
    lb, ub = barrier_bounds(ssrms_light, plain)
    np.testing.assert_allclose(ub[joints], bound)
    np.testing.assert_allclose(ub[[ssrms_light.nv + i for i in joints]], 0.5)
    assert np.all(ub[:6] >= 1e9) and np.all(lb[:6] <= -1e9)  # the base is free
    lb2, ub2 = barrier_bounds(ssrms_light, limited)  # SSRMS: [-180, 180] less 1 deg = the bound
    np.testing.assert_allclose(ub2[joints], bound)
    np.testing.assert_allclose(lb2[joints], -bound)
    assert barrier_bounds(ssrms_light, OcpTask(10.0, knots=5, position_bound_rad=None)) is None
    if example_robot_data_dir() is None:
        pytest.skip("example-robot-data is not installed")
    panda = load_robot("panda")
    lb, ub = barrier_bounds(panda, limited)
    joints = [panda.v_index(j) for j in panda.joint_numbers]
    np.testing.assert_allclose(ub[joints], np.minimum(panda.limits.upper_rad - LIMIT_MARGIN_RAD, bound))
    np.testing.assert_allclose(lb[joints], np.maximum(panda.limits.lower_rad + LIMIT_MARGIN_RAD, -bound))
    assert ub[panda.v_index(4)] < 0.0  # joint 4 lives in [-176, -4] deg
    with pytest.raises(InvalidArgumentError, match="use_robot_limits"):
        OcpTask(10.0, knots=5, use_robot_limits="yes")
