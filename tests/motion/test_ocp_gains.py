"""riccati_gains: one FDDP backward pass about a plan.  Two routes to one quantity: about a
converged FDDP plan the pass gives the gains FDDP's own last backward pass left, and those
gains stabilize the plan's execution on fsjf's physics as the solver's do."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
from conftest import PAPER_Q_DEG

from fsjf.coupling.partition import Partition
from fsjf.motion.ocp import OcpTask, plan_ocp
from fsjf.motion.ocp_gains import riccati_gains
from fsjf.robot.state import make_configuration
from fsjf.sim.ocp_execution import execute_ocp

TARGET_DEG = -30.0  # joint 1 starts at -50 deg (the paper's q0)


@pytest.fixture(scope="module")
def converged(ssrms_light):
    robot = ssrms_light
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    task = OcpTask(
        duration_s=20.0, knots=20, passive_targets_rad={1: math.radians(TARGET_DEG)}, rest_at_end=True,
        max_iterations=300,
    )  # fmt: skip
    partition = Partition.for_robot(robot, [1])
    plan = plan_ocp(robot, partition, q0, np.zeros(robot.nv), task)
    assert plan.status.converged, plan.status.message
    return robot, partition, plan


def test_about_a_converged_fddp_plan_the_gains_are_fddps_own(converged):
    robot, partition, plan = converged
    gains = riccati_gains(robot, partition, plan)
    assert gains.shape == plan.K.shape == (plan.task.knots, len(partition.active), 2 * robot.nv)
    scale = np.abs(plan.K).max()
    assert scale > 0.0
    # FDDP's K is its last backward pass's, about the iterate before its last step: measured
    # 1.0e-4 x the largest gain apart; wrong costs or a missing term would be O(1)
    assert np.abs(gains - plan.K).max() <= 1e-3 * scale


def test_the_gains_hold_the_execution_on_the_plan(converged):
    """With the pass's gains the execution ends where the solver's gains take it, and with
    a start 0.5 deg off on joint 3 it comes back to the plan as with the solver's."""
    robot, partition, plan = converged
    ours = dataclasses.replace(plan, K=riccati_gains(robot, partition, plan))
    q_off = plan.q[0].copy()
    q_off[robot.q_index(3)] += math.radians(0.5)
    ends = {}
    for name, p in (("solver", plan), ("pass", ours)):
        run = execute_ocp(robot, partition, p, q0=q_off)
        assert run.success, run.message
        ends[name] = math.degrees(run.q[-1, robot.q_index(1)])
    assert abs(ends["pass"] - TARGET_DEG) < 0.1
    assert ends["pass"] == pytest.approx(ends["solver"], abs=1e-3)
