"""The momentum residual: Pinocchio's identity dM/dt = C + C^T, the residual of a fault-free
run (integration error only), and the first-order response to a lost torque."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from fdi_runs import T_FAIL_S, robot, sampled_run

from fsjf.diagnosis.observer import filtered, momentum_and_drift, momentum_residual, smoothed
from fsjf.errors import InvalidArgumentError

GAIN = 5.0  # [1/s]: time constant 0.2 s


def _mass(rob, q):
    m = pin.crba(rob.model, rob.data, q)
    return np.triu(m) + np.triu(m, 1).T


def test_two_routes_to_the_mass_matrix_rate_agree():
    """dM/dt along a motion with Pinocchio's LOCAL base twist, by central differences of M
    through pin.integrate, equals C + C^T (and not 2C, which a wrong convention would give)."""
    rob = robot()
    rng = np.random.default_rng(25)
    h = 1e-6
    for _ in range(5):
        q = pin.randomConfiguration(rob.model, -np.pi * np.ones(rob.nq), np.pi * np.ones(rob.nq))
        v = rng.normal(size=rob.nv)
        fd = (
            _mass(rob, pin.integrate(rob.model, q, h * v)) - _mass(rob, pin.integrate(rob.model, q, -h * v))
        ) / (2 * h)
        c = pin.computeCoriolisMatrix(rob.model, rob.data, q, v)
        scale = np.abs(fd).max()
        assert np.abs(fd - (c + c.T)).max() < 1e-8 * scale
        assert np.abs(fd - 2 * c).max() > 1e-2 * scale  # the check can tell the routes apart


def test_fault_free_residual_is_the_trapezoid_error():
    """No fault: every row stays at the trapezoid's error of int C^T v, at most
    dt^2/12 max|d^2 b/dt^2| per step (b = C^T v, second differences of the record), which is
    ~1e-4 N m here against commands of tens of N m; it shrinks as dt^2."""
    rob = robot()
    run = sampled_run(per_knot=4)  # 400 Hz samples of a 100 Hz controller
    errors = {}
    for step in (4, 2, 1):  # 100, 200, 400 Hz
        t, q, v, tau = run.t[::step], run.q[::step], run.v[::step], run.tau_cmd[::step]
        res = momentum_residual(rob, t, q, v, tau, GAIN)
        dt = t[1] - t[0]
        _, b = momentum_and_drift(rob, q, v)
        bound = dt**2 / 12.0 * np.abs(np.diff(b, 2, axis=0)).max(axis=0) / dt**2
        assert np.all(np.abs(res.r).max(axis=0) <= 2.0 * bound + 1e-9), (np.abs(res.r).max(axis=0), bound)
        errors[step] = np.abs(res.r[:, 6:]).max()
    assert errors[4] < 1e-3 * np.abs(run.tau_cmd).max()
    assert 3.0 < errors[4] / errors[2] < 5.0 and 3.0 < errors[2] / errors[1] < 5.0  # O(dt^2)


def test_a_lost_torque_step_is_filtered_with_time_constant_one_over_gain():
    """Joint 3 (a constant 40 N m) goes free-swinging at t_f: r_3 = -40 (1 - e^{-K (t - t_f)}),
    63 % of it one time constant later; every other row stays at integration error."""
    rob = robot()
    run = sampled_run(3)
    for gain in (GAIN, 4 * GAIN):
        res = momentum_residual(rob, run.t, run.q, run.v, run.tau_cmd, gain)
        after = run.t >= T_FAIL_S
        expected = np.where(after, -40.0 * (1.0 - np.exp(-gain * (run.t - T_FAIL_S))), 0.0)
        assert np.abs(res.joint(3) - expected).max() < 1e-3
        crossed = run.t[np.flatnonzero(res.joint(3) < -40.0 * (1.0 - np.exp(-1.0)))[0]]
        assert crossed - T_FAIL_S == pytest.approx(1.0 / gain, abs=0.0101)  # within a sample
        others = np.delete(res.r, res.row(3), axis=1)
        assert np.abs(others).max() < 1e-3


def test_a_partial_loss_is_the_filtered_missing_fraction():
    """Joint 2 loses 40 % of a varying, feedback-dependent command: r_2 is the filter's
    response to -0.4 tau_cmd,2 from t_f on."""
    rob = robot()
    run = sampled_run(2, 0.4)
    res = momentum_residual(rob, run.t, run.q, run.v, run.tau_cmd, GAIN)
    missing = np.where(run.t >= T_FAIL_S, -0.4 * run.tau_cmd[:, rob.v_index(2)], 0.0)
    assert np.abs(res.joint(2) - filtered(run.t, missing, GAIN)).max() < 1e-3
    assert np.abs(res.joint(2)).max() > 5.0


def test_the_smoothed_residual_is_the_second_order_response_to_a_lost_step():
    """Joint 3's constant 40 N m lost at t_f, K_S = K: the smoothed row is the cascade of two
    equal poles, s(tau) = -40 (1 - e^{-K tau} (1 + K tau)).  The second pole takes each sample
    r_i as held over the interval that ends at it, half a sample early on average, so the
    samples are s(tau + dt/2) to O(dt^2) (0.01 N m here); one sample late would be off by
    dt times the peak slope 40 K / e = 0.74 N m.  The loss's response through both filters is
    the same numbers by the other route; the rows without a loss stay at integration error."""
    rob = robot()
    run = sampled_run(3)
    res = momentum_residual(rob, run.t, run.q, run.v, run.tau_cmd, GAIN)
    smooth = smoothed(res, GAIN)
    tau = run.t - T_FAIL_S
    closed = np.where(
        tau > 0.0, -40.0 * (1.0 - np.exp(-GAIN * (tau + 0.005)) * (1.0 + GAIN * (tau + 0.005))), 0.0
    )
    row = res.row(3)
    assert np.abs(smooth.r[:, row] - closed).max() < 0.03
    assert np.abs(smooth.r[:, row] - res.r[:, row]).max() > 5.0  # the lag is there to see
    lost = np.where(run.t >= T_FAIL_S, -run.tau_cmd[:, row], 0.0)
    assert np.abs(smooth.response(row, lost) - smooth.r[:, row]).max() < 1e-3
    assert np.abs(res.response(row, lost) - res.r[:, row]).max() < 1e-3
    assert np.abs(np.delete(smooth.r, row, axis=1)).max() < 1e-3
    assert np.array_equal(smooth.smoothing, np.full(rob.nv, GAIN)) and res.smoothing is None
    with pytest.raises(InvalidArgumentError, match="residual"):
        smoothed(smooth, GAIN)
    with pytest.raises(InvalidArgumentError, match="gain"):
        smoothed(res, 0.0)


def test_the_base_rows_show_a_wrong_base_model():
    """An observer whose base is twice the plant's (200 kg) sees no joint loss but a base-row
    residual far above the integration error; the matching model sees none."""
    run = sampled_run()
    right = momentum_residual(robot(), run.t, run.q, run.v, run.tau_cmd, GAIN)
    wrong = momentum_residual(robot(200.0), run.t, run.q, run.v, run.tau_cmd, GAIN)
    assert np.abs(right.r[:, :6]).max() < 1e-8
    assert np.abs(wrong.r[:, :6]).max() > 1e3 * np.abs(right.r[:, :6]).max() + 1e-3


def test_bad_inputs_are_refused():
    rob = robot()
    run = sampled_run()
    args = (run.t, run.q, run.v, run.tau_cmd)
    for gain in (0.0, -1.0, np.ones(3), float("nan")):
        with pytest.raises(InvalidArgumentError):
            momentum_residual(rob, *args, gain)
    with pytest.raises(InvalidArgumentError, match="tau_cmd"):
        momentum_residual(rob, run.t, run.q, run.v, run.tau_cmd[:, 6:], GAIN)
    with pytest.raises(InvalidArgumentError, match="t="):
        momentum_residual(rob, run.t[::-1], run.q, run.v, run.tau_cmd, GAIN)
    with pytest.raises(InvalidArgumentError, match="joint_number"):
        momentum_residual(rob, *args, GAIN).joint(8)
