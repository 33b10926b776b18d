"""Thresholds from fault-free runs and persistent crossings: the rule, no false alarm on a
fresh fault-free run, and an onset where the first-order response predicts it."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from fdi_runs import T_FAIL_S, robot, sampled_run

from fsjf.diagnosis.observer import MomentumResidual, momentum_residual, smoothed
from fsjf.diagnosis.telemetry import sample_telemetry
from fsjf.diagnosis.thresholds import calibrate_thresholds, persistent_crossings
from fsjf.errors import InvalidArgumentError

GAIN = 5.0
NOISE = {"angle_noise_deg": 0.001, "rate_noise_deg_s": 0.001}


def _mass(rob, q):
    m = pin.crba(rob.model, rob.data, q)
    return np.triu(m) + np.triu(m, 1).T


def _residual(run, seed=None, noise=True):
    tel = sample_telemetry(
        run.t, run.q, run.v, run.tau_cmd, rate_hz=100.0, seed=seed, **(NOISE if noise else {})
    )
    return momentum_residual(robot(), tel.t, tel.q, tel.v, tel.tau_cmd, GAIN)


def test_levels_follow_the_rule_and_a_fresh_fault_free_run_raises_no_alarm():
    calib = [_residual(sampled_run(), seed=s) for s in (1, 2)]
    th = calibrate_thresholds(calib, factor=3.0, floor=0.5, persistence_s=0.1)
    peak = np.maximum(np.abs(calib[0].r).max(axis=0), np.abs(calib[1].r).max(axis=0))
    assert np.array_equal(th.levels, 3.0 * peak + 0.5) and th.runs == 2
    assert persistent_crossings(_residual(sampled_run(), seed=3), th) == ()


def test_the_noise_floor_is_gain_times_the_momentum_noise():
    """Rate noise sigma (white, per sample) makes p_k = M_k. v noisy by sigma_p,k =
    sigma sqrt(sum_j M_kj^2) (over the noisy rates: base angular and joints); the residual's
    noise is then K sigma_p,k sqrt(2 / (1 + e^{-K dt})) ~ K sigma_p,k (the filter passes the
    sample-to-sample difference): a few N m for SSRMS's ~1e4 kg m^2 at 0.001 deg/s."""
    run = sampled_run()
    res = _residual(run, seed=4)
    mass = np.array([_mass(robot(), q) for q in run.q]).mean(axis=0)
    sigma = np.radians(NOISE["rate_noise_deg_s"])
    decay = np.exp(-GAIN * 0.01)
    predicted = GAIN * sigma * np.sqrt((mass[:, 3:] ** 2).sum(axis=1)) * np.sqrt(2.0 / (1.0 + decay))
    measured = res.r.std(axis=0)
    assert 1.0 < predicted[6:11].max() < 5.0
    assert measured[:12] == pytest.approx(predicted[:12], rel=0.2)


def test_a_free_swinging_joint_crosses_where_the_first_order_response_says():
    """Noise-free: joint 3's residual -40 (1 - e^{-K (t - t_f)}) reaches level L at
    t_f + ln(1 / (1 - L / 40)) / K; detection follows one persistence window later; no other row."""
    th = calibrate_thresholds(
        [_residual(sampled_run(), noise=False)], factor=3.0, floor=2.0, persistence_s=0.1
    )
    res = _residual(sampled_run(3), noise=False)
    (crossing,) = persistent_crossings(res, th)
    assert crossing.row == res.row(3) and crossing.channel == "raw"
    level = th.level(res, 3)
    predicted = T_FAIL_S + np.log(1.0 / (1.0 - level / 40.0)) / GAIN
    assert predicted <= crossing.onset_s < predicted + 0.01 + 1e-9  # the first sample after it
    assert crossing.detected_s - crossing.onset_s == pytest.approx(0.1, abs=1e-9)
    # noise-free, the smoothed channel (same floor) lags: the crossing is still the raw one
    both = calibrate_thresholds(
        [_residual(sampled_run(), noise=False)],
        factor=3.0,
        floor=2.0,
        persistence_s=0.1,
        smoothing_per_s=GAIN,
    )
    assert persistent_crossings(res, both) == (crossing,)


