"""Decisions per joint on simulated SSRMS runs with sensor noise (0.001 deg, 0.001 deg/s):
the kind of fault, its lost fraction, a locked joint's brake torque, and joints whose loss
could not be seen yet."""

from __future__ import annotations

import numpy as np
import pytest
from fdi_runs import T_FAIL_S, locked_run, robot, sampled_run

from fsjf.diagnosis.decision import NOT_DETECTABLE, decide
from fsjf.diagnosis.observer import filtered, momentum_residual
from fsjf.diagnosis.telemetry import sample_telemetry
from fsjf.diagnosis.thresholds import calibrate_thresholds
from fsjf.errors import InvalidArgumentError

GAIN = 5.0
NOISE = {"angle_noise_deg": 0.001, "rate_noise_deg_s": 0.001}


def _telemetry(run, seed):
    return sample_telemetry(run.t, run.q, run.v, run.tau_cmd, rate_hz=100.0, seed=seed, **NOISE)


def _residual(tel):
    return momentum_residual(robot(), tel.t, tel.q, tel.v, tel.tau_cmd, GAIN)


@pytest.fixture(scope="module")
def thresholds():
    return calibrate_thresholds([_residual(_telemetry(sampled_run(), s)) for s in (1, 2)], persistence_s=0.1)


def _decide(run, thresholds, seed=9, **options):
    tel = _telemetry(run, seed)
    return decide(_residual(tel), tel, thresholds, **options)


def test_a_fault_free_run_has_no_fault(thresholds):
    faults, quiet, healthy = _decide(sampled_run(), thresholds)
    assert faults == ()
    assert sorted(healthy + tuple(u.joint for u in quiet)) == list(range(1, 8))


def test_a_free_swinging_joint_is_isolated_and_classified(thresholds):
    """Joint 3 loses its 40 N m at t_f: only joint 3 is reported, free-swinging with
    f = 1 within 0.02 (noise ~0.2 N m rms on this row against 40 N m; the regressor is the
    command filtered from the fitted start, so its lag is the residual's), the start fitted
    to within one sample (10 ms) of t_f, detected one persistence window after onset."""
    faults, quiet, healthy = _decide(sampled_run(3), thresholds)
    (fault,) = faults
    assert (fault.joint, fault.kind) == (3, "free-swinging")
    assert fault.fraction_lost == pytest.approx(1.0, abs=0.02) and fault.brake_torque_nm is None
    assert T_FAIL_S < fault.onset_s < T_FAIL_S + 0.3
    assert fault.detected_s - fault.onset_s == pytest.approx(0.1, abs=1e-9)
    assert fault.fault_s == pytest.approx(T_FAIL_S, abs=0.0101) and fault.fault_s <= fault.onset_s
    assert fault.residual_nm < -20.0 and 0.0 < fault.confidence <= 1.0
    assert 3 not in healthy and 3 not in [u.joint for u in quiet]


def test_a_partial_loss_of_40_percent_is_estimated(thresholds):
    """Joint 5 gets 60 % of a ~12 N m command: partial, f = 0.4 within 0.02 (the noise on
    this row, ~0.1 N m rms over ~90 samples, moves f by ~1e-3; the transient bias is below
    0.7 % of f)."""
    faults, _, _ = _decide(sampled_run(5, 0.4), thresholds)
    (fault,) = faults
    assert (fault.joint, fault.kind) == (5, "partial")
    assert fault.fraction_lost == pytest.approx(0.4, abs=0.02)


def test_a_torque_gain_is_unexplained_not_a_loss(thresholds):
    """Joint 3 getting twice its command is no torque loss: f = -1, kind unexplained."""
    (fault,) = _decide(sampled_run(3, -1.0), thresholds)[0]
    assert fault.kind == "unexplained" and fault.fraction_lost == pytest.approx(-1.0, abs=0.02)


def test_a_locked_joint_is_classified_locked_with_its_brake_torque(thresholds):
    """Joint 4 braked at t_f: its rate is zero, so locked; the brake torque r + tau_cmd
    matches the plant's constraint torque seen through the observer's filter (within 0.5 N m:
    the row's noise is ~0.2 N m rms)."""
    run = locked_run(4)
    faults, _, _ = _decide(run, thresholds)
    assert [(f.joint, f.kind) for f in faults] == [(4, "locked")]
    fault = faults[0]
    assert fault.fraction_lost is None
    row = robot().v_index(4)
    seen = filtered(run.t, run.tau_applied[:, row] - run.tau_cmd[:, row], GAIN) + run.tau_cmd[:, row]
    window = run.t >= fault.window_s[0]
    assert fault.brake_torque_nm == pytest.approx(seen[window].mean(), abs=0.5)
    assert np.abs(run.v[run.t >= T_FAIL_S, row]).max() == 0.0


def test_a_joint_with_no_command_is_reported_not_detectable_yet(thresholds):
    """Joint 7 (0.001 N m commanded) goes free-swinging: no fault can show, and the report
    says so with the commanded torque, instead of calling the joint healthy."""
    faults, quiet, healthy = _decide(sampled_run(7), thresholds)
    assert faults == () and 7 not in healthy
    (joint7,) = [u for u in quiet if u.joint == 7]
    assert joint7.kind == NOT_DETECTABLE and joint7.commanded_torque_nm == pytest.approx(0.001)
    assert joint7.commanded_torque_nm <= joint7.level_nm


def test_bad_options_are_refused(thresholds):
    with pytest.raises(InvalidArgumentError):
        _decide(sampled_run(), thresholds, window_s=0.0)
    tel = _telemetry(sampled_run(), 1)
    short = sample_telemetry(tel.t[:50], tel.q[:50], tel.v[:50], tel.tau_cmd[:50], rate_hz=100.0)
    with pytest.raises(InvalidArgumentError, match="residual"):
        decide(_residual(short), tel, thresholds)
