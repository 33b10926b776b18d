"""Sample-and-hold torque control: agrees with simulate_torque for a constant control,
conserves momentum, records tau_b = tau_P = 0, samples the state at the knots."""

from __future__ import annotations

import numpy as np
import pytest

from fsjf.errors import InvalidArgumentError, ShapeError
from fsjf.sim.budget import BUDGET_STATUS, GUARD_STATUS
from fsjf.sim.monitors import monitor
from fsjf.sim.sampled import simulate_sampled
from fsjf.sim.simulate import simulate_torque

TAU = np.array([0.5, -0.8, 3.0, -0.5, 0.3, 0.002])  # joints 2..7 [N m]
TOL = 1e-12


@pytest.fixture(scope="module")
def case(light_case):
    return light_case


def test_constant_control_agrees_with_simulate_torque(case):
    robot, partition, q0, v0 = case
    knots = np.linspace(0.0, 10.0, 11)
    t_eval = np.linspace(0.0, 10.0, 41)
    held = simulate_sampled(
        robot, partition, q0, v0, knots, lambda k, q, v: TAU, t_eval=t_eval, rtol=TOL, atol=TOL
    )
    smooth = simulate_torque(
        robot, partition, q0, v0, (0.0, 10.0), lambda t, q, v: TAU, t_eval=t_eval, rtol=TOL, atol=TOL
    )
    assert held.success and held.metadata["knots"] == 10
    np.testing.assert_array_equal(held.t, t_eval)
    assert np.abs(held.q - smooth.q).max() < 1e-9  # the arm moves by radians
    assert np.abs(held.v - smooth.v).max() < 1e-10
    np.testing.assert_array_equal(held.tau, smooth.tau)
    # the dense output is continuous across the knots and meets the samples
    q5, v5 = held.state_at(5.0)
    np.testing.assert_allclose(q5, held.q[20], atol=1e-12)
    np.testing.assert_allclose(v5, held.v[20], atol=1e-12)


def test_state_feedback_is_sampled_at_knots_and_held(case):
    robot, partition, q0, v0 = case
    knots = np.linspace(0.0, 6.0, 7)
    seen = []

    def control(k, q, v):
        seen.append((k, q.copy(), v.copy()))
        return TAU * np.cos(k) - 1e-3 * v[partition.active_indices]

    res = simulate_sampled(robot, partition, q0, v0, knots, control, t_eval=knots, rtol=TOL, atol=TOL)
    assert [k for k, _, _ in seen] == list(range(6))
    for k, q, v in seen:  # the controller saw the simulated state at its knot
        np.testing.assert_allclose(q, res.q[k], atol=1e-14)
        np.testing.assert_allclose(v, res.v[k], atol=1e-14)
        np.testing.assert_allclose(
            res.tau[k, partition.active_indices], TAU * np.cos(k) - 1e-3 * v[partition.active_indices]
        )
    assert np.all(res.tau[:, :6] == 0.0) and np.all(res.tau[:, partition.passive_indices] == 0.0)
    mon = monitor(robot, res)
    scale = np.abs(mon["momentum"]).max() + 1.0
    assert mon["momentum_drift"] < 1e-9 * max(scale, 1e3)


def test_solver_steps_without_t_eval_cover_the_span_once(case):
    robot, partition, q0, v0 = case
    res = simulate_sampled(
        robot, partition, q0, v0, [0.0, 1.0, 2.5], lambda k, q, v: TAU, rtol=1e-9, atol=1e-9
    )
    assert res.t[0] == 0.0 and res.t[-1] == 2.5 and np.all(np.diff(res.t) > 0.0)


def test_bad_inputs(case):
    robot, partition, q0, v0 = case
    with pytest.raises(InvalidArgumentError, match="knot_times"):
        simulate_sampled(robot, partition, q0, v0, [0.0, 1.0, 1.0], lambda k, q, v: TAU)
    with pytest.raises(InvalidArgumentError, match="knot_times"):
        simulate_sampled(robot, partition, q0, v0, [0.0], lambda k, q, v: TAU)
    with pytest.raises(ShapeError, match="control"):
        simulate_sampled(robot, partition, q0, v0, [0.0, 1.0], lambda k, q, v: np.zeros(3))
    with pytest.raises(InvalidArgumentError, match="control"):
        simulate_sampled(robot, partition, q0, v0, [0.0, 1.0], None)


def test_wall_time_budget_stops_the_run(case):
    robot, partition, q0, v0 = case
    res = simulate_sampled(
        robot, partition, q0, v0, np.linspace(0.0, 20.0, 41), lambda k, q, v: TAU, max_wall_s=1e-9
    )
    assert res.status == BUDGET_STATUS and not res.success and "wall-time budget" in res.message
    assert res.t[0] == 0.0 and res.t[-1] < 20.0


def test_wall_time_budget_also_stops_inside_one_interval(case):
    """One 20 s interval: the budget is checked after every integrator step, not only at the
    knots, so a long (or stiff) interval cannot overrun it."""
    robot, partition, q0, v0 = case
    t_eval = np.linspace(0.0, 20.0, 401)
    res = simulate_sampled(
        robot, partition, q0, v0, [0.0, 20.0], lambda k, q, v: TAU, t_eval=t_eval, max_wall_s=1e-9
    )
    assert res.status == BUDGET_STATUS and res.t[-1] < 20.0 and len(res.t) < len(t_eval)
    full = simulate_sampled(robot, partition, q0, v0, [0.0, 20.0], lambda k, q, v: TAU, t_eval=t_eval)
    np.testing.assert_allclose(res.q, full.q[: len(res.t)], atol=1e-9)  # the same run, cut short


def test_guard_stops_at_a_knot_and_a_silent_guard_changes_nothing(case):
    robot, partition, q0, v0 = case
    knots = np.linspace(0.0, 2.0, 5)
    control = lambda k, q, v: TAU  # noqa: E731
    asked = []

    def guard(k, q, v):
        asked.append(k)
        return "enough" if k == 3 else None

    res = simulate_sampled(robot, partition, q0, v0, knots, control, t_eval=knots, stop=guard)
    assert asked == [1, 2, 3] and res.status == GUARD_STATUS and not res.success
    assert "stopped at t = 1.5 s: enough" in res.message
    np.testing.assert_array_equal(res.t, knots[:3])  # the intervals before the stop
    plain = simulate_sampled(robot, partition, q0, v0, knots, control, t_eval=knots)
    silent = simulate_sampled(
        robot, partition, q0, v0, knots, control, t_eval=knots, stop=lambda k, q, v: None
    )
    assert np.array_equal(plain.q, silent.q) and np.array_equal(plain.v, silent.v)
    with pytest.raises(InvalidArgumentError, match="stop"):
        simulate_sampled(robot, partition, q0, v0, knots, control, stop=3)
