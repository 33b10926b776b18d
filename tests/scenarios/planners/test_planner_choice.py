"""``planner = "auto"``: exact where the first-order relation holds and its plan stays inside
every joint's range (plain, or else joint-limit weighted and meeting every target as
planned), else ocp; each choice with its reason.  The expected choice is recomputed here
from the physics (momentum conservation, the plans' joint excursions)."""

from __future__ import annotations

import dataclasses
import functools
import math
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import scenario_setup

from fsjf.coupling.first_order import first_order_coupling
from fsjf.motion.first_order_planner import plan_first_order
from fsjf.scenarios.planners.ocp_hard import DEFAULT_RATE_BOUND_RAD_S
from fsjf.scenarios.planners.planner_choice import choose_planner, plan_leaves_joint_range, unique_motion_note
from fsjf.scenarios.planners.task_reference import build_task
from fsjf.scenarios.spec import load_scenario


def _regulate(passive: tuple[int, ...]):
    s = load_scenario("regulate-passive")
    return dataclasses.replace(
        s,
        passive=passive,
        plan={
            **s.plan,
            "passive_target": (-30.0,) * len(passive),
            "passive_target_units": ("deg",) * len(passive),
        },
    )


def _exact_plan(robot, partition, scenario, q0, weighted=False):
    rows, velocity, _, _ = build_task(robot, partition, scenario, q0)
    return plan_first_order(
        robot, partition, q0, rows, velocity, scenario.duration_s, form="exact",
        steps=scenario.plan["steps"], damping=scenario.plan["damping"], limit_weighting=weighted,
    )  # fmt: skip


def _exact_plan_extremes_deg(robot, partition, scenario, q0, weighted=False):
    """(lowest, highest) planned angle per joint [deg] and the limits [deg], independently."""
    plan = _exact_plan(robot, partition, scenario, q0, weighted)
    cols = [robot.q_index(j) for j in robot.joint_numbers]
    q = np.degrees(plan.q[:, cols])
    limits = np.degrees(np.column_stack([robot.limits.lower_rad, robot.limits.upper_rad]))
    return q.min(axis=0), q.max(axis=0), limits


def _outside(robot, low, high, limits):
    return [
        j
        for j, lo, hi, (a, b) in zip(robot.joint_numbers, low, high, limits, strict=True)
        if lo < a or hi > b
    ]


#: The scenarios several tests ask the same questions of (their choice, their exact plans'
#: extremes): each computed once per process, by the cached helpers below.
SCENARIOS = {
    "regulate-1": lambda: _regulate((1,)),
    "regulate-7": lambda: _regulate((7,)),
    "regulate-fixed-attitude": lambda: load_scenario("regulate-fixed-attitude"),
    "track-ee": lambda: load_scenario("track-ee"),
}


@functools.cache
def _case(label):
    """``(scenario, robot, partition, q0)`` of ``SCENARIOS[label]``."""
    scenario = SCENARIOS[label]()
    return (scenario, *scenario_setup(scenario))


@functools.cache
def _choice(label):
    """``choose_planner``'s ``(picked, why)`` for ``SCENARIOS[label]``, default arguments."""
    scenario, robot, partition, q0 = _case(label)
    return choose_planner(robot, partition, scenario, q0)


@functools.cache
def _extremes(label, weighted=False):
    """``_exact_plan_extremes_deg`` of ``SCENARIOS[label]``."""
    scenario, robot, partition, q0 = _case(label)
    return _exact_plan_extremes_deg(robot, partition, scenario, q0, weighted)


#: choose_planner on a whole scenario takes 4-15 s; regulate-1 stays in make test, the rest
#: run in make test-slow (and .ci/run).
CHOICE_CASES = [
    label if label == "regulate-1" else pytest.param(label, marks=pytest.mark.slow) for label in SCENARIOS
]


