"""Telemetry: resampling with sample-and-hold commands, seeded sensor noise of the stated
size, and the refusal of bad input."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from fdi_runs import robot, sampled_run

from fsjf.diagnosis.observer import momentum_residual
from fsjf.diagnosis.telemetry import Telemetry, sample_telemetry
from fsjf.errors import InvalidArgumentError

NOISE = {"angle_noise_deg": 0.01, "rate_noise_deg_s": 0.02, "attitude_noise_deg": 0.05}


def _run_arrays(run):
    return run.t, run.q, run.v, run.tau_cmd


def test_resampling_picks_the_states_at_the_sample_times_and_holds_the_command():
    """A 400 Hz record sampled at 100 Hz gives exactly the 100 Hz rows; at 40 Hz every
    sample carries the command held at its time (the controller's, at 100 Hz knots)."""
    fine = sampled_run(per_knot=4)
    tel = sample_telemetry(*_run_arrays(fine), rate_hz=100.0)
    assert np.array_equal(tel.t, fine.t[::4]) and tel.rate_hz == 100.0
    assert np.array_equal(tel.q, fine.q[::4]) and np.array_equal(tel.v, fine.v[::4])
    assert np.array_equal(tel.tau_cmd, fine.tau_cmd[::4])
    slow = sample_telemetry(*_run_arrays(fine), rate_hz=40.0)
    assert slow.t.size == 121 and slow.t[-1] == pytest.approx(3.0)
    assert np.array_equal(slow.tau_cmd, fine.tau_cmd[::10])


def test_sample_and_hold_between_run_samples_and_dense_output():
    """A command recorded at 0, 1, 2 s and sampled at 2 Hz is held: the 0.5 s sample has the
    0 s command; a state between run samples comes from state_at."""
    rob = robot()
    q = np.tile(pin.neutral(rob.model), (3, 1))
    v = np.zeros((3, rob.nv))
    tau = np.zeros((3, rob.nv))
    tau[:, 6] = [1.0, 2.0, 3.0]
    with pytest.raises(InvalidArgumentError, match="state_at"):
        sample_telemetry([0.0, 1.0, 2.0], q, v, tau, rate_hz=2.0)
    marker = np.zeros(rob.nv)
    marker[7] = 0.5
    tel = sample_telemetry(
        [0.0, 1.0, 2.0], q, v, tau, rate_hz=2.0, state_at=lambda t: (pin.neutral(rob.model), marker * t)
    )
    assert np.array_equal(tel.tau_cmd[:, 6], [1.0, 1.0, 2.0, 2.0, 3.0])
    assert np.array_equal(tel.v[:, 7], [0.0, 0.25, 0.0, 0.75, 0.0])


def test_noise_has_the_stated_size_and_follows_the_seed():
    run = sampled_run()
    clean = sample_telemetry(*_run_arrays(run), rate_hz=100.0)
    a = sample_telemetry(*_run_arrays(run), rate_hz=100.0, seed=7, **NOISE)
    b = sample_telemetry(*_run_arrays(run), rate_hz=100.0, seed=7, **NOISE)
    c = sample_telemetry(*_run_arrays(run), rate_hz=100.0, seed=8, **NOISE)
    d = sample_telemetry(*_run_arrays(run), rate_hz=100.0, **NOISE)
    e = sample_telemetry(*_run_arrays(run), rate_hz=100.0, **NOISE)
    assert np.array_equal(a.q, b.q) and np.array_equal(a.v, b.v) and a.seed == 7
    assert not np.array_equal(a.q[:, 7:], c.q[:, 7:]) and not np.array_equal(d.v, e.v)
    # sizes: 301 x 7 draws each, so the sample std is within a few percent of the stated one
    assert np.degrees(np.std(a.q[:, 7:] - clean.q[:, 7:])) == pytest.approx(0.01, rel=0.08)
    assert np.degrees(np.std(a.v[:, 6:] - clean.v[:, 6:])) == pytest.approx(0.02, rel=0.08)
    assert np.degrees(np.std(a.v[:, 3:6] - clean.v[:, 3:6])) == pytest.approx(0.02, rel=0.12)
    assert np.array_equal(a.v[:, :3], clean.v[:, :3]) and np.array_equal(a.q[:, :3], clean.q[:, :3])
    # attitude: a rotation of rms angle sigma sqrt(3), the quaternion kept unit
    angles = [
        np.linalg.norm(
            pin.log3(pin.Quaternion(x).toRotationMatrix().T @ pin.Quaternion(y).toRotationMatrix())
        )
        for x, y in zip(clean.q[:, 3:7], a.q[:, 3:7], strict=True)
    ]
    assert np.degrees(np.sqrt(np.mean(np.square(angles)))) == pytest.approx(0.05 * np.sqrt(3), rel=0.08)
    assert np.allclose(np.linalg.norm(a.q[:, 3:7], axis=1), 1.0, atol=1e-12)


def test_base_attitude_noise_leaves_the_residual_unchanged():
    """In the LOCAL base frame M and C do not depend on the base pose, so an attitude error
    changes nothing in the momentum residual (up to roundoff)."""
    run = sampled_run(3)
    clean = sample_telemetry(*_run_arrays(run), rate_hz=100.0)
    tilted = sample_telemetry(*_run_arrays(run), rate_hz=100.0, attitude_noise_deg=2.0, seed=1)
    r0 = momentum_residual(robot(), clean.t, clean.q, clean.v, clean.tau_cmd, 5.0).r
    r1 = momentum_residual(robot(), tilted.t, tilted.q, tilted.v, tilted.tau_cmd, 5.0).r
    assert not np.array_equal(clean.q[:, 3:7], tilted.q[:, 3:7])
    assert np.abs(r1 - r0).max() < 1e-9 * np.abs(r0).max()


def test_bad_input_is_refused_with_what_is_allowed():
    arrays = _run_arrays(sampled_run())
    for rate in (0.0, -100.0, float("nan"), "fast"):
        with pytest.raises(InvalidArgumentError, match="rate_hz"):
            sample_telemetry(*arrays, rate_hz=rate)
    for key in NOISE:
        with pytest.raises(InvalidArgumentError, match=f"{key}=-0.1.*>= 0"):
            sample_telemetry(*arrays, rate_hz=100.0, **{key: -0.1})
    t, q, v, tau = arrays
    with pytest.raises(InvalidArgumentError, match=r"v.*shape"):
        sample_telemetry(t, q, v[:-1], tau, rate_hz=100.0)
    with pytest.raises(InvalidArgumentError, match="q"):
        Telemetry(t, q[:, :-1], v, tau)
    with pytest.raises(InvalidArgumentError, match="quaternion"):
        Telemetry(t, q * 2.0, v, tau)
    tel = Telemetry(t, q, v, tau)
    with pytest.raises(ValueError):
        tel.q[0, 0] = 1.0  # read-only
