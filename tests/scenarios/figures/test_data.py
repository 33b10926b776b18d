"""The numbers the scenario figures draw: attitudes and deflections against known rotations, accelerations."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from fsjf.robot.state import make_configuration
from fsjf.scenarios.figures.data import RunData, base_rpy_deg, deflection_deg, ee_rpy_deg


def test_base_attitude_and_deflection_of_known_rotations(ssrms_light):
    robot = ssrms_light
    rpy0 = np.array([0.3, -0.2, 0.5])
    axis = np.array([1.0, 2.0, -2.0]) / 3.0
    angles = np.radians([0.0, 10.0, 45.0, 120.0])
    r0 = pin.rpy.rpyToMatrix(rpy0)
    qs = []
    for angle in angles:
        rpy = pin.rpy.matrixToRpy(r0 @ pin.exp3(angle * axis))  # turned about a base-frame axis
        qs.append(make_configuration(robot, np.zeros(7), [0.0, 0.0, 0.0], rpy))
    qs = np.array(qs)
    assert np.allclose(deflection_deg(qs), np.degrees(angles), atol=1e-10)
    assert np.allclose(base_rpy_deg(qs)[0], np.degrees(rpy0), atol=1e-12)


def test_attitudes_are_unwrapped_over_time(ssrms_light):
    """A base yawing through +-180 deg: rpy jumps by 360 deg, the figures' values do not."""
    robot = ssrms_light
    yaws = np.radians(np.linspace(150.0, 210.0, 7))
    qs = np.array([make_configuration(robot, np.zeros(7), [0.0, 0.0, 0.0], [0.0, 0.0, y]) for y in yaws])
    assert np.allclose(base_rpy_deg(qs)[:, 2], np.degrees(yaws), atol=1e-10)
    ee_yaw = ee_rpy_deg(robot, qs)[:, 2]
    assert np.all(np.abs(np.diff(ee_yaw)) < 20.0)
    assert ee_yaw[-1] - ee_yaw[0] == pytest.approx(60.0, abs=1e-9)  # the arm turns with the base


def test_physics_accelerations_are_the_forward_dynamics_of_the_stored_torques(closed_loop_run):
    """Route 1: pin.aba on the stored tau; route 2: finite differences of the dense output."""
    robot, physics = closed_loop_run.robot, closed_loop_run.physics
    data = RunData(closed_loop_run)
    assert data.tracks == [data.physics] and data.physics.a.shape == (5, robot.nv)
    h = 1e-5
    for t, a in zip(physics.t[1:-1], data.physics.a[1:-1], strict=True):
        fd = (physics.state_at(t + h)[1] - physics.state_at(t - h)[1]) / (2 * h)
        assert np.allclose(a, fd, rtol=0.0, atol=1e-6 * np.abs(a).max())
    assert np.array_equal(data.positions(data.physics, [1]), np.degrees(physics.q[:, [7]]))
