"""The simulators' wall-time budget, progress hook and state guard (fsjf.sim.budget)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import PAPER_Q_DEG, sinusoid_torque

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.robot.state import make_configuration
from fsjf.sim.budget import BUDGET_STATUS, GUARD_STATUS, IntegrationWatch, check_budget
from fsjf.sim.simulate import simulate_motion, simulate_torque

SPAN = (0.0, 40.0)  # ~0.5 s of wall time on this machine: far beyond the tiny budgets below
T_EVAL = np.linspace(*SPAN, 401)


@pytest.fixture(scope="module")
def setup(ssrms_light):
    part = Partition.for_robot(ssrms_light, [1])
    return ssrms_light, part, make_configuration(ssrms_light, np.radians(PAPER_Q_DEG))


def _torque(setup, **options):
    robot, part, q0 = setup
    options = {"t_eval": T_EVAL, "rtol": 1e-12, "atol": 1e-12, **options}
    return simulate_torque(robot, part, q0, np.zeros(robot.nv), SPAN, sinusoid_torque, **options)


@pytest.fixture(scope="module")
def unbounded(setup):
    return _torque(setup)


def test_no_budget_and_a_generous_one_give_bit_identical_results(setup, unbounded):
    seen = []
    watched = _torque(setup, max_wall_s=1e9, progress=seen.append)
    assert unbounded.status == 0 and watched.status == 0 and watched.message == unbounded.message
    for key in ("t", "q", "v", "tau"):
        assert np.array_equal(getattr(watched, key), getattr(unbounded, key)), key
    # progress: simulated times from t0, non-decreasing, up to the end of the span
    assert seen[0] == SPAN[0] and seen[-1] == pytest.approx(SPAN[1]) and np.all(np.diff(seen) >= 0.0)
    assert len(seen) > 10


def test_a_tiny_budget_stops_the_run_cleanly(setup, unbounded):
    partial = _torque(setup, max_wall_s=0.05)
    assert partial.status == BUDGET_STATUS and not partial.success
    assert "wall-time budget of 0.05 s ran out at t =" in partial.message
    n = len(partial.t)
    assert 1 <= n < len(T_EVAL) and partial.t[-1] < SPAN[1]
    # the samples it kept are the unbounded run's, to the bit: the budget only cuts the run short
    assert np.array_equal(partial.t, T_EVAL[:n])
    assert np.array_equal(partial.q, unbounded.q[:n]) and np.array_equal(partial.v, unbounded.v[:n])
    assert partial.metadata["max_wall_s"] == 0.05 and unbounded.metadata["max_wall_s"] is None
    # the dense output covers what ran
    q_end, _ = partial.state_at(partial.t[-1])
    assert np.allclose(q_end, partial.q[-1], atol=1e-12)


def test_the_motion_driven_simulator_has_the_budget_too(setup):
    robot, part, q0 = setup
    act_q = part.active_indices + 1
    theta0 = q0[act_q].copy()
    amp = np.radians([10.0, -20.0, 15.0, 10.0, -10.0, 30.0])

    def theta(t):
        return theta0 + amp * (1.0 - math.cos(t)), amp * math.sin(t), amp * math.cos(t)

    options = {"t_eval": T_EVAL, "rtol": 1e-12, "atol": 1e-12}
    full = simulate_motion(robot, part, q0, np.zeros(robot.nv), SPAN, theta, **options)
    cut = simulate_motion(robot, part, q0, np.zeros(robot.nv), SPAN, theta, **options, max_wall_s=0.05)
    assert full.status == 0 and cut.status == BUDGET_STATUS and len(cut.t) < len(full.t)
    assert np.array_equal(cut.q, full.q[: len(cut.t)])


@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, "soon"])
def test_bad_budgets_are_refused(bad):
    with pytest.raises(InvalidArgumentError, match="max_wall_s"):
        check_budget(bad)
    with pytest.raises(InvalidArgumentError, match="progress"):
        IntegrationWatch(None, progress=3)


def test_no_budget_watches_nothing():
    assert check_budget(None) is None and check_budget(math.inf) is None and check_budget(2) == 2.0
    assert IntegrationWatch().events() is None
    watch = IntegrationWatch(1e-9)
    event = watch.events()
    assert event.terminal and event(0.5, None) == 0.0 and watch.expired and watch.stopped_at == 0.5
    assert event(0.25, None) == 0.25  # latched: the root is where the budget ran out


def test_a_state_guard_stops_the_run_at_the_same_step_and_a_silent_one_changes_nothing(setup, unbounded):
    """The guard sees the state after every step; its reason ends the run with GUARD_STATUS.
    Here it trips once joint 3 has turned 5 deg from its start, which the unbounded run
    crosses between two known samples: the guarded run keeps the unbounded samples up to
    the end of that step."""
    robot, _, q0 = setup
    i3 = robot.q_index(3)
    start = q0[i3]
    crossed = np.flatnonzero(np.abs(unbounded.q[:, i3] - start) > math.radians(5.0))
    assert crossed.size  # the run does cross it
    seen = []

    def guard(t, q, v):
        seen.append((t, q.shape, v.shape))
        return "joint 3 past 5 deg" if abs(q[i3] - start) > math.radians(5.0) else None

    guarded = _torque(setup, stop=guard)
    assert guarded.status == GUARD_STATUS and not guarded.success
    assert "stopped at t =" in guarded.message and "joint 3 past 5 deg" in guarded.message
    n = len(guarded.t)
    # it ran to the step in which joint 3 crossed (a step may span several samples), no further
    assert crossed[0] <= n < len(T_EVAL) and np.array_equal(guarded.q, unbounded.q[:n])
    stopped = float(guarded.message.split("stopped at t = ")[1].split(" s")[0])
    assert guarded.t[-1] <= stopped < T_EVAL[n]
    assert seen[0][1] == (robot.nq,) and seen[0][2] == (robot.nv,)
    again = _torque(setup, stop=guard)  # deterministic: the same step on every run
    assert np.array_equal(again.t, guarded.t) and again.message == guarded.message
    silent = _torque(setup, stop=lambda t, q, v: None)
    for key in ("t", "q", "v", "tau"):
        assert np.array_equal(getattr(silent, key), getattr(unbounded, key)), key
    with pytest.raises(InvalidArgumentError, match="guard"):
        IntegrationWatch(None, guard=3, nq=robot.nq)


def test_a_stopped_run_is_explained_in_words():
    from types import SimpleNamespace

    from fsjf.sim.budget import BUDGET_STATUS, GUARD_STATUS, stop_reason_in_words

    def stopped(status, message):
        return SimpleNamespace(status=status, message=message, t=np.array([0.0, 22.4]))

    assert "budget of 5 s ran out" in stop_reason_in_words(stopped(BUDGET_STATUS, "budget"), 5.0)
    assert (
        stop_reason_in_words(stopped(GUARD_STATUS, "joint 2 rate 30 rad/s"), None) == "joint 2 rate 30 rad/s"
    )
    scipy_says = "Required step size is less than spacing between numbers."
    said = stop_reason_in_words(stopped(-1, scipy_says), None)
    assert said.startswith("the integrator failed at t = 22.4 s") and scipy_says in said and "stiff" in said
