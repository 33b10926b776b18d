"""First-order planning: task solutions, momentum along plans, damping and warnings."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import PAPER_Q_DEG, mass_matrix

from fsjf.coupling.first_order import NoExactFirstOrderRelation
from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.first_order_planner import plan_first_order, solve_task
from fsjf.robot.state import make_configuration


def test_solve_task_closed_forms(rng):
    j = rng.normal(size=(4, 6))
    v = rng.normal(size=4)
    rates = solve_task(j, v)
    np.testing.assert_allclose(j @ rates, v, atol=1e-12)  # full row rank: task met exactly
    phidot = rng.normal(size=6)
    with_null = solve_task(j, v, null_velocity=phidot)
    np.testing.assert_allclose(j @ with_null, v, atol=1e-12)  # eq 44: null space leaves the task
    assert np.linalg.norm(with_null - rates) > 1e-3
    # damped least squares: the closed form of min |J x - v|^2 + d^2 |x|^2
    d = 0.3
    damped = solve_task(j, v, damping=d)
    normal = np.linalg.solve(j.T @ j + d**2 * np.eye(6), j.T @ v)
    np.testing.assert_allclose(damped, normal, atol=1e-12)


def test_weighted_least_norm_closed_form(rng):
    """``weights``: W^-1 J^T (J W^-1 J^T)^-1 v, which meets the task and has the least
    thetadot^T W thetadot of all the solutions; unit weights give the plain solution."""
    j = rng.normal(size=(4, 6))
    v = rng.normal(size=4)
    w = rng.uniform(1.0, 50.0, size=6)
    rates = solve_task(j, v, weights=w)
    winv = np.diag(1.0 / w)
    np.testing.assert_allclose(rates, winv @ j.T @ np.linalg.solve(j @ winv @ j.T, v), atol=1e-12)
    np.testing.assert_allclose(j @ rates, v, atol=1e-12)
    null = np.eye(6) - np.linalg.pinv(j) @ j
    for _ in range(10):  # any other solution costs more in the W norm
        other = rates + null @ rng.normal(size=6)
        assert other @ (w * other) > rates @ (w * rates)
    np.testing.assert_allclose(solve_task(j, v, weights=np.ones(6)), solve_task(j, v), atol=1e-12)
    d = 0.3  # damped: the closed form of min |J x - v|^2 + d^2 x^T W x
    damped = solve_task(j, v, damping=d, weights=w)
    np.testing.assert_allclose(damped, np.linalg.solve(j.T @ j + d**2 * np.diag(w), j.T @ v), atol=1e-12)


def _quintic(t, total, start, end):
    s = t / total
    return start + (end - start) * (10 * s**3 - 15 * s**4 + 6 * s**5), (end - start) * (
        30 * s**2 - 60 * s**3 + 30 * s**4
    ) / total


@pytest.mark.parametrize("form", ["paper", "exact"])
def test_passive_regulation_plan(ssrms_light, form):
    robot = ssrms_light
    part = Partition.for_robot(robot, [1])
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    start, end, total = np.radians(-50), np.radians(-30), 10.0
    iq = robot.q_index(1)

    def task(t, q):
        theta, rate = _quintic(t, total, start, end)
        return np.array([rate + 2.0 * (theta - q[iq])])

    plan = plan_first_order(robot, part, q0, ["passive"], task, total, form=form, steps=100)
    assert plan.q[-1, iq] == pytest.approx(end, abs=1e-4)
    assert plan.form == form and plan.damping == 0.0 and plan.warnings == []
    for q, v in zip(plan.q[::10], plan.v[::10], strict=True):
        m = mass_matrix(robot, q)
        np.testing.assert_allclose(m[:6] @ v, 0.0, atol=1e-9 * np.abs(m[:6]).max())  # eq 13
        if form == "exact":  # free-swinging joint: its generalized momentum stays zero
            assert abs(m[robot.v_index(1)] @ v) < 1e-9 * np.abs(m).max()


def test_exact_plan_refuses_nonconserving_joint(ssrms_light):
    part = Partition.for_robot(ssrms_light, [1, 4])
    q0 = make_configuration(ssrms_light, np.radians(PAPER_Q_DEG))
    with pytest.raises(NoExactFirstOrderRelation, match=r"\[4\]"):
        plan_first_order(
            ssrms_light, part, q0, ["passive"], lambda t, q: np.zeros(2), 1.0, form="exact", steps=2
        )


def test_low_index_warns_and_damping_is_recorded(ssrms):
    """With the 1e6 kg base, w_bA is ~1e-12: commanding the base rotation warns."""
    part = Partition.for_robot(ssrms, [1])
    q0 = make_configuration(ssrms, np.radians(PAPER_Q_DEG))
    plan = plan_first_order(
        ssrms,
        part,
        q0,
        ["base_angular"],
        lambda t, q: np.array([0.0, 0.0, 1e-6]),
        1.0,
        form="paper",
        steps=2,
        damping=1e-3,
        index_warning=1e-4,
    )
    assert plan.damping == 1e-3
    assert plan.warnings and "near-singular" in plan.warnings[0]


def test_bad_arguments(ssrms_light):
    part = Partition.for_robot(ssrms_light, [1])
    q0 = make_configuration(ssrms_light, np.radians(PAPER_Q_DEG))
    for kwargs, needle in (
        ({"steps": 0}, "steps"),
        ({"damping": -1.0}, "damping"),
        ({"form": "approx"}, "form"),
        ({"limit_weighting": "yes"}, "limit_weighting"),
    ):
        with pytest.raises(InvalidArgumentError, match=needle):
            plan_first_order(ssrms_light, part, q0, ["passive"], lambda t, q: [0.0], 1.0, **kwargs)
    with pytest.raises(InvalidArgumentError, match="duration_s"):
        plan_first_order(ssrms_light, part, q0, ["passive"], lambda t, q: [0.0], -1.0)
