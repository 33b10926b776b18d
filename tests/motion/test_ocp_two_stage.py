"""The two-stage recipe's bookkeeping (fsjf.motion.ocp_two_stage), with the solvers
replaced by stand-ins: one wall budget shared by the soft solve, the homotopy, CSQP and the
merit rescue, and which CSQP plan is kept.  The solves themselves are tested in
test_ocp_constrained.py and test_ocp_homotopy.py."""

from __future__ import annotations

import time

import pytest

from fsjf.motion.ocp import OcpTask
from fsjf.motion.ocp_constraints import HardConstraints


def _fake_csqp(given: dict, *, feasible, wall_s=10.0, gaps=(0.5, 1e-3)):
    """A stand-in for plan_ocp_constrained: records each call's options in ``given["calls"]``
    (the first also as ``given["options"]``) and returns a plan whose status is ``feasible``
    (one value, or one per call), took ``wall_s`` and has the gap norm ``gaps[call]``."""
    from types import SimpleNamespace

    def fake(*args, options, warm_start, **kwargs):
        calls = given.setdefault("calls", [])
        given.setdefault("options", options)
        calls.append({"options": options, "warm_start": warm_start})
        n = len(calls) - 1
        ok = feasible[n] if isinstance(feasible, tuple) else feasible
        status = SimpleNamespace(feasible=ok, wall_s=wall_s, gap_norm=gaps[n], as_dict=lambda: {"call": n})
        return SimpleNamespace(status=status, n=n)

    return fake


@pytest.mark.parametrize(("budget_s", "soft_s", "csqp_gets_s"), [(30.0, 12.0, 18.0), (10.0, 25.0, 1.0)])
def test_both_stages_share_one_wall_budget(monkeypatch, budget_s, soft_s, csqp_gets_s):
    """The CSQP stage gets what the soft stage left of ``max_wall_s`` (at least
    MIN_STAGE_WALL_S), so a run's budget bounds the two-stage solve, not each stage."""
    from types import SimpleNamespace

    from fsjf.motion import ocp_two_stage
    from fsjf.motion.ocp_constrained import CsqpOptions
    from fsjf.motion.ocp_two_stage import plan_two_stage

    given = {}

    def soft(robot, partition, q0, v0, task):
        given["soft_max_wall_s"] = task.max_wall_s
        return SimpleNamespace(status=SimpleNamespace(wall_s=soft_s, converged=True))

    monkeypatch.setattr(ocp_two_stage, "plan_ocp", soft)
    monkeypatch.setattr(ocp_two_stage, "plan_ocp_constrained", _fake_csqp(given, feasible=True))
    task = OcpTask(duration_s=4.0, knots=4, passive_targets_rad={1: 0.0}, max_wall_s=20.0)
    plan_two_stage(None, None, None, None, task, HardConstraints(), options=CsqpOptions(max_wall_s=budget_s))
    assert given["options"].max_wall_s == pytest.approx(max(csqp_gets_s, ocp_two_stage.MIN_STAGE_WALL_S))
    assert given["soft_max_wall_s"] == min(budget_s, 20.0)  # the soft solve gets at most the budget


def test_the_homotopy_shares_the_wall_budget_with_both_stages(monkeypatch):
    """Where the soft solve from rest did not converge, the homotopy gets what it left (as a
    deadline) and CSQP what both left: 30 s - 12 s - 10 s = 8 s."""
    from types import SimpleNamespace

    from fsjf.motion import ocp_two_stage
    from fsjf.motion.ocp_constrained import CsqpOptions
    from fsjf.motion.ocp_two_stage import plan_two_stage

    given = {}
    monkeypatch.setattr(
        ocp_two_stage,
        "plan_ocp",
        lambda *a, **k: SimpleNamespace(status=SimpleNamespace(wall_s=12.0, converged=False)),
    )

    def homotopy(*args, deadline, **kwargs):
        given["deadline_left_s"] = deadline - time.perf_counter()
        return SimpleNamespace(wall_s=10.0, converged=False, plan=None)

    monkeypatch.setattr(ocp_two_stage, "passive_homotopy", homotopy)
    monkeypatch.setattr(ocp_two_stage, "plan_ocp_constrained", _fake_csqp(given, feasible=True))
    task = OcpTask(duration_s=4.0, knots=4, passive_targets_rad={1: 0.0})
    plan_two_stage(
        None,
        None,
        None,
        None,
        task,
        HardConstraints(),
        options=CsqpOptions(max_wall_s=30.0),
        hard_start="homotopy",
    )
    assert 17.0 < given["deadline_left_s"] <= 18.0
    assert given["options"].max_wall_s == pytest.approx(8.0)


