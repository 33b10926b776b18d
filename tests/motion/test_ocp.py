"""The OCP planner: task validation, bad input, solver status honesty, plan physics (RK4 vs Euler)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import PAPER_Q_DEG

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.ocp import OcpTask, plan_ocp
from fsjf.robot.state import make_configuration
from fsjf.sim.monitors import relative_momentum_drift

TARGET = {1: math.radians(-30.0)}


@pytest.fixture(scope="module")
def case(ssrms_light):
    robot = ssrms_light
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    return robot, Partition.for_robot(robot, [1]), q0, np.zeros(robot.nv)


def _task(**kw):
    base = {"duration_s": 20.0, "knots": 40, "passive_targets_rad": TARGET, "position_bound_rad": None}
    base.update(kw)
    return OcpTask(**base)


def test_bad_plans_raise(case):
    robot, partition, q0, v0 = case
    with pytest.raises(InvalidArgumentError, match="passive joint"):
        plan_ocp(robot, partition, q0, v0, _task(passive_targets_rad={4: 0.0}))
    with pytest.raises(InvalidArgumentError, match=r"m too far") as err:
        plan_ocp(robot, partition, q0, v0, _task(ee_target_m=[40.0, 2.0, 3.0]))
    # the message gives the distance from the (fixed) CoM
    assert "m from the system CoM" in str(err.value)
    with pytest.raises(InvalidArgumentError, match="tau_max_Nm"):
        plan_ocp(robot, partition, q0, v0, _task(tau_max_Nm=[1.0, 2.0]))
    with pytest.raises(InvalidArgumentError, match="warm_start"):
        plan_ocp(robot, partition, q0, v0, _task(), warm_start=(np.zeros((3, 27)), np.zeros((2, 6))))


def test_unconverged_solve_is_reported_as_such(case):
    robot, partition, q0, v0 = case
    plan = plan_ocp(robot, partition, q0, v0, _task(max_iterations=2))
    assert plan.status.converged is False
    assert plan.status.iterations == 2 and "did not converge" in plan.status.message


def test_rk4_knots_conserve_momentum_euler_knots_do_not(case):
    robot, partition, q0, v0 = case
    rk4 = plan_ocp(robot, partition, q0, v0, _task())
    euler = plan_ocp(robot, partition, q0, v0, _task(integrator="euler"))
    for plan in (rk4, euler):
        assert plan.status.converged, plan.status.message
        assert abs(plan.q[-1, robot.q_index(1)] - TARGET[1]) < math.radians(1e-3)
        assert plan.t.shape == (41,) and plan.us.shape == (40, 6) and plan.K.shape == (40, 6, 26)
    assert relative_momentum_drift(robot, rk4.q, rk4.v)[0] < 1e-6
    assert relative_momentum_drift(robot, euler.q, euler.v)[0] > 1e-3


def test_tau_bound_is_honoured_by_the_plan(case):
    robot, partition, q0, v0 = case
    plan = plan_ocp(robot, partition, q0, v0, _task(tau_max_Nm=0.5))
    assert plan.bounded and plan.status.solver == "BoxFDDP"
    assert np.abs(plan.us).max() <= 0.5 + 1e-9
    # the held feedback law saturates at the bound, whatever the state
    far = plan.v[10] + 1.0
    assert np.abs(plan.control(10, plan.q[10], far)).max() <= 0.5
