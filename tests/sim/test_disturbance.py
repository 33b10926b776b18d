"""Bounded band-limited disturbances, and simulate_torque's disturbance argument."""

from __future__ import annotations

import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_Q_DEG

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError, ShapeError
from fsjf.robot.state import base_rotation, make_configuration
from fsjf.sim.disturbance import BandLimitedNoise, DisturbanceBounds, GeneralizedDisturbance, draw_disturbance
from fsjf.sim.simulate import simulate_torque


def test_noise_stays_within_its_bound_and_its_band():
    """|x| <= bound everywhere, and |x'| <= 2 pi f_c bound (Bernstein's inequality for a
    signal band-limited to f_c), checked by finite differences on a fine grid."""
    bounds, cutoff = np.array([0.5, 2.0, 0.0]), 0.7
    noise = BandLimitedNoise.draw(np.random.default_rng(1), bounds, cutoff, components=12)
    t = np.linspace(0.0, 200.0, 200_001)
    x = np.array([noise(tk) for tk in t[::10]])
    assert np.all(np.abs(x) <= bounds * (1 + 1e-12))
    assert np.abs(x[:, 1]).max() > 0.5 * bounds[1]  # it uses a good part of its bound
    dense = np.sum(
        noise.amplitudes[1][:, None]
        * np.sin(2 * np.pi * noise.frequencies_hz[1][:, None] * t + noise.phases_rad[1][:, None]),
        axis=0,
    )
    rate = np.diff(dense) / np.diff(t)
    assert np.abs(rate).max() <= 2 * math.pi * cutoff * bounds[1] * (1 + 1e-6)
    np.testing.assert_allclose(noise.bounds, bounds, rtol=1e-15)


def _constant(values) -> BandLimitedNoise:
    """A noise whose channels are the constants ``values`` (frequency 0, phase pi/2)."""
    values = np.asarray(values, float)[:, None]
    return BandLimitedNoise(values, np.zeros_like(values), np.full_like(values, math.pi / 2))


def test_generalized_force_layout(ssrms_light, rng):
    d = GeneralizedDisturbance(
        _constant([1.0, 2.0, 3.0]), _constant([-1.0, 0.5, 0.0]), _constant(np.arange(7.0))
    )
    q = make_configuration(ssrms_light, np.radians(PAPER_Q_DEG), [0, 0, 0], [0.3, -0.2, 1.1])
    tau = d(0.0, q)
    rot = base_rotation(q)
    np.testing.assert_allclose(rot @ tau[:3], [1.0, 2.0, 3.0], atol=1e-14)
    np.testing.assert_allclose(rot @ tau[3:6], [-1.0, 0.5, 0.0], atol=1e-14)
    np.testing.assert_array_equal(tau[6:], np.arange(7.0))


def _zero_control(part):
    return lambda t, q, v: np.zeros(len(part.active))


def test_base_wrench_changes_the_momentum_at_its_rate(ssrms_light):
    """A constant inertial force f and moment n: dP/dt = f; with f = 0, dL_G/dt = n."""
    robot = ssrms_light
    part = Partition.for_robot(robot, [1])
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG), [0, 0, 0], [0.1, 0.2, -0.3])
    zero = _constant(np.zeros(7))
    cases = [
        (np.array([2.0, -1.0, 0.5]), np.zeros(3)),
        (np.zeros(3), np.array([0.3, -0.7, 1.0])),
    ]
    for force, moment in cases:
        d = GeneralizedDisturbance(_constant(force), _constant(moment), zero)
        res = simulate_torque(
            robot,
            part,
            q0,
            np.zeros(robot.nv),
            (0.0, 3.0),
            _zero_control(part),
            t_eval=[0.0, 3.0],
            disturbance=d,
        )
        h = [
            pin.computeCentroidalMomentum(robot.model, robot.data, q, v).copy()
            for q, v in zip(res.q, res.v, strict=True)
        ]
        np.testing.assert_allclose(h[1].linear - h[0].linear, 3.0 * force, atol=1e-7)
        if not force.any():
            np.testing.assert_allclose(h[1].angular - h[0].angular, 3.0 * moment, atol=1e-7)
        assert res.metadata["disturbance"] is True


