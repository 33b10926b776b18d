"""The law of a PD scenario: under auto eq 82 with eq 78's joint-range term keeps every joint in
its range where the paper's law (exact, paper) winds joint 2 out of it; both follow the same
passive closed form; exact and paper run the paper's law as printed."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import raw_scenario, scenario_setup

from fsjf.motion.limit_avoidance import LIMIT_DAMPING, JointRangeNullSpace
from fsjf.scenarios.planners.pd_task import run_pd_task
from fsjf.scenarios.runner import run_scenario
from fsjf.scenarios.spec import scenario_from_dict

#: pd-regulate cut to 6 s: the paper's law has joint 2 past -180 deg from about 3.2 s on.
SHORT_S = 6.0


def _short_pd(**pd):
    data = raw_scenario("pd-regulate")
    data["duration_s"] = SHORT_S
    data["pd"].update(pd)
    return scenario_from_dict(data, "short pd-regulate")


@pytest.fixture(scope="module")
def short_runs():
    scenario = _short_pd()
    return {planner: run_scenario(scenario, planner) for planner in ("auto", "exact")}


def _angles_deg(run):
    return np.degrees(run.physics.q[:, [run.robot.q_index(j) for j in run.robot.joint_numbers]])


def _limits_entry(summary):
    return next(e for e in summary["task"] if e["name"] == "joint_position_limits")


def test_auto_keeps_every_joint_in_range_where_the_paper_law_leaves_it(short_runs):
    auto, exact = short_runs["auto"], short_runs["exact"]
    assert auto.summary["completed"] and exact.summary["completed"]
    assert np.abs(_angles_deg(auto)).max() <= 180.0 and _limits_entry(auto.summary)["met"]
    # the paper's law: joint 2 leaves [-180, 180] deg, and the verdict says so
    k2 = auto.robot.joint_numbers.index(2)
    assert _angles_deg(exact)[:, k2].min() < -180.0 and not _limits_entry(exact.summary)["met"]
    # the two joints that start 10 deg from a limit (2 at -170, 6 at 170 deg) come no closer
    near = [auto.robot.joint_numbers.index(j) for j in (2, 6)]
    start = np.abs(_angles_deg(auto)[0, near])
    assert (np.abs(_angles_deg(auto)[:, near]).max(axis=0) <= start + 1e-9).all()


def test_the_passive_joint_follows_the_same_closed_form_under_both(short_runs):
    auto, exact = short_runs["auto"], short_runs["exact"]
    j1 = auto.robot.q_index(1)
    np.testing.assert_allclose(auto.physics.q[:, j1], exact.physics.q[:, j1], atol=1e-8)
    for run in (auto, exact):
        assert run.summary["pd"]["closed_form_max_deviation"][0]["max"] < 1e-6  # [deg]
    # while the active joints differ: the term did act
    assert np.abs(_angles_deg(auto) - _angles_deg(exact)).max() > 5.0


def test_the_summary_says_which_law_ran(short_runs):
    auto, exact = short_runs["auto"].summary, short_runs["exact"].summary
    assert auto["planner_requested"] == "auto" and "joint-range null-space term" in auto["planner_reason"]
    assert "joint-range null-space term" in auto["method"] and "k_H" in auto["method"]
    assert auto["pd"]["null_space"]["damping_per_s"] == LIMIT_DAMPING
    assert exact["pd"]["null_space"] is None and exact["planner_reason"] is None
    assert "null-space" not in exact["method"]


class _Stop(Exception):
    pass


@pytest.mark.parametrize("damping", [0.0, 0.3])
@pytest.mark.parametrize(("form", "auto"), [("exact", False), ("paper", False), ("exact", True)])
def test_which_zeta_reaches_the_closed_loop(form, auto, damping):
    """exact and paper: no term, or the file's -c thetadot_A alone; auto: the joint-range term
    with the file's damping where it gives one."""
    calls = []

    def run_pd(*args, zeta=None):
        calls.append((args, zeta))
        raise _Stop

    scenario = _short_pd(null_space_damping=damping)
    robot, partition, q0 = scenario_setup(scenario)
    with pytest.raises(_Stop):
        run_pd_task(robot, partition, scenario, q0, np.radians([-30.0]), form, auto, run_pd)
    ((args, zeta),) = calls
    assert args[7] == form
    if auto:
        assert isinstance(zeta, JointRangeNullSpace) and args[9] == 0.0
        assert zeta.damping == (damping or LIMIT_DAMPING)
    else:
        assert zeta is None and args[9] == damping