def _stub_soft(monkeypatch, wall_s=12.0):
    from types import SimpleNamespace

    from fsjf.motion import ocp_two_stage

    plan = SimpleNamespace(status=SimpleNamespace(wall_s=wall_s, converged=True))
    monkeypatch.setattr(ocp_two_stage, "plan_ocp", lambda *a, **k: plan)
    return plan


@pytest.mark.parametrize(
    ("gaps", "merit_feasible", "kept"),
    [
        ((0.5, 1e-3), False, 1),
        ((0.5, 0.9), False, 0),
        ((0.5, float("nan")), False, 0),
        ((float("nan"), 0.9), False, 1),
        ((0.5, 0.9), True, 1),
    ],
)
def test_the_merit_rescue_runs_after_an_infeasible_filter_solve_in_what_is_left(
    monkeypatch, gaps, merit_feasible, kept
):
    """Filter CSQP infeasible: CSQP again from the same soft plan with the merit line search,
    in what the soft solve (12 s) and the filter (10 s) left of 30 s.  Its plan is kept where
    it is feasible or its gaps are smaller (a NaN gap never is; the filter's after an abort
    is), else the filter's."""
    from fsjf.motion import ocp_two_stage
    from fsjf.motion.ocp_constrained import MERIT_PENALTY, CsqpOptions
    from fsjf.motion.ocp_two_stage import RESCUE_ITERATIONS, plan_two_stage

    soft = _stub_soft(monkeypatch)
    given = {}
    monkeypatch.setattr(
        ocp_two_stage,
        "plan_ocp_constrained",
        _fake_csqp(given, feasible=(False, merit_feasible), gaps=gaps),
    )
    task = OcpTask(duration_s=4.0, knots=4, passive_targets_rad={1: 0.0})
    stages = plan_two_stage(
        None, None, None, None, task, HardConstraints(), options=CsqpOptions(max_wall_s=30.0)
    )
    first, rescue = given["calls"]
    assert first["options"].filter_line_search and first["options"].max_wall_s == pytest.approx(18.0)
    merit = rescue["options"]
    assert not merit.filter_line_search and merit.merit_penalty == MERIT_PENALTY
    assert merit.max_iterations == RESCUE_ITERATIONS and merit.max_wall_s == pytest.approx(8.0)
    assert rescue["warm_start"] is soft  # from the soft plan, not from the filter's iterate
    assert stages.plan.n == kept and stages.filter_plan.n == 0
    record = stages.rescue()
    assert record["ran"] and record["chosen"] == ("merit" if kept else "filter")
    assert stages.rescue_plan.n == 1 and record["filter"] == {"call": 0} and record["merit"] == {"call": 1}
    assert stages.wall_s == pytest.approx(12.0 + 10.0 + 10.0)  # both CSQP solves, whichever is kept


@pytest.mark.parametrize(
    ("budget_s", "rescue", "calls"), [(30.0, False, 1), (22.5, True, 1), (None, True, 2)]
)
def test_no_rescue_when_it_is_off_or_the_budget_is_spent(monkeypatch, budget_s, rescue, calls):
    """``rescue=False``: the filter's plan stands; 22.5 s - 12 s - 10 s leaves less than
    MIN_STAGE_WALL_S, so no rescue; no budget: it runs."""
    from fsjf.motion import ocp_two_stage
    from fsjf.motion.ocp_constrained import CsqpOptions
    from fsjf.motion.ocp_two_stage import plan_two_stage

    _stub_soft(monkeypatch)
    given = {}
    monkeypatch.setattr(ocp_two_stage, "plan_ocp_constrained", _fake_csqp(given, feasible=False))
    task = OcpTask(duration_s=4.0, knots=4, passive_targets_rad={1: 0.0})
    options = CsqpOptions(max_wall_s=budget_s)
    stages = plan_two_stage(None, None, None, None, task, HardConstraints(), options=options, rescue=rescue)
    assert len(given["calls"]) == calls
    assert stages.rescue()["ran"] == (calls == 2)
    if calls == 2:
        assert given["calls"][1]["options"].max_wall_s is None