def test_no_disturbance_is_bit_identical(ssrms_light):
    """disturbance=None and a zero disturbance reproduce the run without the argument."""
    robot = ssrms_light
    part = Partition.for_robot(robot, [1])
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    control = lambda t, q, v: 5.0 * np.sin(t) * np.ones(len(part.active))  # noqa: E731
    kw = {"t_eval": np.linspace(0, 2, 7)}
    plain = simulate_torque(robot, part, q0, np.zeros(robot.nv), (0, 2), control, **kw)
    none = simulate_torque(robot, part, q0, np.zeros(robot.nv), (0, 2), control, disturbance=None, **kw)
    zero = simulate_torque(
        robot,
        part,
        q0,
        np.zeros(robot.nv),
        (0, 2),
        control,
        disturbance=lambda t, q, v: np.zeros(robot.nv),
        **kw,
    )
    for other in (none, zero):
        assert np.array_equal(plain.q, other.q) and np.array_equal(plain.v, other.v)
        assert np.array_equal(plain.tau, other.tau)
    assert "disturbance" not in none.metadata


def test_joint_disturbance_moves_a_free_swinging_joint(ssrms_light):
    """A torque on the passive joint alone, from rest: its initial acceleration is M^-1's."""
    robot = ssrms_light
    part = Partition.for_robot(robot, [1])
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    joint = np.zeros(7)
    joint[0] = 0.5
    d = GeneralizedDisturbance(_constant(np.zeros(3)), _constant(np.zeros(3)), _constant(joint))
    res = simulate_torque(
        robot,
        part,
        q0,
        np.zeros(robot.nv),
        (0.0, 1e-3),
        _zero_control(part),
        t_eval=[0.0, 1e-3],
        disturbance=d,
    )
    m = pin.crba(robot.model, robot.data, q0)
    m = np.triu(m) + np.triu(m, 1).T
    expected = np.linalg.solve(m, d(0.0, q0))
    np.testing.assert_allclose(res.v[1] / 1e-3, expected, rtol=1e-3, atol=1e-12)


def test_draws_are_seeded_and_bounded(ssrms_light):
    b = DisturbanceBounds(base_force_N=1.0, base_torque_Nm=0.2, joint_torque_Nm=0.5)
    d1 = draw_disturbance(ssrms_light, b, np.random.default_rng(5))
    d2 = draw_disturbance(ssrms_light, b, np.random.default_rng(5))
    q = make_configuration(ssrms_light, np.radians(PAPER_Q_DEG))
    for t in np.linspace(0, 50, 101):
        assert np.array_equal(d1(t, q), d2(t, q))
        w = d1.wrench_world(t)
        assert np.all(np.abs(w[:3]) <= 1.0 + 1e-12) and np.all(np.abs(w[3:]) <= 0.2 + 1e-12)
        assert np.all(np.abs(d1(t, q)[6:]) <= 0.5 + 1e-12)


def test_bad_input(ssrms_light):
    with pytest.raises(InvalidArgumentError):
        DisturbanceBounds(joint_torque_Nm=-1.0)
    with pytest.raises(InvalidArgumentError):
        DisturbanceBounds(cutoff_hz=0.0)
    with pytest.raises(InvalidArgumentError):
        BandLimitedNoise.draw(np.random.default_rng(0), [1.0], 1.0, components=0)
    part = Partition.for_robot(ssrms_light, [1])
    q0 = make_configuration(ssrms_light, np.radians(PAPER_Q_DEG))
    with pytest.raises(InvalidArgumentError, match="disturbance"):
        simulate_torque(ssrms_light, part, q0, np.zeros(13), (0, 1), _zero_control(part), disturbance=3)
    with pytest.raises(ShapeError, match="disturbance"):
        simulate_torque(
            ssrms_light,
            part,
            q0,
            np.zeros(13),
            (0, 1),
            _zero_control(part),
            disturbance=lambda t, q, v: np.zeros(5),
        )