@pytest.mark.slow  # choose_planner on a whole scenario: 4-15 s a case; make test-slow (and .ci/run) runs it
@pytest.mark.parametrize("label", CHOICE_CASES)
def test_auto_picks_exact_only_where_its_plan_conserves_and_stays_in_range(label):
    scenario, robot, partition, q0 = _case(label)
    assert first_order_coupling(robot, partition, q0, "exact").exists  # joints 1 and 7 conserve
    outside = _outside(robot, *_extremes(label))
    picked, why = _choice(label)
    if not outside:
        assert picked == "exact" and "stays inside every joint's range" in why
        return
    assert f"joint {outside[0]} to" in why and "outside its range" in why
    weighted_outside = _outside(robot, *_extremes(label, True))
    if "joint-limit weighted least-norm rates" in why and "meets every target" in why:
        assert picked == "exact" and not weighted_outside  # and the targets: the next test
        return
    # a task with orientation rows keeps exact (the constrained OCP finds no feasible plan
    # there and its soft fallback strays further from the path); otherwise the constrained OCP
    orientation = "ee_angular" in scenario.plan["rows"]
    assert picked == ("exact" if orientation else "ocp")
    assert ("task with ee orientation rows" in why) == orientation
    assert orientation or "constrained optimal-control planner" in why


@pytest.mark.slow  # choose_planner on four whole scenarios: ~35 s; make test-slow (and .ci/run) runs it
def test_the_choice_covers_every_outcome():
    """The cases above are not all one kind: joint 1 alone stays in range; joint 7's plain
    plan leaves it (joint 2 past -180 deg) but its weighted plan stays inside; track-ee
    leaves it either way and keeps exact for its orientation rows; regulate-fixed-attitude
    leaves it and goes to the OCP."""
    assert _choice("regulate-1")[0] == "exact"
    for label, picked in (("regulate-7", "exact"), ("track-ee", "exact"), ("regulate-fixed-attitude", "ocp")):
        low, high, _ = _extremes(label)
        assert high.max() > 180.0 or low.min() < -180.0  # the known excursion (README)
        choice, why = _choice(label)
        assert choice == picked and "outside its range" in why


@pytest.mark.slow  # the whole 40 s scenario under auto: ~20 s; make test-slow (and .ci/run) runs it
def test_the_weighted_plan_auto_runs_conserves_meets_its_target_and_stays_in_range():
    """Joint 7 passive: ``auto`` runs the joint-limit weighted exact plan.  Recomputed here: the
    plan conserves the base momentum (eq 13) and joint 7's generalized momentum, every joint
    stays inside [-180, 180] deg, and the physics replay meets the target."""
    from conftest import mass_matrix

    from fsjf.scenarios.runner import run_scenario

    scenario = _regulate((7,))
    robot, partition, q0 = scenario_setup(scenario)
    plan = _exact_plan(robot, partition, scenario, q0, weighted=True)
    assert plan.limit_weighting
    for q, v in zip(plan.q[::40], plan.v[::40], strict=True):
        m = mass_matrix(robot, q)
        np.testing.assert_allclose(m[:6] @ v, 0.0, atol=1e-9 * np.abs(m[:6]).max())
        assert abs(m[robot.v_index(7)] @ v) < 1e-9 * np.abs(m).max()
    cols = [robot.q_index(j) for j in robot.joint_numbers]
    assert np.abs(np.degrees(plan.q[:, cols])).max() <= 180.0
    assert math.degrees(plan.q[-1, robot.q_index(7)]) == pytest.approx(-30.0, abs=0.01)
    run = run_scenario(scenario, "auto")
    assert run.planner == "exact" and run.plan.limit_weighting
    np.testing.assert_allclose(run.plan.q, plan.q, atol=1e-12)  # the plan made above
    angle = math.degrees(run.physics.q[-1, robot.q_index(7)])
    assert abs(angle + 30.0) < 0.1 and run.summary["task_met"]
    assert np.abs(np.degrees(run.physics.q[:, cols])).max() <= 180.0
    assert "joint-limit weighted" in run.summary["method"]


