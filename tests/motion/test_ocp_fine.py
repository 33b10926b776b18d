"""Finer knots for a constrained plan (fsjf.motion.ocp_fine): the resampled warm start keeps
the plan at its knots, and the finer plan conserves momentum better (its CoM stays nearer
the line the physics keeps it on) and is followed more closely by the physics."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_Q_DEG

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.ocp import OcpTask, plan_ocp
from fsjf.motion.ocp_constraints import HardConstraints
from fsjf.motion.ocp_fine import plan_fine, resample_plan
from fsjf.motion.ocp_two_stage import plan_two_stage
from fsjf.motion.trajectories import LinePath, QuarticSpeedProfile, Trajectory
from fsjf.robot.state import make_configuration
from fsjf.sim.knot_defects import knot_defects
from fsjf.sim.ocp_execution import execute_ocp
from fsjf.sim.replay import ee_positions

#: 4 s knots: the plan's RK4 steps move its CoM by mm, and the physics then leaves the 1 cm tube
KNOTS = 10


@pytest.fixture(scope="module")
def regulated(ssrms_light):
    robot = ssrms_light
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    task = OcpTask(
        duration_s=20.0, knots=10, passive_targets_rad={1: math.radians(-30.0)}, max_iterations=100
    )
    partition = Partition.for_robot(robot, [1])
    return robot, partition, q0, plan_ocp(robot, partition, q0, np.zeros(robot.nv), task)


def test_resampling_keeps_the_knots_holds_the_torques_and_stays_on_the_configuration_space(regulated):
    robot, _, _, plan = regulated
    times = np.linspace(0.0, 20.0, 41)  # 4 fine knots per coarse one
    xs, us = resample_plan(robot, plan, times)
    np.testing.assert_allclose(xs[::4], plan.xs, atol=1e-12)
    np.testing.assert_allclose(us, np.repeat(plan.us, 4, axis=0), atol=0.0)
    quaternions = xs[:, 3:7]
    np.testing.assert_allclose(np.linalg.norm(quaternions, axis=1), 1.0, atol=1e-12)
    # half way along an interval: the joints halfway, the base on the geodesic between the knots
    k = 3
    half = xs[4 * k + 2]
    np.testing.assert_allclose(
        half[7 : robot.nq], 0.5 * (plan.xs[k, 7 : robot.nq] + plan.xs[k + 1, 7 : robot.nq])
    )
    expected = pin.interpolate(robot.model, plan.xs[k, : robot.nq], plan.xs[k + 1, : robot.nq], 0.5)
    np.testing.assert_allclose(half[: robot.nq], expected, atol=1e-12)
    for bad in (np.array([0.0]), np.array([0.0, 30.0]), np.array([5.0, 1.0])):
        with pytest.raises(InvalidArgumentError):
            resample_plan(robot, plan, bad)


def test_finer_knots_keep_the_com_nearer_its_line_and_the_physics_nearer_the_path(ssrms_light):
    """track-ee-and-regulate's line with joint 1 passive at 4 s knots (10), then 40: the
    coarse plan's own CoM drifts (its RK4 steps do not conserve momentum), the finer plan's
    much less, and under the physics the finer plan keeps the ee inside the 1 cm tube."""
    robot = ssrms_light
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    pin.framesForwardKinematics(robot.model, robot.data, q0)
    line = LinePath(robot.data.oMf[robot.ee_frame_id].translation.copy(), np.array([4.0, 2.0, 3.0]))
    trajectory = Trajectory(line, QuarticSpeedProfile(40.0, line.length))
    task = OcpTask(
        duration_s=40.0, knots=KNOTS, ee_target_m=np.array([4.0, 2.0, 3.0]),
        ee_path=lambda t: trajectory(t).position, passive_targets_rad={1: 0.0},
        position_bound_rad=math.radians(179.0), use_robot_limits=True, velocity_bound_rad_s=0.5,
        max_iterations=300,
    )  # fmt: skip
    hard = HardConstraints(
        position_lower_rad=-math.pi, position_upper_rad=math.pi, velocity_bound_rad_s=0.5,
        ee_path_tolerance_m=0.01, passive_tolerance_rad=math.radians(0.1),
    )  # fmt: skip
    partition = Partition.for_robot(robot, [1])
    coarse = plan_two_stage(robot, partition, q0, np.zeros(robot.nv), task, hard).plan
    fine = plan_fine(robot, partition, q0, np.zeros(robot.nv), coarse, hard, 4 * KNOTS)
    assert fine.plan is not None and fine.plan.task.knots == 4 * KNOTS and fine.stopped is None
    drift_coarse = knot_defects(robot, partition, coarse).max_com_drift_m
    drift_fine = knot_defects(robot, partition, fine.plan).max_com_drift_m
    assert drift_coarse > 3e-3  # 4 s RK4 knots: mm of CoM the physics never moves
    assert drift_fine < drift_coarse / 10.0  # fourth order: (4 x finer)^4 = 256 in the step error

    def path_error(plan):
        t = np.linspace(0.0, 40.0, 401)
        run = execute_ocp(robot, partition, plan, t_eval=t)
        reference = np.array([trajectory(s).position for s in run.t])
        return float(np.linalg.norm(ee_positions(robot, run.q) - reference, axis=1).max())

    coarse_error, fine_error = path_error(coarse), path_error(fine.plan)
    assert fine_error <= 0.01 < coarse_error  # the tube: met only by the finer plan


def test_plan_fine_needs_more_knots_than_its_plan(regulated):
    robot, partition, q0, plan = regulated
    hard = HardConstraints(position_lower_rad=-math.pi, position_upper_rad=math.pi)
    for bad in (10, 5, 2.5, True):
        with pytest.raises(InvalidArgumentError):
            plan_fine(robot, partition, q0, np.zeros(robot.nv), plan, hard, bad)
