"""The PD figures' closed form against a numerical solution of the error dynamics (eq 82)."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from scipy.integrate import solve_ivp

from fsjf.scenarios import figures
from fsjf.scenarios.figures.data import RunData
from fsjf.scenarios.figures.pd_figures import closed_form_passive
from fsjf.scenarios.runner import run_scenario


@pytest.mark.parametrize(
    ("kp", "kd"), [(0.1, 0.5), (0.25, 1.0), (0.1, 1.2)], ids=["under", "critical", "over"]
)
def test_closed_form_solves_the_error_dynamics(kp, kd):
    """theta = target - e with e'' + kd e' + kp e = 0, e(0) = target - theta0, e'(0) = -rate0."""
    t = np.linspace(0.0, 30.0, 61)
    targets, theta0, rate0 = np.array([0.4, -1.0]), np.array([-0.3, 0.2]), np.array([0.05, -0.1])
    angle, accel_si = closed_form_passive(t, targets, theta0, rate0, kp, kd)
    assert angle.shape == accel_si.shape == (61, 2)

    def rhs(_, y):  # y = [theta, thetadot] per joint; thetaddot = -e'' = kd e' + kp e
        theta, rate = y[:2], y[2:]
        return np.concatenate([rate, -kd * rate + kp * (targets - theta)])

    sol = solve_ivp(rhs, (0.0, 30.0), np.concatenate([theta0, rate0]), t_eval=t, rtol=1e-12, atol=1e-12)
    theta, rate = sol.y[:2].T, sol.y[2:].T
    accel = -kd * rate + kp * (targets - theta)
    assert np.allclose(angle, theta, rtol=0.0, atol=1e-10)
    assert np.allclose(accel_si, accel, rtol=0.0, atol=1e-10)
    assert np.allclose(angle[0], theta0, rtol=0.0, atol=1e-14)


DATA = Path(__file__).parents[2] / "data"


@pytest.fixture(scope="module")
def prismatic_run():
    """PD regulation of the prismatic passive joint 3 of arm4_prismatic to 0.1 m."""
    return run_scenario(str(DATA / "prismatic-pd.toml"), robot=str(DATA / "arm4_prismatic.urdf"))


def test_a_prismatic_passive_joint_is_judged_and_drawn_in_metres(prismatic_run):
    summary = prismatic_run.summary
    [record] = summary["passive"]
    assert (record["joint"], record["unit"], record["target"]) == (3, "m", 0.1)
    q3 = prismatic_run.physics.q[-1, prismatic_run.robot.q_index(3)]  # the physics itself [m]
    assert record["final"] == pytest.approx(q3, abs=1e-12) and abs(q3 - 0.1) < 1e-3
    assert summary["task_met"] is True
    passive_axes, active_axes = [], []
    for name, collect in (("fig12_passive_pd.png", passive_axes), ("fig13_active_pd.png", active_axes)):
        fig = Figure()
        FigureCanvasAgg(fig)
        figures._BUILDERS[name](fig, RunData(prismatic_run))
        collect += [ax.get_ylabel() for ax in fig.axes if ax.get_ylabel()]
    assert passive_axes and all(re.search(r"\[m(/s|/s\$\^2\$)?\]", label) for label in passive_axes)
    assert not any("deg" in label for label in passive_axes)
    assert active_axes and not any("[m" in label for label in active_axes)  # joints 1, 2, 4: revolute
