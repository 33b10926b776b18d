"""Monitors: momentum and kinetic energy against Pinocchio's centroidal quantities, torque bookkeeping."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_state, rel_error

from fsjf.errors import ShapeError
from fsjf.sim.monitors import monitor
from fsjf.sim.results import SimulationResult


@pytest.fixture
def samples(ssrms_light, rng):
    """Five random states of the light arm with random generalized forces; joint 1 passive."""
    robot = ssrms_light
    states = [random_state(robot, rng) for _ in range(5)]
    q = np.array([s[0] for s in states])
    v = np.array([s[1] for s in states])
    tau = rng.normal(size=v.shape)
    meta = {"passive": [1], "active": [2, 3, 4, 5, 6, 7], "locked": []}
    return SimulationResult(t=np.arange(5.0), q=q, v=v, tau=tau, status=0, message="", metadata=meta)


def test_momentum_and_energy_by_a_second_route(ssrms_light, samples):
    """P = m v_com, L about a point = L about the CoM + (c - point) x P, T from Pinocchio."""
    robot = ssrms_light
    model, data = robot.model, robot.data
    point = np.array([3.0, -1.0, 2.0])
    mon = monitor(robot, samples, point=point)
    assert mon["momentum"].shape == (5, 6) and mon["kinetic_energy_J"].shape == (5,)
    for k, (q, v) in enumerate(zip(samples.q, samples.v, strict=True)):
        h_g = pin.computeCentroidalMomentum(model, data, q, v)  # about the CoM, inertial axes
        com = pin.centerOfMass(model, data, q, v)
        linear = robot.total_mass_kg() * data.vcom[0]
        assert rel_error(mon["momentum"][k, :3], linear) < 1e-12
        assert rel_error(h_g.linear, linear) < 1e-12
        assert rel_error(mon["momentum"][k, 3:], h_g.angular + np.cross(com - point, linear)) < 1e-12
        energy = pin.computeKineticEnergy(model, data, q, v)
        assert mon["kinetic_energy_J"][k] == pytest.approx(energy, rel=1e-12)


def test_drifts_are_the_largest_change_from_the_first_sample(ssrms_light, samples):
    mon = monitor(ssrms_light, samples)
    change = np.abs(mon["momentum"] - mon["momentum"][0])
    assert mon["momentum_drift"] == change.max()
    assert mon["linear_momentum_drift"] == change[:, :3].max()
    assert mon["angular_momentum_drift"] == change[:, 3:].max()


def test_torque_rows_and_active_power(ssrms_light, samples):
    mon = monitor(ssrms_light, samples)
    assert np.array_equal(mon["passive_torque_Nm"], samples.tau[:, [6]])
    assert np.array_equal(mon["base_wrench"], samples.tau[:, :6])
    power = np.einsum("ij,ij->i", samples.tau[:, 7:], samples.v[:, 7:])
    assert np.allclose(mon["active_power_W"], power, rtol=1e-14, atol=0.0)


def test_result_of_another_robot_is_refused(light_locked, samples):
    with pytest.raises(ShapeError, match="result.q"):
        monitor(light_locked, samples)
