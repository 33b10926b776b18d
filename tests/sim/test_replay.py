"""Physics replay: an exact plan is what the free-swinging joint does; the paper's is not."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_Q_DEG

from fsjf.coupling.partition import Partition
from fsjf.coupling.terms import mass_matrix, momentum_world
from fsjf.motion.first_order_planner import plan_first_order
from fsjf.robot.state import make_configuration
from fsjf.sim.replay import _active_motion_spline, attitude_change_deg, replay_plan


@pytest.fixture(scope="module")
def plans(ssrms_light):
    robot = ssrms_light
    part = Partition.for_robot(robot, [1])
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    iq = robot.q_index(1)
    target, total = np.radians(-20.0), 8.0

    def task(t, q):  # quintic from -50 deg to -20 deg, with feedback
        s = min(t / total, 1.0)
        theta = q0[iq] + (target - q0[iq]) * (10 * s**3 - 15 * s**4 + 6 * s**5)
        rate = (target - q0[iq]) * (30 * s**2 - 60 * s**3 + 30 * s**4) / total
        return np.array([rate + 1.0 * (theta - q[iq])])

    out = {}
    for form in ("exact", "paper"):
        plan = plan_first_order(robot, part, q0, ["passive"], task, total, form=form, steps=160)
        out[form] = (plan, replay_plan(robot, part, plan))
    return robot, part, out


def test_exact_plan_replays_to_itself(plans):
    robot, part, out = plans
    plan, rep = out["exact"]
    assert np.degrees(rep.passive_error).max() < 1e-3
    assert rep.ee_error_m < 1e-3  # issue 5's 1 mm
    assert rep.base_attitude_change_deg == pytest.approx(rep.plan_base_attitude_change_deg, abs=1e-3)
    # the replay's passive torque is zero and its momentum stays zero
    np.testing.assert_allclose(rep.result.tau[:, part.passive_indices], 0.0, atol=1e-8)
    momentum = np.array(
        [momentum_world(robot, q, v) for q, v in zip(rep.result.q, rep.result.v, strict=True)]
    )
    # relative to the momentum the active joints alone carry (the terms that must cancel)
    scale = max(
        np.abs(mass_matrix(robot, q)[:6, part.active_indices] @ v[part.active_indices]).max()
        for q, v in zip(rep.result.q, rep.result.v, strict=True)
    )
    assert np.abs(momentum).max() < 1e-7 * scale


def test_paper_plan_is_not_what_the_physics_does(plans):
    _, _, out = plans
    plan, rep = out["paper"]
    assert np.degrees(rep.passive_error).max() > 1.0
    # rnea of the planned motion: the exact plan needs ~0 at the free joint (what remains is
    # the spline differentiation of 0.05 s samples), the paper's plan needs a real torque
    assert out["exact"][1].passive_torque_required_max_Nm < 0.05 * rep.passive_torque_required_max_Nm


def test_motion_spline_is_consistent(rng):
    t = np.linspace(0.0, 2.0, 21)
    rates = np.column_stack([np.sin(t), np.cos(2 * t)])
    motion = _active_motion_spline(t, rates)
    np.testing.assert_allclose(motion(t)[:, 2:4], rates, atol=1e-12)
    ts = np.linspace(0.0, 2.0, 401)
    vals = motion(ts)
    # angle' = rate and rate' = acceleration, by finite differences
    np.testing.assert_allclose(np.gradient(vals[:, 0], ts)[5:-5], vals[5:-5, 2], atol=1e-4)
    np.testing.assert_allclose(np.gradient(vals[:, 3], ts)[5:-5], vals[5:-5, 5], atol=1e-3)
    assert abs(vals[0, 0]) < 1e-15


def test_attitude_change():
    q0 = np.r_[0, 0, 0, 0, 0, 0, 1.0]
    quat = pin.Quaternion(pin.AngleAxis(0.3, np.array([0.0, 0.6, 0.8])))
    q1 = np.r_[1, 2, 3, quat.coeffs()]
    assert attitude_change_deg(q0, q1) == pytest.approx(np.degrees(0.3), rel=1e-12)
