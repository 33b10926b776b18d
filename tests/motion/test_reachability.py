"""Reachability from the fixed CoM: the CoM line under physics, |ee - CoM| invariant to the
base pose, the reach bound never exceeded, and the joint-4 ee target of Section 5.1.3."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import sinusoid_torque

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.reachability import (
    check_ee_reachability,
    com_at,
    ee_com_distance,
    ee_com_distance_range,
    reach_bound,
    require_within_reach,
)
from fsjf.robot.state import make_configuration
from fsjf.sim.simulate import simulate_torque

TARGET = [4.0, 2.0, 3.0]


@pytest.fixture(scope="module")
def robot(ssrms_light):
    return ssrms_light


@pytest.fixture(scope="module")
def q0(light_q0):
    return light_q0


def _com(robot, q):
    return pin.centerOfMass(robot.model, robot.model.createData(), q).copy()


@pytest.mark.parametrize("moving", [False, True])
def test_com_moves_on_the_momentum_line_under_physics(robot, q0, moving, rng):
    """From rest the CoM does not move; with momentum it moves at P / M (com_at)."""
    partition = Partition.for_robot(robot, [4])
    v0 = np.zeros(robot.nv)
    if moving:
        v0[:3] = [0.01, -0.02, 0.005]
        v0[6:] = rng.normal(scale=0.01, size=robot.nv - 6)
    run = simulate_torque(
        robot, partition, q0, v0, (0.0, 20.0), lambda t, q, v: sinusoid_torque(t, q, v)[: len(partition.active)],
        t_eval=np.linspace(0.0, 20.0, 11), rtol=1e-12, atol=1e-12,
    )  # fmt: skip
    coms = np.array([_com(robot, q) for q in run.q])
    moved = np.linalg.norm(run.q[-1, :3] - q0[:3])
    assert moved > 1e-3  # the base did move
    for t, c in zip(run.t, coms, strict=True):
        np.testing.assert_allclose(c, com_at(robot, q0, v0, t), atol=1e-8)


def test_ee_com_distance_is_invariant_to_the_base_pose(robot, rng):
    angles = rng.uniform(-np.pi, np.pi, 7)
    ref = ee_com_distance(robot, make_configuration(robot, angles))
    for _ in range(5):
        q = make_configuration(robot, angles, rng.uniform(-5, 5, 3), rng.uniform(-np.pi, np.pi, 3))
        assert abs(ee_com_distance(robot, q) - ref) < 1e-12
        # and it is what a direct computation gives
        pin.framesForwardKinematics(robot.model, robot.data, q)
        ee = robot.data.oMf[robot.ee_frame_id].translation
        assert abs(np.linalg.norm(ee - _com(robot, q)) - ref) < 1e-12


def test_reach_bound_is_never_exceeded(robot, rng):
    bound = reach_bound(robot)
    distances = [
        ee_com_distance(robot, make_configuration(robot, rng.uniform(-np.pi, np.pi, 7))) for _ in range(300)
    ]
    assert max(distances) < bound
    # it is not absurdly loose: the sum of the DH offsets is an upper bound on it
    assert (
        bound
        < 1.1 * sum(np.linalg.norm(robot.model.jointPlacements[j].translation) for j in range(1, 9)) + 1.0
    )


def test_range_with_a_joint_held_contains_sampled_configurations(robot, rng):
    fixed = {4: 0.0}
    lo, hi = ee_com_distance_range(robot, fixed)
    assert 0.0 <= lo < hi
    for _ in range(200):
        angles = rng.uniform(-np.pi, np.pi, 7)
        angles[3] = 0.0
        d = ee_com_distance(robot, make_configuration(robot, angles))
        assert lo - 1e-6 <= d <= hi + 1e-6


def test_joint4_ee_target_is_infeasible_at_0_deg_and_feasible_at_minus_135(robot, q0):
    v0 = np.zeros(robot.nv)
    needed = np.linalg.norm(np.array(TARGET) - _com(robot, q0))  # the CoM never moves from rest
    zero = check_ee_reachability(robot, q0, v0, 40.0, TARGET, {4: 0.0})
    assert not zero.feasible and zero.range_m[0] > needed
    assert abs(zero.distance_m - needed) < 1e-12
    assert "infeasible for any planner" in zero.reason and f"{needed:.3f} m" in zero.reason
    ok = check_ee_reachability(robot, q0, v0, 40.0, TARGET, {4: math.radians(-135.0)})
    assert ok.feasible and ok.range_m[0] <= needed <= ok.range_m[1]


def test_far_target_is_bad_input_with_the_distance(robot, q0):
    v0 = np.zeros(robot.nv)
    require_within_reach(robot, q0, v0, 40.0, TARGET)  # within the bound: no error
    far = [30.0, 2.0, 3.0]
    distance = np.linalg.norm(np.array(far) - _com(robot, q0))
    with pytest.raises(InvalidArgumentError, match=f"{distance:.3f} m from the system CoM"):
        require_within_reach(robot, q0, v0, 40.0, far)
    with pytest.raises(InvalidArgumentError, match="ee_target_m"):
        check_ee_reachability(robot, q0, v0, 40.0, [float("nan"), 0.0, 0.0])


def test_a_target_beyond_the_range_but_within_the_bound_is_infeasible(robot, q0):
    """Joints 1, 2 and 4-7 held at the paper's angles, joint 3 free: every angle of joint 3
    keeps |ee - CoM| far below 8 m, so a target 8 m from the CoM (inside the reach bound of the
    free arm) is too far away; a target in the middle of the range is reachable."""
    v0 = np.zeros(robot.nv)
    angles = [robot.q_index(j) for j in robot.joint_numbers]
    fixed = {j: float(q0[i]) for j, i in zip(robot.joint_numbers, angles, strict=True) if j != 3}
    swept = []
    for a in np.radians(np.arange(-180.0, 180.0, 5.0)):
        q = q0.copy()
        q[robot.q_index(3)] = a
        swept.append(ee_com_distance(robot, q))
    assert max(swept) < 7.0  # no angle of joint 3 reaches 8 m
    com = _com(robot, q0)
    direction = np.array([1.0, 2.0, -2.0]) / 3.0
    far = com + 8.0 * direction
    report = check_ee_reachability(robot, q0, v0, 40.0, far, fixed)
    assert report.distance_m == pytest.approx(8.0, rel=1e-12) and report.distance_m < report.bound_m
    assert report.range_m[1] < report.distance_m and not report.feasible
    assert "infeasible for any planner" in report.reason
    middle = com + 0.5 * (min(swept) + max(swept)) * direction
    assert check_ee_reachability(robot, q0, v0, 40.0, middle, fixed).feasible
