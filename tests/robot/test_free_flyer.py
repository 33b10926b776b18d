"""The free-flyer configuration ODE: ``dq/dt`` against Pinocchio's ``integrate``, normalization."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_state

from fsjf.errors import InvalidArgumentError
from fsjf.robot.free_flyer import configuration_rate, normalize_configuration, state_rate
from fsjf.robot.state import make_configuration


def test_configuration_rate_matches_pin_integrate(ssrms_light, rng):
    robot = ssrms_light
    q = make_configuration(robot, rng.uniform(-3, 3, 7), rng.uniform(-2, 2, 3), [0.4, -0.7, 2.0])
    v = rng.normal(size=robot.nv)
    h = 1e-6
    fd = (pin.integrate(robot.model, q, v * h) - pin.integrate(robot.model, q, -v * h)) / (2 * h)
    assert np.allclose(configuration_rate(q, v), fd, atol=1e-8)


def test_normalize_configuration_scales_only_the_quaternion(ssrms_light, rng):
    q = make_configuration(ssrms_light, rng.uniform(-3, 3, 7), [1.0, -2.0, 0.5], [0.4, -0.7, 2.0])
    scaled = q.copy()
    scaled[3:7] *= 3.7
    out = normalize_configuration(scaled)
    assert np.allclose(out, q, rtol=0.0, atol=1e-15)
    assert np.array_equal(out[:3], q[:3]) and np.array_equal(out[7:], q[7:])
    assert np.array_equal(scaled[3:7], 3.7 * q[3:7])  # the input is not modified


def test_normalize_configuration_refuses_a_zero_quaternion(ssrms_light):
    q = make_configuration(ssrms_light, np.zeros(7))
    q[3:7] = 0.0
    with pytest.raises(InvalidArgumentError, match=r"q\[3:7\]"):
        normalize_configuration(q)


def test_state_rate_stacks_the_configuration_rate_and_the_acceleration(ssrms, rng):
    q, v = random_state(ssrms, rng)
    a = rng.normal(size=ssrms.nv)
    out = state_rate(q, v, a)
    assert out.shape == (ssrms.nq + ssrms.nv,)
    np.testing.assert_array_equal(out[: ssrms.nq], configuration_rate(q, v))
    np.testing.assert_array_equal(out[ssrms.nq :], a)
