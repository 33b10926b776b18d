"""The conserved spin of a free-swinging axisymmetric last body, and the turning bound of an
orientation tube (fsjf.motion.passive_spin)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest
from scipy.integrate import solve_ivp

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.passive_spin import (
    SpinAxis,
    body_spin,
    conserved_spin_axis,
    inverse_right_jacobian_bound,
    orientation_tube_turn_bound,
)
from fsjf.robot.model import load_robot
from fsjf.scenarios.joint_inputs import initial_configuration
from fsjf.scenarios.planners.task_reference import ee_trajectory, spin_turn_bound
from fsjf.scenarios.runner import scenario_robot
from fsjf.scenarios.spec import as_scenario
from fsjf.sim.simulate import simulate_torque
from tests.conftest import LIGHT_BASE

E_Z = np.array([0.0, 0.0, 1.0])


def _random_state(robot, rng, speed=0.3):
    q = pin.neutral(robot.model)
    q[7:] = rng.uniform(-2.5, 2.5, robot.nv - 6)
    v = rng.normal(scale=speed, size=robot.nv)
    return q, v


def _spins(robot, partition, joint, rng):
    """The body spin of ``joint`` along a run with random held active torques from a moving
    start: (start, largest change) [rad/s]."""
    q0, v0 = _random_state(robot, rng)
    torques = rng.normal(scale=20.0, size=(8, len(partition.active)))
    result = simulate_torque(
        robot, partition, q0, v0, (0.0, 4.0), lambda t, q, v: torques[min(int(t * 2.0), 7)],
        t_eval=np.linspace(0.0, 4.0, 41), rtol=1e-11, atol=1e-11,
    )  # fmt: skip
    assert result.success
    axis = SpinAxis(joint, E_Z, E_Z, 1.0)  # every SSRMS joint turns about its frame's z
    spins = np.array([body_spin(robot, axis, q, v) for q, v in zip(result.q, result.v, strict=True)])
    return spins[0], float(np.abs(spins - spins[0]).max())


def test_ssrms_joint_7_is_the_only_conserved_spin():
    robot = load_robot(**LIGHT_BASE)
    found = {j: conserved_spin_axis(robot, Partition.for_robot(robot, [j])) for j in range(1, 8)}
    assert [j for j, axis in found.items() if axis is not None] == [7]
    axis = found[7]
    np.testing.assert_allclose(axis.axis_joint, E_Z, atol=1e-12)
    np.testing.assert_allclose(axis.axis_ee, E_Z, atol=1e-12)  # the ee frame is DH frame 7
    assert axis.axial_inertia_kg_m2 == pytest.approx(0.0531)
    both = conserved_spin_axis(robot, Partition.for_robot(robot, [2, 7]))
    assert both is not None and both.joint == 7


def test_spin_of_passive_joint_7_is_conserved_and_joint_6s_is_not(rng):
    """Momentum-like conservation under the physics: whatever the active torques and the base
    do, link 7's spin about z7 keeps its starting value; link 6's (not the last body) does not."""
    robot = load_robot(**LIGHT_BASE)
    start, change = _spins(robot, Partition.for_robot(robot, [7]), 7, rng)
    assert abs(start) > 0.05  # a moving start: the spin is conserved, not just zero
    assert change < 1e-8 * max(1.0, abs(start))  # measured 2.4e-11 rad/s
    _, change_6 = _spins(robot, Partition.for_robot(robot, [6]), 6, rng)
    assert change_6 > 1e-3


def test_a_lopsided_last_link_breaks_the_axisymmetry_and_the_conservation(rng):
    robot = load_robot(**LIGHT_BASE)
    jid = robot.model.getJointId(robot.joint_names[6])
    old = robot.model.inertias[jid]
    robot.model.inertias[jid] = pin.Inertia(old.mass, old.lever, np.diag([1.275, 0.4, 0.0531]))
    partition = Partition.for_robot(robot, [7])
    assert conserved_spin_axis(robot, partition) is None
    _, change = _spins(robot, partition, 7, rng)
    assert change > 1e-4


def test_inverse_right_jacobian_bound_holds_and_is_tight(rng):
    """Two routes: the bound against pinocchio's Jlog3 (J_r^-1) inside |phi| <= delta, and on
    the sphere |phi| = delta the norm's closed form sqrt(delta^2 / 4 + c^2 delta^4)."""
    for delta in (1e-4, math.radians(0.1), 0.3, 1.0, math.pi / 2):
        k = inverse_right_jacobian_bound(delta)
        c = (k - delta / 2.0) / delta**2
        for _ in range(100):
            direction = rng.normal(size=3)
            direction /= np.linalg.norm(direction)
            inside = direction * delta * rng.uniform(0.0, 1.0)
            assert np.linalg.norm(pin.Jlog3(pin.exp3(inside)) - np.eye(3), 2) <= k * (1.0 + 1e-9)
            on_sphere = np.linalg.norm(pin.Jlog3(pin.exp3(direction * delta)) - np.eye(3), 2)
            assert on_sphere == pytest.approx(math.sqrt(delta**2 / 4.0 + c**2 * delta**4), rel=1e-6)
        assert c == pytest.approx(1.0 / 12.0, rel=0.1)
    for bad in (0.0, -0.1, 2.0, math.nan):
        with pytest.raises(InvalidArgumentError):
            inverse_right_jacobian_bound(bad)


