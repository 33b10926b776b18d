"""Decisions per joint on simulated SSRMS runs with sensor noise (0.001 deg, 0.001 deg/s):
the kind of fault, its lost fraction, a locked joint's brake torque, and joints whose loss
could not be seen yet."""

from __future__ import annotations

import numpy as np
import pytest
from fdi_runs import T_FAIL_S, locked_run, robot, sampled_run

from fsjf.diagnosis.decision import COUPLED, NOT_DETECTABLE, decide, isolate
from fsjf.diagnosis.observer import MomentumResidual, filtered, momentum_residual
from fsjf.diagnosis.telemetry import Telemetry, sample_telemetry
from fsjf.diagnosis.thresholds import ResidualThresholds, calibrate_thresholds, persistent_crossings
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
    faults, quiet, healthy, coupled = _decide(sampled_run(), thresholds)
    assert faults == () and coupled == ()
    assert sorted(healthy + tuple(u.joint for u in quiet)) == list(range(1, 8))


def test_a_free_swinging_joint_is_isolated_and_classified(thresholds):
    """Joint 3 loses its 40 N m at t_f: only joint 3 is reported, free-swinging with
    f = 1 within 0.02 (noise ~0.2 N m rms on this row against 40 N m; the regressor is the
    command filtered from the fitted start, so its lag is the residual's), the start fitted
    to within one sample (10 ms) of t_f, detected one persistence window after onset."""
    faults, quiet, healthy, coupled = _decide(sampled_run(3), thresholds)
    (fault,) = faults
    assert (fault.joint, fault.kind) == (3, "free-swinging") and coupled == ()
    assert fault.isolation_ratio > 3.0 and fault.runner_up != 3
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
    faults = _decide(sampled_run(5, 0.4), thresholds).faults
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
    faults = _decide(run, thresholds).faults
    assert [(f.joint, f.kind) for f in faults] == [(4, "locked")]
    fault = faults[0]
    assert fault.fraction_lost is None
    row = robot().v_index(4)
    seen = filtered(run.t, run.tau_applied[:, row] - run.tau_cmd[:, row], GAIN) + run.tau_cmd[:, row]
    window = (run.t >= fault.window_s[0]) & (run.t <= fault.window_s[1] + 1e-9)
    assert fault.brake_torque_nm == pytest.approx(seen[window].mean(), abs=0.5)
    assert np.abs(run.v[run.t >= T_FAIL_S, row]).max() == 0.0


def test_a_joint_with_no_command_is_reported_not_detectable_yet(thresholds):
    """Joint 7 (0.001 N m commanded) goes free-swinging: no fault can show, and the report
    says so with the commanded torque, instead of calling the joint healthy."""
    faults, quiet, healthy, _ = _decide(sampled_run(7), thresholds)
    assert faults == () and 7 not in healthy
    (joint7,) = [u for u in quiet if u.joint == 7]
    assert joint7.kind == NOT_DETECTABLE and joint7.commanded_torque_nm == pytest.approx(0.001)
    assert joint7.shown_nm <= joint7.commanded_torque_nm <= joint7.level_nm
    assert "not above its raw level" in joint7.reason and joint7.channel == "raw"


def test_a_loss_below_the_raw_level_is_found_on_the_smoothed_channel():
    """Joint 3 loses 20 % of its 40 N m: 8 N m, under its raw level (~19 N m, the noise).
    With the smoothed channel the loss is detected there, isolated to joint 3 and typed
    partial, f = 0.2 within 0.05 (f is fitted on the raw residual, whose noise moves it by a
    few hundredths over the window); the level is the smoothed one.  Joint 7's 0.001 N m
    command stays not detectable on both channels."""
    calib = [_residual(_telemetry(sampled_run(), s)) for s in (1, 2)]
    th = calibrate_thresholds(calib, persistence_s=0.1, smoothing_per_s=GAIN)
    row = robot().v_index(3)
    assert th.levels[row] > 8.0 > th.smoothed_levels[row]
    faults, quiet, _, coupled = _decide(sampled_run(3, 0.2), th)
    (fault,) = faults
    assert (fault.joint, fault.kind, fault.channel) == (3, "partial", "smoothed") and coupled == ()
    assert fault.fraction_lost == pytest.approx(0.2, abs=0.05)
    assert fault.level_nm == th.smoothed_levels[row] and T_FAIL_S < fault.onset_s
    assert [u.joint for u in quiet] == [7]
    assert _decide(sampled_run(3, 0.2), calibrate_thresholds(calib, persistence_s=0.1)).faults == ()


