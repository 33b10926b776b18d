"""An OCP plan executed on fsjf's physics: joint 1 passive -50 -> -30 deg, feedback vs open
loop, tau_b = tau_P = 0 in the record, momentum conserved, torque bound respected."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsjf.errors import InvalidArgumentError
from fsjf.motion.ocp import OcpTask, plan_ocp
from fsjf.sim.budget import GUARD_STATUS
from fsjf.sim.monitors import monitor, relative_momentum_drift
from fsjf.sim.ocp_execution import DEFAULT_MAX_DEPARTURE_DEG, execute_ocp

TARGET_DEG = -30.0


@pytest.fixture(scope="module")
def case(light_case):
    return light_case


def _plan(case, **kw):
    robot, partition, q0, v0 = case
    task = OcpTask(
        20.0, knots=40, passive_targets_rad={1: math.radians(TARGET_DEG)}, position_bound_rad=None, **kw
    )
    return plan_ocp(robot, partition, q0, v0, task)


@pytest.fixture(scope="module")
def plan(case):
    return _plan(case)


@pytest.mark.parametrize("feedback", [True, False])
def test_executed_plan_meets_the_passive_target_under_physics(case, plan, feedback):
    robot, partition, _, _ = case
    assert plan.status.converged
    res = execute_ocp(robot, partition, plan, feedback=feedback, t_eval=np.linspace(0.0, 20.0, 201))
    assert res.success and res.metadata["feedback"] is feedback
    assert res.metadata["ocp"]["knots"] == 40 and res.metadata["ocp"]["integrator"] == "rk4"
    final_deg = math.degrees(res.q[-1, robot.q_index(1)])
    assert abs(final_deg - TARGET_DEG) < 0.1
    assert np.all(res.tau[:, :6] == 0.0) and np.all(res.tau[:, partition.passive_indices] == 0.0)
    mon = monitor(robot, res)
    relative, scale = relative_momentum_drift(robot, res.q, res.v)
    assert relative < 1e-8 and mon["momentum_drift"] <= relative * scale * (1 + 1e-12)
    assert np.abs(res.v[-1]).max() < 1e-4  # at rest at the end


def test_torque_bound_is_respected_in_the_record(case):
    robot, partition, _, _ = case
    bound = 0.5  # the unbounded plan needs about 0.76 N m
    plan = _plan(case, tau_max_Nm=bound)
    res = execute_ocp(robot, partition, plan)
    assert np.abs(res.tau).max() <= bound + 1e-9
    assert np.isclose(np.abs(res.tau).max(), bound)  # the bound binds
    assert res.metadata["ocp"]["bounded"] and res.metadata["ocp"]["tau_bound_Nm"] == [bound] * 6


def test_departure_guard_stops_an_execution_that_leaves_the_plan(case, plan):
    """From a start 30 deg off the plan on joint 4, a 20 deg guard stops at the first knot it
    is asked (k = 1) and names the joint; the default 90 deg guard lets the same run go on
    (the feedback pulls it back); the converged plan's own run never trips it."""
    robot, partition, q0, v0 = case
    off = q0.copy()
    off[robot.q_index(4)] += math.radians(30.0)
    stopped = execute_ocp(robot, partition, plan, q0=off, max_departure_deg=20.0)
    assert stopped.status == GUARD_STATUS and not stopped.success
    assert stopped.t[-1] == pytest.approx(plan.t[0])  # only interval 0 ran
    assert "left the plan by" in stopped.message and "on joint 4" in stopped.message
    gap = abs(stopped.q[-1, robot.q_index(4)] - plan.q[0, robot.q_index(4)])
    assert math.degrees(gap) < 90.0  # the reason is the departure at the knot, not the sample shown
    assert DEFAULT_MAX_DEPARTURE_DEG == 90.0
    recovered = execute_ocp(robot, partition, plan, q0=off)  # the default guard
    assert recovered.success and abs(math.degrees(recovered.q[-1, robot.q_index(1)]) - TARGET_DEG) < 0.1
    assert execute_ocp(robot, partition, plan).success
    assert execute_ocp(robot, partition, plan, max_departure_deg=None).metadata["max_departure_deg"] is None
    with pytest.raises(InvalidArgumentError, match="max_departure_deg"):
        execute_ocp(robot, partition, plan, max_departure_deg=0.0)
