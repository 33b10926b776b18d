"""The smallest feasible ee path tube (issue 23, item 3): the ladder's logic on a stand-in
solver, and a run whose own tube is infeasible, judged under the physics."""

from __future__ import annotations

import json
import math
import time
from types import SimpleNamespace

import numpy as np
import pytest
from conftest import raw_scenario

from fsjf.motion.ocp_constraints import HardConstraints, plan_violations
from fsjf.scenarios.planners import tube_search
from fsjf.scenarios.planners.ocp_hard import NO_FEASIBLE_PLAN
from fsjf.scenarios.planners.tube_search import TUBE_FACTORS, search_tube
from fsjf.scenarios.runner import run_scenario
from fsjf.scenarios.spec import scenario_from_dict
from fsjf.sim.replay import ee_positions


def _stand_in(needed_m: float, calls: list):
    """A CSQP stand-in: feasible exactly when the tube is at least ``needed_m``."""

    def solve(robot, partition, q0, v0, task, hard, *, warm_start, options):
        calls.append(hard.ee_path_tolerance_m)
        ok = hard.ee_path_tolerance_m >= needed_m
        status = SimpleNamespace(
            feasible=ok,
            iterations=3,
            kkt=1e-4 if ok else 1.0,
            wall_s=0.01,
            message="m",
            stopped_by_budget=False,
        )
        return SimpleNamespace(status=status, task=task)

    return solve


@pytest.mark.parametrize("needed", [0.015, 0.03, 0.07, 0.2])
def test_the_ladder_stops_at_the_first_feasible_tube(monkeypatch, needed):
    calls = []
    monkeypatch.setattr(tube_search, "plan_ocp_constrained", _stand_in(needed, calls))
    robot = SimpleNamespace(nv=3)
    hard = HardConstraints(ee_path_tolerance_m=0.01)
    found = search_tube(robot, None, np.zeros(3), None, hard, None)
    tubes = [f * 0.01 for f in TUBE_FACTORS]
    feasible = [t for t in tubes if t >= needed]
    expected = feasible[0] if feasible else None
    assert found.smallest_feasible_tube_m == (None if expected is None else pytest.approx(expected))
    assert calls == pytest.approx(tubes[: len(calls)])  # smallest first, nothing after the answer
    assert len(calls) == (tubes.index(expected) + 1 if expected else len(tubes))
    assert [a["feasible"] for a in found.attempts] == [t >= needed for t in calls]
    assert (found.plan is None) == (expected is None) and found.hard is not None or expected is None
    json.dumps(found.as_dict(), allow_nan=False)
    line = found.summary_line()
    assert ("smallest feasible" in line) == (expected is not None) and "tried" in line


def test_a_spent_budget_stops_the_ladder_and_says_so(monkeypatch):
    calls = []
    monkeypatch.setattr(tube_search, "plan_ocp_constrained", _stand_in(0.0, calls))
    found = search_tube(
        SimpleNamespace(nv=3), None, np.zeros(3), None, HardConstraints(ee_path_tolerance_m=0.01), None,
        deadline=time.perf_counter() - 1.0,
    )  # fmt: skip
    assert calls == [] and found.smallest_feasible_tube_m is None
    assert "wall-time budget" in found.stopped and "wall-time budget" in found.summary_line()


@pytest.mark.slow  # CSQP on every tube rung, then the 40 s run: ~20 s; make test-slow (and .ci/run) runs it
def test_a_tube_too_tight_for_the_knots_runs_the_smallest_feasible_one_and_misses_by_less():
    """The 1 cm line of track-ee-and-regulate on 20 knots with a 0.2 mm tube: CSQP finds no
    plan inside it; a wider rung is feasible, its plan runs inside the joint range, and the
    physics misses the 0.2 mm tube by less than the tube found."""
    data = raw_scenario("track-ee-and-regulate")
    data["ocp"] = {"knots": 20, "velocity_bound_rad_s": 0.5, "position_bound_deg": 720.0}
    tolerance = 2e-4
    data["targets"]["ee_path_deviation_m"] = tolerance
    run = run_scenario(scenario_from_dict(data), "ocp")
    s, o = run.summary, run.summary["ocp"]
    assert not o["constrained_feasible"] and o["executed_plan"] == "csqp-widened-tube"
    tube = o["smallest_feasible_tube_m"]
    attempts = o["tube_search"]
    assert tube in [f * tolerance for f in TUBE_FACTORS] and attempts[-1]["feasible"]
    assert not any(a["feasible"] for a in attempts[:-1]) and attempts[-1]["tube_m"] == tube
    # the plan that ran meets the widened tube by a second route (forward kinematics on its knots)
    plan, hard = run.plan, HardConstraints(ee_path_tolerance_m=tube, rest=False)
    violations = plan_violations(run.robot, plan.xs, plan.us, plan.task, hard, plan.tau_lb, plan.tau_ub)
    assert violations["ee_box"] <= 1e-5
    # the physics: outside the task's own tube; near the one found, which holds at the knots:
    # 2 s apart here, the ee drifts between them (measured 1.47 mm for a 1 mm tube; 5 % of
    # the tube on the shipped 100 knots), so the bound is loose; every joint in range
    ee = ee_positions(run.robot, run.physics.q)
    deviation = np.linalg.norm(ee - run.ee_desired_m, axis=1).max()
    assert tolerance < deviation < 2.0 * tube
    cols = [run.robot.q_index(j) for j in run.robot.joint_numbers]
    assert np.abs(run.physics.q[:, cols]).max() <= math.pi
    assert not s["task_met"] and s["completed"]
    assert [e["met"] for e in s["task"] if e["name"] == "ee_path_deviation"] == [False]
    warned = [w for w in s["warnings"] if w.startswith(NO_FEASIBLE_PLAN)]
    assert len(warned) == 1 and f"{tube:.3g} m" in warned[0] and "smallest feasible" in warned[0]