@pytest.mark.slow
def test_the_rescue_meets_every_constraint_where_the_filter_does_not():
    """track-ee-and-regulate with joint 2 passive (-170 -> 0 deg), 50 knots, solved for real:
    the filter's CSQP plan is infeasible, the rescue's meets every constraint, checked here
    by forward kinematics and by stepping each knot's RK4 model (its gaps), and runs with
    an FDDP pass's gains (it stops short of its KKT test)."""
    import dataclasses
    import math

    import numpy as np

    from fsjf.coupling.partition import Partition
    from fsjf.motion.ocp_costs import build_problem
    from fsjf.motion.ocp_gains import riccati_gains
    from fsjf.motion.ocp_two_stage import WARM_VELOCITY_WEIGHT, plan_two_stage
    from fsjf.scenarios.joint_inputs import initial_configuration, with_overrides
    from fsjf.scenarios.planners.ocp_hard import scenario_hard_constraints
    from fsjf.scenarios.planners.ocp_task import ocp_task_from_scenario
    from fsjf.scenarios.runner import scenario_robot
    from fsjf.scenarios.spec import load_scenario
    from fsjf.sim.replay import ee_positions

    base = load_scenario("track-ee-and-regulate")
    robot = scenario_robot(base)
    scenario = with_overrides(base, robot, passive=(2,), targets_deg=[0.0])
    partition = Partition.for_robot(robot, (2,))
    q0 = initial_configuration(robot, scenario)
    task = ocp_task_from_scenario(robot, scenario, q0, {"knots": 50})
    hard = scenario_hard_constraints(robot, scenario, task)
    task = dataclasses.replace(task, velocity_bound_rad_s=hard.velocity_bound_rad_s)
    stages = plan_two_stage(robot, partition, q0, np.zeros(robot.nv), task, hard)
    assert stages.filter_plan is not None and not stages.filter_plan.status.feasible
    plan = stages.plan
    assert plan is stages.rescue_plan and plan.status.feasible, plan.status.message
    # every joint 0.1 deg inside [-180, 180] deg, rates within the bound, at every knot
    joints = np.degrees(plan.q[:, [robot.q_index(j) for j in robot.joint_numbers]])
    assert np.abs(joints).max() <= 180.0 - 0.1 + 1e-3
    rates = plan.v[:, [robot.v_index(j) for j in robot.joint_numbers]]
    assert np.abs(rates).max() <= hard.velocity_bound_rad_s + 1e-5
    # the ee inside its box about the reference at every knot, and joint 2 at its target
    ee = ee_positions(robot, plan.q)
    path_box, final_box = (
        hard.ee_box_fraction * tol for tol in (hard.ee_path_tolerance_m, hard.ee_final_tolerance_m)
    )
    assert np.abs(ee[:-1] - task.ee_references()).max() <= path_box + 1e-5
    assert np.abs(ee[-1] - task.ee_target_m).max() <= final_box + 1e-5
    assert abs(math.degrees(plan.q[-1, robot.q_index(2)])) <= 0.05 + 1e-3
    # the gaps: each knot's RK4 model, stepped from the plan's state, lands on the next one
    weights = dataclasses.replace(task.weights, velocity=max(task.weights.velocity, WARM_VELOCITY_WEIGHT))
    problem, state = build_problem(robot, partition, plan.xs[0], plan.task, plan.tau_lb, plan.tau_ub)
    worst = 0.0
    for k, (model, data) in enumerate(zip(problem.runningModels, problem.runningDatas, strict=True)):
        model.calc(data, plan.xs[k], plan.us[k])
        worst = max(worst, float(np.abs(state.diff(plan.xs[k + 1], data.xnext)).max()))
    assert worst <= 1e-6
    assert plan.task.weights == weights  # the rescue ran on the warm task's costs
    assert plan.status.gains == "fddp"
    np.testing.assert_allclose(plan.K, riccati_gains(robot, partition, plan), rtol=0, atol=1e-9)
    # and yet its RK4 knots do not conserve momentum: the plan's CoM leaves the point where
    # the physics keeps it (fsjf.sim.knot_defects), which is why this plan misses under the physics
    from fsjf.sim.knot_defects import COM_DRIFT_WARN_M, knot_defects

    defects = knot_defects(robot, partition, plan)
    assert defects.max_com_drift_m > 10 * COM_DRIFT_WARN_M and defects.coarse
    assert defects.max_angle_deg < 0.1  # the joints' defects alone would not call it coarse
