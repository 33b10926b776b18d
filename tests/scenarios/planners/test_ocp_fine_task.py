"""fine_stage (``[ocp] fine_knots``): when the finer plan runs, and what it says, with the
solves stubbed (the real solve: tests/motion/test_ocp_fine.py; the run: the slow test in
tests/scenarios/planners/test_ocp_task.py)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from fsjf.motion.ocp_fine import FinePlan
from fsjf.scenarios.planners import ocp_fine_task
from fsjf.sim.knot_defects import COM_DRIFT_WARN_M, KnotDefects

ROBOT = SimpleNamespace(nv=13)


def _defects(drift_m: float) -> KnotDefects:
    angle = np.zeros((2, 1))
    return KnotDefects(
        angle, angle.copy(), (1,), np.linspace(0.0, 1.0, 3), com_drift_m=np.array([0.0, drift_m, 0.0])
    )


def _plan(knots: int, feasible: bool = True):
    status = SimpleNamespace(
        feasible=feasible, iterations=40, wall_s=12.0, gap_norm=0.0 if feasible else 3e-4,
        violations={"ee_box": 0.0 if feasible else 5e-5, "ee_path_norm_m": 0.0},
    )  # fmt: skip
    status.as_dict = lambda: {"feasible": feasible}
    return SimpleNamespace(task=SimpleNamespace(knots=knots), status=status)


def _hard(plan):
    return SimpleNamespace(runnable_plan=plan, stages=SimpleNamespace(plan=plan, hard="hard"))


@pytest.fixture
def stubbed(monkeypatch):
    """``set(coarse_drift, fine_drift, fine_plan)``: the defects of the two plans and what
    plan_fine returns; ``calls`` counts plan_fine's calls."""
    state = {"calls": 0}

    def defects(_robot, _partition, plan):
        return _defects(state["fine_drift"] if plan.task.knots == 200 else state["coarse_drift"])

    def fine(*args, **_kw):
        state["calls"] += 1
        state["start"] = args[4]
        return FinePlan(200, None, state["fine_plan"], 20.0, None if state["fine_plan"] else "budget ran out")

    monkeypatch.setattr(ocp_fine_task, "knot_defects", defects)
    monkeypatch.setattr(ocp_fine_task, "plan_fine", fine)

    def set_(coarse_drift, fine_drift, fine_plan):
        state.update(coarse_drift=coarse_drift, fine_drift=fine_drift, fine_plan=fine_plan)
        return state

    return set_


def _stage(plan):
    return ocp_fine_task.fine_stage(ROBOT, None, None, _hard(plan), 200, 60.0)


def test_a_plan_whose_knots_are_not_coarse_is_left_alone(stubbed):
    state = stubbed(0.1 * COM_DRIFT_WARN_M, 0.0, _plan(200))
    stage = _stage(_plan(50))
    assert not stage.chosen and stage.fine is None and state["calls"] == 0
    assert stage.plan is None and "not coarse" in stage.reason


def test_the_finer_plan_runs_where_it_is_not_coarse_and_says_what_it_breaks(stubbed):
    fine = _plan(200, feasible=False)
    stubbed(0.26, 0.0002, fine)
    stage = _stage(_plan(50))
    assert stage.chosen and stage.plan is fine
    assert (
        "26 cm off" in stage.reason and "ee_box by 5e-05" in stage.reason and "physics judges" in stage.reason
    )
    record = stage.as_dict()
    assert record["chosen"] and record["coarse_max_com_drift_m"] == pytest.approx(0.26)
    feasible = _plan(200)
    stubbed(0.26, 0.0002, feasible)
    assert "fsjf's rule" not in _stage(_plan(50)).reason


def test_a_coarse_finer_plan_or_none_does_not_run(stubbed):
    stubbed(0.26, 2 * COM_DRIFT_WARN_M, _plan(200))
    stage = _stage(_plan(50))
    assert not stage.chosen and stage.plan is None and "coarse too" in stage.reason
    stubbed(0.26, 0.0, None)
    stage = _stage(_plan(50))
    assert not stage.chosen and stage.reason.startswith("budget ran out")


def test_where_no_constrained_plan_runs_it_starts_from_csqps_last_iterate(stubbed):
    state = stubbed(0.26, 0.0002, _plan(200))
    iterate = _plan(50, feasible=False)
    hard = _hard(iterate)
    hard.runnable_plan = None
    stage = ocp_fine_task.fine_stage(ROBOT, None, None, hard, 200, None)
    assert stage.chosen and state["start"] is iterate