def test_the_smoothed_channel_divides_the_noise_and_sees_a_loss_the_raw_one_cannot():
    """Through the second pole s_i = a s_{i-1} + (1 - a) r_i (a = e^{-K_S dt}), white noise
    keeps sqrt((1 - a) / (1 + a)) of its std (0.158 at 5 /s and 100 Hz); the raw residual's
    noise has less power at low frequency than white (it passes the momentum noise's
    differences), so it keeps at most that.  A loss of 4 N m on joint 3 (10 % of its 40 N m)
    stays below the raw level for the whole noisy record, and the smoothed channel finds it."""
    res = _residual(sampled_run(), seed=4)
    a = np.exp(-GAIN * 0.01)
    kept = smoothed(res, GAIN).r.std(axis=0)[:12] / res.r.std(axis=0)[:12]
    white = np.sqrt((1.0 - a) / (1.0 + a))
    assert np.all((0.5 * white < kept) & (kept < white)), kept / white
    calib = [_residual(sampled_run(), seed=s) for s in (1, 2)]
    raw_only = calibrate_thresholds(calib, factor=3.0, floor=0.5, persistence_s=0.1)
    both = calibrate_thresholds(calib, factor=3.0, floor=0.5, persistence_s=0.1, smoothing_per_s=GAIN)
    assert np.array_equal(both.levels, raw_only.levels) and raw_only.smoothed_levels is None
    assert np.all(both.smoothed_levels[6:10] < both.levels[6:10] / 3.0)  # joints 1-4: noise sets them
    lossy = _residual(sampled_run(3, 0.1), seed=3)
    assert persistent_crossings(lossy, raw_only) == ()
    (crossing,) = persistent_crossings(lossy, both)
    assert (crossing.row, crossing.channel) == (lossy.row(3), "smoothed")
    assert T_FAIL_S < crossing.onset_s < crossing.detected_s <= 3.0
    assert persistent_crossings(_residual(sampled_run(), seed=3), both) == ()  # no false alarm


def test_a_crossing_shorter_than_the_window_is_no_detection():
    t = np.arange(101) * 0.01
    r = np.zeros((101, 8))
    r[20:29, 6] = 5.0  # 0.08 s above
    r[50:61, 7] = -5.0  # 0.10 s above
    res = MomentumResidual(t=t, r=r, gain=np.full(8, GAIN), joint_numbers=(1, 2))
    th = calibrate_thresholds([MomentumResidual(t, np.zeros((101, 8)), np.full(8, GAIN), (1, 2))], floor=1.0)
    (crossing,) = persistent_crossings(res, th)
    assert (crossing.row, crossing.onset_s, crossing.detected_s) == (7, 0.5, 0.6)


def test_bad_arguments_are_refused():
    calib = [_residual(sampled_run(), noise=False)]
    for kwargs in ({"factor": 0.0}, {"floor": -1.0}, {"persistence_s": -0.1}, {"factor": float("inf")}):
        with pytest.raises(InvalidArgumentError, match=next(iter(kwargs))):
            calibrate_thresholds(calib, **kwargs)
    with pytest.raises(InvalidArgumentError, match="fault_free"):
        calibrate_thresholds([])
    with pytest.raises(InvalidArgumentError, match="smoothing_per_s"):
        calibrate_thresholds(calib, smoothing_per_s=-1.0)
    assert calibrate_thresholds(calib, smoothing_per_s=0.0).smoothed_levels is None  # 0: raw only
    with pytest.raises(InvalidArgumentError, match="fault_free"):
        calibrate_thresholds([smoothed(calib[0], GAIN)])
    with pytest.raises(InvalidArgumentError, match="thresholds"):
        persistent_crossings(smoothed(calib[0], GAIN), calibrate_thresholds(calib))
