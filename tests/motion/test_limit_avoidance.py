"""Eq 78's joint-range term: zeta against the criterion's finite difference, its direction, and
that it leaves the passive joints' PD error dynamics alone while it moves the active joints."""

from __future__ import annotations

import numpy as np
import pytest

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.limit_avoidance import JointRangeNullSpace
from fsjf.motion.passive_pd import PassivePD, constant_reference, pd_error_closed_form
from fsjf.robot.state import make_configuration
from fsjf.sim.simulate import simulate_torque

#: pd-regulate's start: joint 2 at -170 deg and joint 6 at 170 deg, 10 deg from their limits.
Q0_DEG = [-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0]


def _criterion(theta, lower, upper):
    """H = sum (u - l)^2 / (4 (u - theta)(theta - l)), written out here."""
    return float(np.sum((upper - lower) ** 2 / (4.0 * (upper - theta) * (theta - lower))))


def test_zeta_is_minus_gain_times_the_criterion_gradient_minus_damping_times_the_rates(ssrms, rng):
    part = Partition.for_robot(ssrms, [1])
    term = JointRangeNullSpace(ssrms, part, gain=0.03, damping=0.7)
    lower = np.array([ssrms.limits.position_range_rad(j)[0] for j in part.active])
    upper = np.array([ssrms.limits.position_range_rad(j)[1] for j in part.active])
    for _ in range(5):
        theta = rng.uniform(0.9 * lower, 0.9 * upper)
        q = make_configuration(ssrms, np.concatenate([[0.3], theta]))
        v = rng.normal(scale=0.2, size=ssrms.nv)
        h = 1e-6
        gradient = np.array(
            [
                (_criterion(theta + h * e, lower, upper) - _criterion(theta - h * e, lower, upper)) / (2 * h)
                for e in np.eye(6)
            ]
        )
        expected = -0.03 * gradient - 0.7 * v[part.active_indices]
        np.testing.assert_allclose(term(0.0, q, v), expected, rtol=1e-6, atol=1e-9)
    # at rest it pushes each joint toward mid-range: joint 2 (-170 deg) up, joint 6 (170 deg) down
    q0 = make_configuration(ssrms, np.radians(Q0_DEG))
    zeta = term(0.0, q0, np.zeros(ssrms.nv))
    theta0 = q0[[ssrms.q_index(j) for j in part.active]]
    assert (np.sign(zeta) == -np.sign(theta0))[theta0 != 0.0].all()
    k2, k6 = part.active.index(2), part.active.index(6)
    assert min(abs(zeta[k2]), abs(zeta[k6])) > 10 * abs(zeta[part.active.index(4)])  # near a limit: steep


def test_the_term_leaves_the_passive_error_dynamics_and_moves_the_active_joints(ssrms):
    """Eq 82 with eq 56: the null-space term acts in the null space of M_PA, so joint 1 follows
    e'' + K_D e' + K_P e = 0 with and without it (to integrator precision), while the active
    joints near a limit are driven toward mid-range instead of toward the limit."""
    part = Partition.for_robot(ssrms, [1])
    q0 = make_configuration(ssrms, np.radians(Q0_DEG))
    target, kp, kd, total = np.radians(-30.0), 0.1, 0.5, 4.0
    t = np.linspace(0.0, total, 41)
    runs = {}
    for name, zeta in (("paper", None), ("range", JointRangeNullSpace(ssrms, part))):
        pd = PassivePD(ssrms, part, constant_reference([target]), kp=kp, kd=kd, null_space=zeta)
        runs[name] = simulate_torque(
            ssrms, part, q0, np.zeros(ssrms.nv), (0.0, total), pd, t_eval=t, rtol=1e-11, atol=1e-11
        )
        assert runs[name].success
    j1, j2 = ssrms.q_index(1), ssrms.q_index(2)
    closed = target - pd_error_closed_form(t, target - q0[j1], 0.0, kp, kd)
    for run in runs.values():
        np.testing.assert_allclose(run.q[:, j1], closed, atol=1e-8)
    np.testing.assert_allclose(runs["range"].q[:, j1], runs["paper"].q[:, j1], atol=1e-8)
    # the term did act: joint 2 heads away from its -180 deg limit, the paper's law toward it
    assert runs["range"].q[-1, j2] - q0[j2] > np.radians(1.0)
    assert runs["paper"].q[-1, j2] - q0[j2] < -np.radians(1.0)


@pytest.mark.parametrize(("keyword", "value"), [("gain", -1.0), ("damping", float("nan")), ("gain", "x")])
def test_bad_gains_are_refused_naming_them(ssrms, keyword, value):
    part = Partition.for_robot(ssrms, [1])
    with pytest.raises(InvalidArgumentError, match=keyword):
        JointRangeNullSpace(ssrms, part, **{keyword: value})


def test_the_summary_names_the_gains(ssrms):
    term = JointRangeNullSpace(ssrms, Partition.for_robot(ssrms, [1]), gain=0.02, damping=0.4)
    assert term.to_dict()["gain_rad2_s2"] == 0.02 and term.to_dict()["damping_per_s"] == 0.4
    assert "k_H = 0.02" in term.describe() and "c = 0.4" in term.describe()