def _coning(a: float, omega: float, duration: float):
    """A zero-spin motion (body rate a omega (cos, sin, 0)) that stays within a of a turn about
    z at rate a^2 omega / 2: (times, its rotations, the reference's, its turning W)."""

    def rhs(t, y):
        rate = a * omega * np.array([math.cos(omega * t), math.sin(omega * t), 0.0])
        return (y.reshape(3, 3) @ pin.skew(rate)).ravel()

    times = np.linspace(0.0, duration, int(duration * omega * 20) + 1)
    start = pin.exp3(np.array([0.0, -a, 0.0]))  # centres the cone on the reference
    sol = solve_ivp(
        rhs, (0.0, duration), start.ravel(), t_eval=times, rtol=1e-11, atol=1e-12, method="DOP853"
    )
    rotations = sol.y.T.reshape(-1, 3, 3)
    reference = np.array([pin.exp3(E_Z * 0.5 * a * a * omega * t) for t in times])
    return times, rotations, reference, a * omega * duration


def test_a_chattering_motion_meets_the_bound_and_nearly_attains_it():
    """The bound holds for an actual spin-free motion inside its tube, within 30 % of it."""
    times, motion, reference, turned = _coning(0.01, 200.0, 10.0)
    errors = [np.linalg.norm(pin.log3(r.T @ m)) for r, m in zip(reference, motion, strict=True)]
    tube = max(errors)
    assert tube == pytest.approx(0.01, rel=0.01)
    bound = orientation_tube_turn_bound(
        SpinAxis(7, E_Z, E_Z, 1.0), reference, times, tube, start_error_rad=errors[0]
    )
    assert bound.reference_turn_about_axis_rad == pytest.approx(0.1, rel=1e-9)  # a^2 omega T / 2
    assert bound.least_turn_rad > 10.0
    assert bound.least_turn_rad <= turned <= 1.3 * bound.least_turn_rad


def test_turn_bound_closed_form_and_limits():
    axis = SpinAxis(7, E_Z, E_Z, 1.0)
    times = np.linspace(0.0, 10.0, 11)
    about = lambda angle: np.array([pin.exp3(E_Z * angle * t / 10.0) for t in times])  # noqa: E731
    delta = math.radians(0.1)
    k = inverse_right_jacobian_bound(delta)
    bound = orientation_tube_turn_bound(axis, about(0.5), times, delta)
    assert bound.least_turn_rad == pytest.approx((0.5 - delta - delta * 0.5) / k - 0.5, rel=1e-12)
    assert bound.least_mean_rate_rad_s == pytest.approx(bound.least_turn_rad / 10.0)
    # a spin equal to the reference's rate needs no chattering; a tube wider than the turn neither
    assert orientation_tube_turn_bound(axis, about(0.5), times, delta, spin_rad_s=0.05).least_turn_rad == 0.0
    assert orientation_tube_turn_bound(axis, about(0.5), times, 0.6).least_turn_rad == 0.0
    sideways = np.array([pin.exp3(np.array([1.0, 0.0, 0.0]) * 0.5 * t / 10.0) for t in times])
    assert orientation_tube_turn_bound(axis, sideways, times, delta).least_turn_rad == 0.0
    with pytest.raises(InvalidArgumentError):
        orientation_tube_turn_bound(axis, about(0.5), times[::-1], delta)


def test_track_ee_with_joint_7_needs_the_turn_of_the_closed_form():
    """Two routes: the scenario's bound against the geodesic's axis-angle computed here from
    the ee's start and the scenario's target orientation."""
    scenario = as_scenario("track-ee")
    robot = scenario_robot(scenario)
    q0 = initial_configuration(robot, scenario)
    partition = Partition.for_robot(robot, [7])
    trajectory = ee_trajectory(robot, scenario.plan, q0, scenario.duration_s)
    bound = spin_turn_bound(robot, partition, scenario, q0, trajectory)
    pin.framesForwardKinematics(robot.model, robot.data, q0)
    start = robot.data.oMf[robot.ee_frame_id].rotation
    target = pin.rpy.rpyToMatrix(np.radians(scenario.plan["ee_target_rpy_deg"]))
    axis_angle = pin.log3(start.T @ target)
    assert bound.reference_turn_about_axis_rad == pytest.approx(axis_angle[2], rel=1e-9)
    assert bound.reference_turn_rad == pytest.approx(np.linalg.norm(axis_angle), rel=1e-9)
    delta = math.radians(scenario.targets["ee_orientation_path_deviation_deg"])
    closed = (abs(axis_angle[2]) - delta - delta * np.linalg.norm(axis_angle)) / inverse_right_jacobian_bound(
        delta
    )
    assert bound.least_turn_rad == pytest.approx(closed - np.linalg.norm(axis_angle), rel=1e-9)
    assert bound.least_mean_rate_rad_s > 20.0  # rad/s: 7 joints at 0.5 rad/s add at most 3.5
    assert spin_turn_bound(robot, Partition.for_robot(robot, [6]), scenario, q0, trajectory) is None
    wide = dataclasses.replace(
        scenario, targets={**scenario.targets, "ee_orientation_path_deviation_deg": 120.0}
    )
    assert (
        spin_turn_bound(robot, partition, wide, q0, trajectory) is None
    )  # a tube that wide absorbs any turn
    line = as_scenario("track-ee-and-regulate")  # no orientation reference
    assert spin_turn_bound(robot, partition, line, q0, ee_trajectory(robot, line.plan, q0, 40.0)) is None