def test_a_zero_level_on_both_channels_is_a_verdict_not_a_crash():
    """A still record with nothing commanded and a floor of 0: every level is 0 on both
    channels, and each joint is reported not detectable (nothing could show), not a
    ZeroDivisionError from comparing the channels."""
    t = np.arange(101) / 100.0
    zeros = MomentumResidual(t=t, r=np.zeros((101, 8)), gain=np.full(8, GAIN), joint_numbers=(1, 2))
    th = calibrate_thresholds([zeros], floor=0.0, persistence_s=0.1, smoothing_per_s=GAIN)
    tel = Telemetry(
        t=t, q=np.tile([0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0], (101, 1)), v=np.zeros((101, 8)), tau_cmd=np.zeros((101, 8)), rate_hz=100.0,
        seed=None, angle_noise_deg=0.0, rate_noise_deg_s=0.0,
    )  # fmt: skip
    faults, quiet, healthy, _ = decide(zeros, tel, th)
    assert faults == () and healthy == () and [u.joint for u in quiet] == [1, 2]
    assert all(u.level_nm == 0.0 and u.shown_nm == 0.0 for u in quiet)


def test_bad_options_are_refused(thresholds):
    with pytest.raises(InvalidArgumentError):
        _decide(sampled_run(), thresholds, window_s=0.0)
    tel = _telemetry(sampled_run(), 1)
    short = sample_telemetry(tel.t[:50], tel.q[:50], tel.v[:50], tel.tau_cmd[:50], rate_hz=100.0)
    with pytest.raises(InvalidArgumentError, match="residual"):
        decide(_residual(short), tel, thresholds)


# Synthetic residuals: three arm joints, 100 Hz, 3 s; levels 1, 10 and 1 N m on the joint rows
# (base rows far above anything), persistence 0.05 s, K = 5 /s.
T = np.arange(301) / 100.0
LEVELS = np.array([1e3] * 6 + [1.0, 10.0, 1.0])


def _synthetic(r_joints, tau_joints, v_joints):
    """``(residual, telemetry, thresholds)`` of given joint rows (N, 3) [N m, N m, rad/s]."""
    n = T.size
    r, tau, v = np.zeros((n, 9)), np.zeros((n, 9)), np.zeros((n, 9))
    r[:, 6:], tau[:, 6:], v[:, 6:] = r_joints, tau_joints, v_joints
    q = np.zeros((n, 10))
    q[:, 6] = 1.0
    tel = Telemetry(t=T, q=q, v=v, tau_cmd=tau, rate_hz=100.0)
    residual = MomentumResidual(t=T, r=r, gain=np.full(9, GAIN), joint_numbers=(1, 2, 3))
    thresholds = ResidualThresholds(
        levels=LEVELS, persistence_s=0.05, factor=3.0, floor=0.0, calibration_max=LEVELS / 3.0, runs=1
    )
    return residual, tel, thresholds


def _lock_of_joint_2():
    """Joint 2 locks at 1.0 s: its residual jumps to 20 levels (the brake's impulse, decaying,
    on a 20 N m brake torque), and its rate is 0 from then on.  Joint 1's row, whose level is
    ten times lower, sits 1.2 levels up from one sample earlier (its noise and the impulse's
    leak through the model error), so joint 1 is the first to cross persistently."""
    after = T >= 1.0
    r = np.zeros((T.size, 3))
    r[after, 1] = 20.0 + 180.0 * np.exp(-GAIN * (T[after] - 1.0))
    r[(T >= 0.99) & (T < 1.4), 0] = 1.2
    tau = np.tile([2.0, 20.0, 2.0], (T.size, 1))
    v = np.full((T.size, 3), 0.1)
    v[after, 1] = 0.0
    return _synthetic(r, tau, v)


