"""Paper state <-> Pinocchio (q, v): exact round trips, and the frame of the base twist."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_state

from fsjf.errors import NonFiniteError, ShapeError
from fsjf.robot.state import (
    PaperState,
    base_rotation,
    base_twist_world_from_local,
    make_configuration,
    paper_from_pinocchio,
    pinocchio_from_paper,
    rotation_angle_rad,
)


def _random_paper_state(rng, n=7):
    return PaperState(
        base_position_m=rng.uniform(-1, 1, 3),
        base_rpy_rad=rng.uniform(-np.pi, np.pi, 3) * [1, 0.49, 1],
        joint_angles_rad=rng.uniform(-np.pi, np.pi, n),
        base_twist_world=rng.normal(size=6),
        joint_rates_rad_s=rng.normal(size=n),
    )


def test_paper_to_pinocchio_round_trip(ssrms, rng):
    for _ in range(100):
        s = _random_paper_state(rng)
        q, v = pinocchio_from_paper(ssrms, s)
        back = paper_from_pinocchio(ssrms, q, v)
        for field in (
            "base_position_m",
            "base_rpy_rad",
            "joint_angles_rad",
            "base_twist_world",
            "joint_rates_rad_s",
        ):
            np.testing.assert_allclose(getattr(back, field), getattr(s, field), rtol=0, atol=1e-13)


def test_pinocchio_to_paper_round_trip(ssrms, rng):
    for _ in range(100):
        q, v = random_state(ssrms, rng)
        q2, v2 = pinocchio_from_paper(ssrms, paper_from_pinocchio(ssrms, q, v))
        # a quaternion and its negative are one attitude: compare rotations
        np.testing.assert_allclose(base_rotation(q2), base_rotation(q), atol=1e-13)
        np.testing.assert_allclose(q2[np.r_[0:3, 7:14]], q[np.r_[0:3, 7:14]], atol=1e-13)
        np.testing.assert_allclose(v2, v, atol=1e-13)


def test_world_twist_is_the_velocity_of_the_base_origin(ssrms, rng):
    """v_0 world = d r_0 / dt: check against a finite difference of pin.integrate."""
    q, v = random_state(ssrms, rng)
    dt = 1e-7
    q_next = pin.integrate(ssrms.model, q, v * dt)
    s = paper_from_pinocchio(ssrms, q, v)
    np.testing.assert_allclose((q_next[:3] - q[:3]) / dt, s.base_twist_world[:3], rtol=1e-5)
    np.testing.assert_allclose(base_twist_world_from_local(q) @ v[:6], s.base_twist_world)
    rot_dot = (base_rotation(q_next) - base_rotation(q)) / dt
    omega_world = pin.unSkew(rot_dot @ base_rotation(q).T)
    np.testing.assert_allclose(omega_world, s.base_twist_world[3:], rtol=1e-5, atol=1e-6)


def test_rpy_convention_is_pin_rpy(ssrms):
    q = make_configuration(ssrms, np.zeros(7), base_rpy_rad=[0.1, 0.2, 0.3])
    np.testing.assert_allclose(base_rotation(q), pin.rpy.rpyToMatrix(0.1, 0.2, 0.3), atol=1e-15)


def test_bad_states(ssrms):
    with pytest.raises(ShapeError, match="joint_angles_rad"):
        make_configuration(ssrms, np.zeros(6))
    with pytest.raises(NonFiniteError, match="joint_angles_rad"):
        make_configuration(ssrms, [0, 0, np.nan, 0, 0, 0, 0])
    with pytest.raises(NonFiniteError, match=r"^v holds NaN"):
        paper_from_pinocchio(ssrms, pin.neutral(ssrms.model), np.full(13, np.inf))


def test_non_unit_quaternion_is_refused(ssrms):
    from fsjf.coupling.terms import mass_matrix
    from fsjf.errors import InvalidArgumentError

    q = make_configuration(ssrms, np.zeros(7))
    q[3:7] *= 3.0
    with pytest.raises(InvalidArgumentError, match=r"q\[3:7\].*norm 3"):
        mass_matrix(ssrms, q)


def test_make_configuration_degree_and_mapping_forms(ssrms):
    from fsjf.errors import InvalidArgumentError, JointNumberError

    deg = np.array([-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0])
    q_rad = make_configuration(ssrms, np.radians(deg), base_rpy_rad=np.radians([10.0, -5.0, 30.0]))
    q_deg = make_configuration(ssrms, joint_angles_deg=deg, base_rpy_deg=[10.0, -5.0, 30.0])
    assert np.array_equal(q_rad, q_deg)
    q_map = make_configuration(ssrms, joint_angles_deg={k + 1: x for k, x in enumerate(deg) if x != 0.0})
    assert np.allclose(q_map, make_configuration(ssrms, joint_angles_deg=deg), rtol=0, atol=1e-15)
    with pytest.raises(InvalidArgumentError, match="not both"):
        make_configuration(ssrms, np.radians(deg), joint_angles_deg=deg)
    with pytest.raises(JointNumberError, match="joint_angles_deg key=8"):
        make_configuration(ssrms, joint_angles_deg={8: 1.0})


@pytest.mark.parametrize("angle", [0.0, 1e-7, 0.3, 2.0, np.pi - 1e-6])
def test_rotation_angle_is_the_angle_of_the_relative_axis_angle_rotation(angle):
    """Closed form: r_b = r_a Exp(angle u) is turned by ``angle`` from r_a, for any r_a and
    unit u, in either order; a second route, the quaternions' 2 acos |<q_a, q_b>|."""
    rng = np.random.default_rng(3)
    r_a = pin.exp3(rng.normal(size=3))
    axis = rng.normal(size=3)
    axis /= np.linalg.norm(axis)
    r_b = r_a @ pin.exp3(angle * axis)
    assert rotation_angle_rad(r_a, r_b) == pytest.approx(angle, abs=1e-9)
    assert rotation_angle_rad(r_b, r_a) == pytest.approx(angle, abs=1e-9)
    q_a, q_b = pin.Quaternion(r_a).coeffs(), pin.Quaternion(r_b).coeffs()
    by_quaternions = 2.0 * np.arccos(min(1.0, abs(float(q_a @ q_b))))
    assert rotation_angle_rad(r_a, r_b) == pytest.approx(by_quaternions, abs=1e-6)
