"""The PD law of eq 82: exact on the true physics, closed-form error dynamics."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import random_state
from scipy.integrate import solve_ivp

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.passive_pd import PassivePD, constant_reference, pd_error_closed_form, settling_time


@pytest.mark.parametrize(("kp", "kd"), [(0.1, 0.5), (0.04, 0.4), (0.02, 1.0)])
def test_closed_form_solves_the_ode(kp, kd):
    """Under-, critically and over-damped: compare with a numerical solution."""
    t = np.linspace(0, 40, 201)
    sol = solve_ivp(
        lambda _, y: [y[1], -kd * y[1] - kp * y[0]], (0, 40), [0.35, -0.1], t_eval=t, rtol=1e-12, atol=1e-14
    )
    np.testing.assert_allclose(pd_error_closed_form(t, 0.35, -0.1, kp, kd), sol.y[0], atol=1e-9)


def test_settling_time():
    t = np.linspace(0, 10, 11)
    err = np.array([5, 4, 3, 2, 1, 0.5, 0.05, 0.2, 0.05, 0.01, 0.0])
    assert settling_time(t, err, 0.1) == 8.0
    assert settling_time(t, np.full(11, 1.0), 0.1) is None
    assert settling_time(t, np.zeros(11), 0.1) == 0.0


def _passive_acceleration(robot, part, q, v, tau_a):
    tau = np.zeros(robot.nv)
    tau[part.active_indices] = tau_a
    return pin.aba(robot.model, robot.data, q, v, tau)[part.passive_indices]


def _sine_reference(p):
    """A moving reference for p passive joints: theta_d = -0.5 + 0.2 sin(0.7 t + 0.5 + k) [rad]."""
    phase = 0.5 + np.arange(p)

    def reference(t):
        arg = 0.7 * t + phase
        return -0.5 + 0.2 * np.sin(arg), 0.14 * np.cos(arg), -0.098 * np.sin(arg)

    return reference


def _eq_82(robot, part, reference, kp, kd, t, q, v):
    """Eq 82 written here: thetaddot_d + K_D (thetadot_d - thetadot_P) + K_P (theta_d - theta_P)."""
    theta_d, rate_d, acc_d = reference(t)
    theta = q[[robot.q_index(j) for j in part.passive]]
    rate = v[part.passive_indices]
    return acc_d + kd * (rate_d - rate) + kp * (theta_d - theta)


@pytest.mark.parametrize("passive", [[1], [1, 4], [2, 5]])
def test_exact_pd_produces_the_commanded_passive_acceleration(ssrms_light, rng, passive):
    """On the true zero-torque dynamics (pin.aba) the passive joints do what eq 82 (written
    in the test, along a moving reference) asks."""
    robot = ssrms_light
    part = Partition.for_robot(robot, passive)
    reference = _sine_reference(len(passive))
    kp, kd = 0.1, 0.5
    pd = PassivePD(robot, part, reference, kp=kp, kd=kd)
    for t in (0.0, 1.3, 2.9, 4.1, 7.7):
        q, v = random_state(robot, rng, velocity_scale=0.2)
        wanted = _eq_82(robot, part, reference, kp, kd, t, q, v)
        got = _passive_acceleration(robot, part, q, v, pd(t, q, v))
        np.testing.assert_allclose(got, wanted, rtol=1e-8, atol=1e-10)
        # every term of eq 82 is far above the tolerance, so a wrong sign or gain shows
        theta_d, rate_d, acc_d = reference(t)
        theta = q[[robot.q_index(j) for j in passive]]
        for term in (acc_d, kd * (rate_d - v[part.passive_indices]), kp * (theta_d - theta)):
            assert np.abs(term).min() > 1e-3
        np.testing.assert_allclose(pd.desired_passive_acceleration(t, q, v), wanted, rtol=1e-12)


def test_paper_pd_misses_on_light_base(ssrms_light, rng):
    robot = ssrms_light
    part = Partition.for_robot(robot, [1])
    pd = PassivePD(robot, part, constant_reference([-0.5]), kp=0.1, kd=0.5, form="paper")
    q, v = random_state(robot, rng, velocity_scale=0.2)
    wanted = pd.desired_passive_acceleration(0.0, q, v)
    got = _passive_acceleration(robot, part, q, v, pd(0.0, q, v))
    assert abs(got[0] - wanted[0]) > 1e-3 * abs(wanted[0])


def test_null_space_term_keeps_the_passive_acceleration(ssrms_light, rng):
    robot = ssrms_light
    part = Partition.for_robot(robot, [1])
    zeta = rng.normal(size=6)
    plain = PassivePD(robot, part, constant_reference([-0.5]), 0.1, 0.5)
    redundant = PassivePD(robot, part, constant_reference([-0.5]), 0.1, 0.5, null_space=lambda t, q, v: zeta)
    q, v = random_state(robot, rng, velocity_scale=0.2)
    acc_plain, _ = plain.active_acceleration(0.0, q, v)
    acc_red, tau_red = redundant.active_acceleration(0.0, q, v)
    assert np.linalg.norm(acc_red - acc_plain) > 1e-3
    np.testing.assert_allclose(
        _passive_acceleration(robot, part, q, v, tau_red),
        _eq_82(robot, part, constant_reference([-0.5]), 0.1, 0.5, 0.0, q, v),
        rtol=1e-8,
        atol=1e-10,
    )


def test_bad_gains(ssrms_light):
    part = Partition.for_robot(ssrms_light, [1])
    with pytest.raises(InvalidArgumentError, match="kp"):
        PassivePD(ssrms_light, part, constant_reference([0.0]), kp=-1.0, kd=0.5)
    with pytest.raises(InvalidArgumentError, match="form"):
        PassivePD(ssrms_light, part, constant_reference([0.0]), kp=1.0, kd=0.5, form="nope")


def test_closed_loop_pd_on_a_light_base_tells_the_forms_apart(ssrms_light):
    """On the true zero-torque physics (pin.aba, scipy), the exact form meets the closed form
    of e'' + K_D e' + K_P e = 0; the paper's eq 49 does not on the 100 kg base."""
    from fsjf.robot.state import make_configuration
    from fsjf.sim.simulate import simulate_torque

    robot = ssrms_light
    part = Partition.for_robot(robot, [1])
    q0 = make_configuration(robot, np.radians([-50, -170, 150, -60, 130, 170, 0]))
    kp, kd, target, total = 0.1, 0.5, np.radians(-30.0), 20.0
    t = np.linspace(0.0, total, 201)
    closed = pd_error_closed_form(t, target - q0[robot.q_index(1)], 0.0, kp, kd)
    deviation = {}
    for form in ("exact", "paper"):
        pd = PassivePD(robot, part, constant_reference([target]), kp=kp, kd=kd, form=form)
        run = simulate_torque(
            robot, part, q0, np.zeros(robot.nv), (0.0, total), pd, t_eval=t, rtol=1e-11, atol=1e-11
        )
        assert run.success
        deviation[form] = np.degrees(np.abs(target - run.q[:, robot.q_index(1)] - closed).max())
    assert deviation["exact"] < 1e-6
    assert deviation["paper"] > 0.1