def test_other_reasons_and_the_switch_that_skips_the_limit_check():
    s = load_scenario("regulate-passive")  # joints 1 and 4: joint 4 does not conserve
    robot, partition, q0 = scenario_setup(s)
    picked, why = choose_planner(robot, partition, s, q0)
    assert picked == "ocp" and "no exact first-order plan" in why
    s = load_scenario("pd-regulate")
    robot, partition, q0 = scenario_setup(s)
    picked, why = choose_planner(robot, partition, s, q0)
    assert picked == "exact" and "joint-range null-space term" in why  # eq 82 + eq 78 under auto
    s = load_scenario("regulate-fixed-attitude")
    robot, partition, q0 = scenario_setup(s)
    picked, why = choose_planner(robot, partition, s, q0, tau_max=0.5)
    assert picked == "ocp" and "torque bound" in why
    picked, why = choose_planner(robot, partition, s, q0, check_limits=False)
    assert picked == "exact" and "range" not in why


def test_plan_leaves_joint_range_names_the_joint_and_its_angle():
    s = _regulate((1,))
    robot, _, q0 = scenario_setup(s)
    q = np.tile(q0, (3, 1))
    assert plan_leaves_joint_range(robot, SimpleNamespace(q=q)) is None
    q[1, robot.q_index(3)] = math.radians(190.0)
    why = plan_leaves_joint_range(robot, SimpleNamespace(q=q))
    assert why.startswith("the exact first-order plan takes joint 3 to 190.0 deg") and "[-180, 180]" in why


def test_auto_plans_the_exact_plan_once(monkeypatch):
    """``auto`` makes the exact plan to check the joint ranges; the run replays that same plan
    instead of planning again (one call of the planner, and the replayed plan is it)."""
    import fsjf.scenarios.planners.task_reference as task_reference
    from fsjf.scenarios.runner import run_scenario

    made = []
    real = task_reference.plan_first_order

    def counting(*args, **kwargs):
        made.append(real(*args, **kwargs))
        return made[-1]

    monkeypatch.setattr(task_reference, "plan_first_order", counting)
    scenario = dataclasses.replace(
        _regulate((1,)), duration_s=4.0, plan={**_regulate((1,)).plan, "steps": 40}
    )
    run = run_scenario(scenario, "auto")
    assert run.planner == "exact" and len(made) == 1 and run.plan is made[0]


@pytest.mark.slow  # choose_planner on track-ee: ~15 s; make test-slow (and .ci/run) runs it
def test_a_square_task_the_damped_plan_misses_says_how_fast_its_only_exact_motion_is():
    """track-ee: 6 ee rows, 6 active joints, so eq 44 has one solution where its Jacobian is
    regular; the note quotes that motion's peak rate, recomputed here from its own plan."""
    s = load_scenario("track-ee")
    robot, partition, q0 = scenario_setup(s)
    rows, velocity, _, _ = build_task(robot, partition, s, q0)
    assert len(rows) and np.asarray(velocity(0.0, q0)).size == len(partition.active)
    note = unique_motion_note(robot, partition, s, q0, rows, velocity)
    undamped = plan_first_order(
        robot, partition, q0, rows, velocity, s.duration_s, form="exact", steps=s.plan["steps"], damping=0.0
    )
    peak = np.abs(undamped.active_rates).max()
    assert note is not None and f"{peak:.3g} rad/s" in note
    assert peak > 10 * DEFAULT_RATE_BOUND_RAD_S  # far beyond what the constrained OCP allows
    assert undamped.task_index[0] > 1.0  # regular at the start: the rows fix the active rates
    # not square (ee line + passive row: 4 rows, 6 active joints), or undamped: no note
    s2 = load_scenario("track-ee-and-regulate")
    robot2, partition2, q02 = scenario_setup(s2)
    rows2, velocity2, _, _ = build_task(robot2, partition2, s2, q02)
    assert unique_motion_note(robot2, partition2, s2, q02, rows2, velocity2) is None
    s3 = dataclasses.replace(s, plan={**s.plan, "damping": 0.0})
    assert unique_motion_note(robot, partition, s3, q0, rows, velocity) is None
    assert note in _choice("track-ee")[1]  # choose_planner(robot, partition, s, q0): the same call
