"""The PD figures' closed form against a numerical solution of the error dynamics (eq 82)."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import solve_ivp

from fsjf.scenarios.figures.pd_figures import closed_form_passive_deg


@pytest.mark.parametrize(
    ("kp", "kd"), [(0.1, 0.5), (0.25, 1.0), (0.1, 1.2)], ids=["under", "critical", "over"]
)
def test_closed_form_solves_the_error_dynamics(kp, kd):
    """theta = target - e with e'' + kd e' + kp e = 0, e(0) = target - theta0, e'(0) = -rate0."""
    t = np.linspace(0.0, 30.0, 61)
    targets, theta0, rate0 = np.array([0.4, -1.0]), np.array([-0.3, 0.2]), np.array([0.05, -0.1])
    angle_deg, accel_deg = closed_form_passive_deg(t, targets, theta0, rate0, kp, kd)
    assert angle_deg.shape == accel_deg.shape == (61, 2)

    def rhs(_, y):  # y = [theta, thetadot] per joint; thetaddot = -e'' = kd e' + kp e
        theta, rate = y[:2], y[2:]
        return np.concatenate([rate, -kd * rate + kp * (targets - theta)])

    sol = solve_ivp(rhs, (0.0, 30.0), np.concatenate([theta0, rate0]), t_eval=t, rtol=1e-12, atol=1e-12)
    theta, rate = sol.y[:2].T, sol.y[2:].T
    accel = -kd * rate + kp * (targets - theta)
    assert np.allclose(angle_deg, np.degrees(theta), rtol=0.0, atol=1e-8)
    assert np.allclose(accel_deg, np.degrees(accel), rtol=0.0, atol=1e-8)
    assert np.allclose(angle_deg[0], np.degrees(theta0), rtol=0.0, atol=1e-12)
