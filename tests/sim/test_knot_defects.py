"""Knot defects: the physics over one held interval against the plan's next knot."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from fsjf.coupling.terms import momentum_world
from fsjf.motion.ocp import OcpTask, plan_ocp
from fsjf.sim.knot_defects import COM_DRIFT_WARN_M, KNOT_DEFECT_WARN_DEG, KnotDefects, knot_defects
from fsjf.sim.sampled import simulate_sampled


def _plan(case, integrator="rk4", knots=20):
    robot, partition, q0, v0 = case
    task = OcpTask(
        10.0, knots=knots, integrator=integrator, passive_targets_rad={1: math.radians(-45.0)},
        position_bound_rad=None, max_iterations=60,
    )  # fmt: skip
    return plan_ocp(robot, partition, q0, v0, task)


@pytest.fixture(scope="module")
def plan(light_case):
    return _plan(light_case)


def _physics_knots(case, plan):
    """The plan with its knots replaced by the physics under its held feed-forward torques."""
    robot, partition, _, _ = case
    run = simulate_sampled(
        robot,
        partition,
        plan.q[0],
        plan.v[0],
        plan.t,
        plan.feedforward,
        t_eval=plan.t,
        rtol=1e-12,
        atol=1e-12,
    )
    return dataclasses.replace(plan, xs=np.hstack([run.q, run.v]))


def test_knots_that_are_the_physics_have_no_defect_and_a_moved_knot_shows_its_offset(light_case, plan):
    robot, partition, _, _ = light_case
    exact = _physics_knots(light_case, plan)
    defects = knot_defects(robot, partition, exact, rtol=1e-12, atol=1e-12)
    assert defects.angle_rad.shape == (20, 7) and defects.joints == tuple(range(1, 8))
    assert defects.angle_rad.max() < 1e-9 and defects.rate_rad_s.max() < 1e-9 and not defects.incomplete
    assert defects.warning() is None

    offset, k, joint = 1e-3, 7, 4  # move knot k's joint 4 angle: interval k - 1 ends offset away
    xs = exact.xs.copy()
    xs[k, robot.q_index(joint)] += offset
    moved = knot_defects(robot, partition, dataclasses.replace(exact, xs=xs), rtol=1e-12, atol=1e-12)
    col = joint - 1
    assert moved.angle_rad[k - 1, col] == pytest.approx(offset, rel=1e-6)
    assert moved.worst[1] == joint and moved.worst[0] in (k - 1, k)
    others = np.delete(np.arange(20), [k - 1, k])
    assert moved.angle_rad[others].max() < 1e-9  # only the intervals ending and starting at knot k


def test_euler_knots_are_further_from_the_physics_than_rk4_knots(light_case, plan):
    robot, partition, _, _ = light_case
    rk4 = knot_defects(robot, partition, plan)
    euler = knot_defects(robot, partition, _plan(light_case, "euler"))
    assert euler.max_angle_deg > 100 * rk4.max_angle_deg  # one Euler step is first order, RK4 fourth


def test_the_summary_and_the_warning_name_the_worst_interval_and_joint(light_case, plan):
    robot, partition, _, _ = light_case
    defects = knot_defects(robot, partition, plan)
    assert not defects.coarse and defects.warning() is None  # RK4 knots: far below the threshold
    assert defects.as_dict()["coarse"] is False
    angle = np.zeros_like(defects.angle_rad)
    k, joint = 13, 6
    angle[k, joint - 1] = math.radians(2 * KNOT_DEFECT_WARN_DEG)  # one spike, at a chosen place
    spiked = dataclasses.replace(defects, angle_rad=angle)
    record = spiked.as_dict()
    assert spiked.worst == (k, joint) and record["worst_joint"] == joint and record["worst_interval"] == k
    assert record["coarse"] is True
    assert record["max_angle_deg"] == pytest.approx(2 * KNOT_DEFECT_WARN_DEG)
    assert record["worst_interval_s"] == pytest.approx([plan.t[k], plan.t[k + 1]])
    assert (
        spiked.coarse and f"over interval {k} " in spiked.warning() and f"joint {joint} " in spiked.warning()
    )


def test_a_non_finite_planned_state_is_listed_not_run(light_case, plan):
    robot, partition, _, _ = light_case
    xs = plan.xs.copy()
    xs[5, 0] = np.nan  # an unconverged iterate can hold one
    defects = knot_defects(robot, partition, dataclasses.replace(plan, xs=xs))
    assert defects.incomplete == (4, 5) and defects.coarse and "intervals [4, 5]" in defects.warning()
    assert np.isfinite(defects.angle_rad).all()
    # that knot has no CoM: the record gives the finite knots' largest, never NaN (JSON-safe)
    assert math.isnan(defects.com_drift_m[5]) and math.isfinite(defects.max_com_drift_m)
    assert all(math.isfinite(v) for v in defects.as_dict().values() if isinstance(v, float))


@pytest.mark.parametrize(("fraction", "coarse"), [(0.5, False), (0.99, False), (1.5, True)])
def test_the_coarse_threshold_is_in_degrees(fraction, coarse):
    """A largest defect of ``fraction`` x KNOT_DEFECT_WARN_DEG [deg] (stored in rad): coarse
    only above the threshold (a threshold in the wrong unit, 0.1 deg / 57, calls all three coarse)."""
    angle = np.zeros((4, 3))
    angle[2, 1] = math.radians(fraction * KNOT_DEFECT_WARN_DEG)
    defects = KnotDefects(angle, np.zeros_like(angle), (1, 2, 3), np.linspace(0.0, 4.0, 5))
    assert defects.max_angle_deg == pytest.approx(fraction * KNOT_DEFECT_WARN_DEG, rel=1e-12)
    assert defects.coarse is coarse and defects.as_dict()["coarse"] is coarse
    assert (defects.warning() is not None) is coarse


def test_physics_knots_keep_the_com_on_its_line_and_a_moved_base_knot_is_seen(light_case, plan):
    """Momentum conservation: knots that are the physics (from a moving start) keep the plan's
    CoM on c0 + P0 t / M and its momentum constant; a base moved at one knot shows in the base
    rows of the two intervals around it and in the CoM drift there, not elsewhere."""
    robot, partition, q0, _ = light_case
    v0 = np.zeros(robot.nv)
    v0[:3] = [0.02, -0.01, 0.005]  # a drifting start: the line is not a point
    moving = dataclasses.replace(plan, xs=np.vstack([np.concatenate([q0, v0]), plan.xs[1:]]))
    exact = _physics_knots(light_case, moving)
    defects = knot_defects(robot, partition, exact, rtol=1e-12, atol=1e-12)
    assert defects.max_com_drift_m < 1e-9 and np.nanmax(defects.momentum_change) < 1e-8
    assert defects.base_position_m.max() < 1e-9 and defects.base_attitude_rad.max() < 1e-9
    com_travel = np.linalg.norm(momentum_world(robot, q0, v0)[:3]) / robot.total_mass_kg() * 10.0
    assert com_travel > 1e-3  # the CoM did move: the test follows its line, not a fixed point
    xs = exact.xs.copy()
    k, shift = 9, np.array([0.02, 0.0, 0.0])  # 2 cm of base position at knot k: the whole arm moves
    xs[k, :3] += shift
    moved = knot_defects(robot, partition, dataclasses.replace(exact, xs=xs), rtol=1e-12, atol=1e-12)
    assert moved.base_position_m[k - 1] == pytest.approx(0.02, rel=1e-6)
    assert np.delete(moved.base_position_m, [k - 1, k]).max() < 1e-9
    assert moved.com_drift_m[k] == pytest.approx(0.02, rel=1e-6)
    assert np.nanmax(np.delete(moved.com_drift_m, k)) < 1e-9
    assert moved.max_angle_deg < 1e-6  # the joints did not see it
    assert 0.02 > COM_DRIFT_WARN_M and moved.coarse is True  # by the CoM alone: the joints are clean
    assert "moves the system CoM 2 cm" in moved.warning() and "planned angle" not in moved.warning()
    record = moved.as_dict()
    assert record["max_base_position_m"] == pytest.approx(0.02, rel=1e-6)
    assert record["max_com_drift_m"] == pytest.approx(0.02, rel=1e-6)


@pytest.mark.parametrize(("fraction", "coarse"), [(0.5, False), (1.5, True)])
def test_a_plan_whose_com_leaves_its_line_is_coarse(fraction, coarse):
    angle = np.zeros((4, 3))
    drift = np.zeros(5)
    drift[3] = fraction * COM_DRIFT_WARN_M
    defects = KnotDefects(angle, angle.copy(), (1, 2, 3), np.linspace(0.0, 4.0, 5), com_drift_m=drift)
    assert defects.coarse is coarse and (defects.warning() is not None) is coarse
    if coarse:
        assert "moves the system CoM 1.5 cm off the line" in defects.warning()