def test_isolation_is_the_best_signature_fit_not_the_first_crossing():
    residual, tel, thresholds = _lock_of_joint_2()
    first = min(
        (c for c in persistent_crossings(residual, thresholds) if c.row >= 6), key=lambda c: c.detected_s
    )
    assert residual.joint_numbers[first.row - 6] == 1  # first crossing: the wrong joint
    faults, quiet, healthy, coupled = decide(residual, tel, thresholds)
    (fault,) = faults
    assert (fault.joint, fault.kind) == (2, "locked")
    assert (fault.onset_s, fault.detected_s) == pytest.approx((0.99, 1.04))
    assert fault.runner_up == 1 and fault.isolation_ratio > 10.0
    assert [(c.joint, c.kind, c.onset_s) for c in coupled] == [(1, COUPLED, pytest.approx(0.99))]
    assert healthy == (3,) and quiet == ()


def test_the_decision_at_the_detection_isolates_the_same_joint():
    """In the loop the decision sees the telemetry up to the detection only (1.04 s)."""
    residual, tel, thresholds = _lock_of_joint_2()
    n = int(np.flatnonzero(T <= 1.04 + 1e-9)[-1]) + 1
    upto = MomentumResidual(t=T[:n], r=residual.r[:n], gain=residual.gain, joint_numbers=(1, 2, 3))
    short = Telemetry(t=T[:n], q=tel.q[:n], v=tel.v[:n], tau_cmd=tel.tau_cmd[:n], rate_hz=100.0)
    (fault,) = decide(upto, short, thresholds).faults
    assert (fault.joint, fault.kind, fault.detected_s) == (2, "locked", pytest.approx(1.04))


def test_isolate_ranks_rows_in_units_of_their_levels():
    """15 N m on joint 2 (level 10) is 1.5 levels; 3 N m on joint 3 (level 1) is 3: joint 3."""
    r = np.zeros((T.size, 3))
    r[T >= 1.0, 1], r[T >= 1.0, 2] = 15.0, 3.0
    residual, _, _ = _synthetic(r, np.zeros((T.size, 3)), np.zeros((T.size, 3)))
    joint, runner_up, ratio = isolate(residual, LEVELS, 1.0, 1.05)
    assert (joint, runner_up) == (3, 2) and ratio == pytest.approx(2.0)


@pytest.mark.parametrize(
    ("last_s", "model_error", "detectable"), [(0.08, 0.0, False), (0.5, 0.0, True), (0.5, 0.3, False)]
)
def test_a_command_rising_past_the_level_at_the_end_is_not_detectable_yet(last_s, model_error, detectable):
    """Joint 3 is commanded 1.5 N m (level 1 N m) over the last ``last_s`` only, and no row
    crosses.  Over 0.08 s a total loss of it shows at most 1.5 (1 - e^(-5 x 0.08)) = 0.49 N m
    through the filter: not detectable yet, with that number (the raw command above the level
    would have called the joint healthy).  Over 0.5 s it shows up to 1.38 N m, above the level
    for 0.28 s: silence then means healthy; unless the observer's model may be 30 % off, when
    only 0.7 x 1.38 = 0.97 N m of it is sure to show."""
    tau = np.zeros((T.size, 3))
    tau[T >= T[-1] - last_s - 1e-9, 2] = 1.5
    zero = np.zeros((T.size, 3))
    faults, quiet, healthy, coupled = decide(*_synthetic(zero, tau, zero), model_error=model_error)
    assert faults == () and coupled == ()
    nd = {u.joint: u for u in quiet}
    assert (3 in healthy) is detectable and (3 in nd) is not detectable
    if not detectable:
        bound = (1.0 - model_error) * 1.5 * (1.0 - np.exp(-GAIN * last_s))
        assert nd[3].commanded_torque_nm == 1.5 and nd[3].shown_nm == pytest.approx(bound, rel=0.15)
        assert nd[3].shown_nm < nd[3].level_nm == 1.0 and f"{nd[3].shown_nm:.3g}" in nd[3].reason
        assert ("model off by 0.3" in nd[3].reason) is (model_error > 0.0)
