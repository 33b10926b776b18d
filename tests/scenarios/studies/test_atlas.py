"""The failure atlas: failure sets, cells, their verdicts, isolation and reproducibility."""

from __future__ import annotations

import dataclasses
import math
import os
import signal
import time

import numpy as np
import pinocchio as pin
import pytest

from fsjf.errors import InvalidArgumentError
from fsjf.motion.child_call import call_in_child
from fsjf.robot.model import load_robot
from fsjf.scenarios.runner import initial_configuration, scenario_robot
from fsjf.scenarios.spec import load_scenario
from fsjf.scenarios.studies import atlas as atlas_module
from fsjf.scenarios.studies.atlas import (
    AtlasCell,
    build_cells,
    cell_scenario,
    classify,
    planner_gap,
    run_atlas,
    run_cell,
    task_rows,
    worst_target,
)
from fsjf.scenarios.targets import target_entry
from fsjf.sim.budget import BUDGET_STATUS, GUARD_STATUS

SSRMS = load_robot()  # the arm the cells run on


def short(name: str, duration_s: float = 4.0, steps: int = 100):
    """A shipped scenario cut to ``duration_s`` and to ``steps`` first-order plan steps (fast
    cells: the plan's RK4 steps, 400 in regulate-passive.toml whatever the duration, are most of a
    cell's cost; what these tests check is how a cell is judged and run, not the plan's resolution)."""
    scenario = load_scenario(name)
    return dataclasses.replace(scenario, duration_s=duration_s, plan={**scenario.plan, "steps": steps})


def test_cell_scenario_carries_the_failure_set_and_its_target():
    base = load_scenario("regulate-passive")  # joints 1 and 4 -> -30 deg
    cell = cell_scenario(base, (5,), SSRMS)
    assert cell.passive == (5,) and cell.plan["passive_target"] == (-30.0,)
    assert cell.plan["passive_target_units"] == ("deg",)
    assert base.passive == (1, 4)  # the loaded scenario is left alone
    assert cell_scenario(base, (2, 3, 6), SSRMS).plan["passive_target"] == (-30.0,) * 3
    mixed = dataclasses.replace(base, plan={**base.plan, "passive_target": (-30.0, 10.0)})
    assert cell_scenario(mixed, (1, 4), SSRMS).plan["passive_target"] == (-30.0, 10.0)
    with pytest.raises(InvalidArgumentError, match="belong to joints"):
        cell_scenario(mixed, (2,), SSRMS)


def test_task_rows_count_eq_42():
    rows = {
        name: task_rows(cell_scenario(load_scenario(name), (2, 5), SSRMS))
        for name in ("track-ee", "regulate-passive", "track-ee-and-regulate", "regulate-fixed-attitude")
    }
    assert rows == {
        "track-ee": 6,
        "regulate-passive": 2,
        "track-ee-and-regulate": 5,
        "regulate-fixed-attitude": 5,
    }


def test_build_cells_shares_the_budget_with_the_ocp_solve():
    cells = build_cells([load_scenario("track-ee")], ((1,), (3,)), "ocp", SSRMS, max_wall_s=7.0)
    assert [c.failure_set for c in cells] == [(1,), (3,)]
    assert all(c.scenario.ocp["max_wall_s"] == 7.0 and c.max_wall_s == 7.0 for c in cells)
    with pytest.raises(InvalidArgumentError, match="--planner"):
        build_cells([load_scenario("track-ee")], ((1,),), "lqr", SSRMS)
    with pytest.raises(InvalidArgumentError, match="PD scenario"):
        build_cells([load_scenario("pd-regulate")], ((1,),), "ocp", SSRMS)


def test_fewer_active_joints_than_rows_is_infeasible_without_running():
    """track-ee has 6 task rows: with two joints free-swinging, 5 active joints cannot span them
    (the 6 x 5 task Jacobian of eq 42 has rank <= 5 at the initial state)."""
    from fsjf.coupling.first_order import first_order_coupling
    from fsjf.coupling.partition import Partition

    [cell] = build_cells([load_scenario("track-ee")], ((1, 7),), "auto", SSRMS)
    record = run_cell(cell)
    assert record["status"] == "infeasible" and record["reason_kinds"] == ["rows"]
    assert "5 active joints < 6 task rows" in record["reason"]
    assert record["task_met"] is False and record["planner"] is None and record["wall_s"] < 5.0
    robot = scenario_robot(cell.scenario)
    coupling = first_order_coupling(
        robot, Partition.for_robot(robot, (1, 7)), initial_configuration(robot, cell.scenario), "exact"
    )
    jac = coupling.task_jacobian(cell.scenario.plan["rows"])
    assert jac.shape == (6, 5) and np.linalg.matrix_rank(jac) <= 5


def test_unreachable_ee_target_is_infeasible(rng):
    """track-ee-and-regulate with joint 4 at 0 deg: the fixed system CoM is 1.6 m from the
    target, but |ee - CoM| over random configurations with joint 4 at 0 never comes that close."""
    [cell] = build_cells([load_scenario("track-ee-and-regulate")], ((4,),), "auto", SSRMS)
    record = run_cell(cell)
    assert record["status"] == "infeasible" and record["reason_kinds"] == ["reach"], record
    robot = scenario_robot(cell.scenario)
    q0 = initial_configuration(robot, cell.scenario)
    com = pin.centerOfMass(robot.model, robot.data, q0).copy()
    distance = np.linalg.norm(np.asarray(cell.scenario.plan["ee_target_m"]) - com)
    closest = math.inf
    for _ in range(300):
        angles = rng.uniform(-np.pi, np.pi, 7)
        angles[3] = 0.0
        q = q0.copy()
        q[[robot.q_index(j) for j in range(1, 8)]] = angles
        pin.framesForwardKinematics(robot.model, robot.data, q)
        ee = robot.data.oMf[robot.ee_frame_id].translation
        closest = min(closest, np.linalg.norm(ee - pin.centerOfMass(robot.model, robot.data, q)))
    assert closest > distance + 1.0


def test_met_cell_reports_the_physics_verdict():
    [cell] = build_cells([short("regulate-passive")], ((1,),), "auto", SSRMS)
    record = run_cell(cell)
    assert record["status"] == "met" and record["task_met"] is True and record["reason"] is None
    assert record["planner"] == "exact" and "conserves" in record["planner_reason"]
    # the worst of the passive target and the joint-limit use, each as a ratio <= 1 (met)
    assert record["worst_target"] in ("passive_final_joint_1", "joint_position_limits")
    assert 0.0 <= record["worst_task_ratio"] <= record["worst_ratio"] <= 1.0
    assert record["peak_active_torque_Nm"] > 0.0 and record["solver_iterations"] is None
    assert record["task_rows"] == 1 and record["limits_met"] is True


def test_a_cells_cpu_time_counts_the_child_its_solve_ran_in(monkeypatch):
    def judged_in_a_child(cell):  # a cell whose whole cost is in a fork, like its CSQP solves
        def spin():
            start = time.process_time()
            while time.process_time() - start < 0.3:
                pass
            return {"status": "met"}

        return call_in_child(spin).value

    monkeypatch.setattr(atlas_module, "_judged", judged_in_a_child)
    [cell] = build_cells([short("regulate-passive")], ((1,),), "exact", SSRMS)
    record = run_cell(cell)
    assert record["status"] == "met"
    assert record["cpu_s"] >= 0.28 and record["wall_s"] >= 0.28  # time.process_time() here: ~0


def test_a_raising_cell_is_failed_and_the_others_run():
    good = build_cells([short("regulate-passive")], ((1,),), "exact", SSRMS)[0]
    bad = dataclasses.replace(good, scenario=dataclasses.replace(good.scenario, q0=(0.0, 0.0, 0.0)))
    records = run_atlas([bad, good], jobs=2)
    assert records[0]["status"] == "failed" and "q0" in records[0]["error"]
    assert records[0]["task_met"] is None
    assert records[1]["status"] == "met"


def _die_on_joint_3(cell: AtlasCell) -> dict:
    """A cell function whose worker dies (SIGKILL) on the failure set (3,)."""
    if cell.failure_set == (3,):
        os.kill(os.getpid(), signal.SIGKILL)
    return {"failure_set": list(cell.failure_set), "status": "met", "pid": os.getpid()}


def test_a_killed_worker_fails_only_its_cell():
    cells = build_cells([short("regulate-passive")], tuple((j,) for j in range(1, 8)), "exact", SSRMS)
    records = run_atlas(cells, jobs=2, cell_fn=_die_on_joint_3)
    assert [r["failure_set"] for r in records] == [[j] for j in range(1, 8)]
    assert [r["status"] for r in records] == ["met", "met", "failed", "met", "met", "met", "met"]
    assert "died" in records[2]["error"]


# slow: the atlas twice, a full track-ee cell included; jobs=2 agreeing with serial runs is also
# checked cheaply (test_dask_executor_gives_the_serial_atlas, test_atlas_cmd's process pool vs dask)
@pytest.mark.slow
def test_same_atlas_for_one_and_two_jobs():
    cells = build_cells([short("regulate-passive", 2.0)], ((1,), (1, 7)), "auto", SSRMS)
    cells += build_cells([load_scenario("track-ee")], ((1, 7),), "auto", SSRMS)

    def strip(records):
        return [{k: v for k, v in r.items() if k not in ("wall_s", "cpu_s")} for r in records]

    one = run_atlas(cells, jobs=1)
    two = run_atlas(cells, jobs=2)
    assert strip(one) == strip(two)
    assert one[0]["status"] == "met" and one[-1]["status"] == "infeasible"
    assert all(r["status"] != "failed" for r in one)


def _summary(**changes) -> dict:
    summary = {
        "task_met": False,
        "completed": True,
        "warnings": [],
        "t_end_s": 40.0,
        "message": "ok",
        "task": [],
    }
    return {**summary, **changes}


def test_classify_puts_the_proved_spin_bound_first():
    """A passive joint that keeps the ee's spin (fsjf.motion.passive_spin) is the first reason."""
    missed = target_entry("ee_orientation_path_deviation", 0.0, 47.2, 47.2, 0.1, "deg")
    spin = {
        "joint": 7, "spin_rad_s": 0.0, "reference_turn_about_axis_rad": 0.8238, "reference_turn_rad": 3.065,
        "tolerance_rad": 0.001745, "least_turn_rad": 932.5, "least_mean_rate_rad_s": 23.31, "duration_s": 40.0,
    }  # fmt: skip
    status, kinds, reasons = classify(_summary(task=[missed], spin_bound=spin))
    assert status == "missed" and kinds == ["spin", "missed"]
    assert "keeps the ee's spin" in reasons[0] and "at least 932.5 rad in 40 s" in reasons[0]
    assert classify(_summary(task=[missed], spin_bound=None))[1] == ["missed"]


def test_classify_gives_what_rules_out_exact_tracking_after_the_spin_bound():
    """Where the task leaves no redundancy (fsjf.sim.exact_tracking), what rules out exact
    tracking inside the range is a reason; a record that rules nothing out is not."""
    missed = target_entry("ee_orientation_path_deviation", 0.0, 35.2, 35.2, 0.1, "deg")
    exact = {
        "n_rows": 6, "n_active": 6, "sigma_start": 0.4, "structural": False, "unique": True, "stop": None,
        "t_stop_s": 40.0, "duration_s": 40.0, "joint": 2, "t_leaves_range_s": 6.83, "angle_deg": -225.3,
        "t_angle_s": 18.1, "bound_deg": -180.0, "angle_past_bound_deg": 45.3, "sigma_stop": 0.2,
        "rules_out_exact_tracking_in_range": True,
    }  # fmt: skip
    status, kinds, reasons = classify(_summary(task=[missed], exact_tracking=exact))
    assert status == "missed" and kinds == ["exact", "missed"]
    assert "takes joint 2 past -180 deg at t = 6.83 s and to -225.3 deg" in reasons[0]
    inside = {**exact, "joint": None, "rules_out_exact_tracking_in_range": False}
    assert classify(_summary(task=[missed], exact_tracking=inside))[1] == ["missed"]
    singular = {**inside, "structural": True, "unique": False, "stop": "not-integrated"}
    status, kinds, reasons = classify(_summary(task=[missed], exact_tracking=singular))
    assert kinds == ["singular_task", "missed"] and "not decided here" in reasons[0]


def test_classify_names_each_reason():
    missed = target_entry("ee_final_position", [4, 2, 3], [4, 2, 3.5], 0.5, 0.01, "m")
    assert classify(_summary(task_met=True)) == ("met", [], [])
    status, kinds, reasons = classify(
        _summary(task=[missed], ocp={"converged": False, "message": "cap", "iterations": 300})
    )
    assert status == "missed" and kinds == ["convergence", "missed"]
    assert "OCP not converged" in reasons[0] and "ee_final_position (50 x tolerance)" in reasons[1]
    _, kinds, reasons = classify(
        _summary(task=[missed], task_pd={"near_singularity": True, "sigma_min": 1e-4})
    )
    assert kinds == ["singularity", "missed"] and "sigma_min 0.0001" in reasons[0]
    truncated = _summary(
        completed=False,
        t_end_s=12.0,
        status=BUDGET_STATUS,
        warnings=["... the run's wall-time budget of 5 s ran out ..."],
    )
    assert classify(truncated)[1] == ["budget"]
    departed = _summary(
        completed=False,
        t_end_s=12.4,
        status=GUARD_STATUS,
        message="stopped at t = 12.4 s: the physics left the plan by 123.1 deg on joint 7 (more than 90 deg)",
    )
    assert classify(departed)[1] == ["diverged"]
    # the guard's stop, though a warning names a CSQP budget stop: the simulator's mark decides
    noisy = {**departed, "warnings": ["no constrained plan: CSQP stopped by the wall-time budget 20 s"]}
    assert classify(noisy)[1] == ["diverged"]
    assert classify({**noisy, "status": BUDGET_STATUS})[1] == ["budget"]
    coarse = {"converged": True, "knot_defects": {"max_angle_deg": 3.1, "coarse": True}}
    _, kinds, reasons = classify({**departed, "ocp": coarse})
    assert kinds == ["diverged", "coarse_knots"] and "ends 3.1 deg from the plan" in reasons[1]
    fine = {
        "converged": True,
        "knot_defects": {"max_angle_deg": 0.04, "coarse": False},
    }  # below the threshold
    assert classify({**departed, "ocp": fine})[1] == ["diverged"]
    # a constrained solve that its budget cut: CSQP's own stop and the tube search's
    cut = {
        "converged": True, "constrained": True, "constrained_feasible": False,
        "stages": {"csqp": {"message": "CSQP stopped by the wall-time budget 28 s after 41 iterations",
                            "stopped_by_budget": True}},
        "tube_search_stopped": "the wall-time budget ran out before the 2 x tube",
    }  # fmt: skip
    _, kinds, reasons = classify(_summary(task=[missed], ocp=cut))
    assert kinds == ["budget", "missed"]
    assert "wall-time budget ran out in the constrained solve: CSQP stopped by" in reasons[0]
    assert "before the 2 x tube" in reasons[0]
    # infeasible on its own (all iterations used, no budget cut): not a budget reason
    spent = {**cut, "stages": {"csqp": {"message": "CSQP did not converge in 50 iterations"}}}
    assert classify(_summary(task=[missed], ocp={**spent, "tube_search_stopped": None}))[1] == ["missed"]
    assert classify(_summary(task=[missed], ocp={**cut, "constrained_feasible": True}))[1] == ["missed"]
    # CSQP's nearly feasible last iterate ran: the reason says so, in the check's own words
    near = {**spent, "tube_search_stopped": None, "executed_plan": "csqp-nearly-feasible",
            "nearly_feasible": {"runs": True, "reason": "CSQP's last iterate is nearly feasible (ee_box 0.01 x)"}}  # fmt: skip
    _, kinds, reasons = classify(_summary(task=[missed], ocp=near))
    assert kinds == ["nearly_feasible", "missed"] and "ee_box 0.01 x" in reasons[0]
    # the last rung's own solve cut (the search then reports no stop of its own)
    last = {**spent, "tube_search_stopped": None, "tube_search": [
        {"factor": 2.0, "message": "CSQP did not converge in 50 iterations"},
        {"factor": 10.0, "message": "CSQP stopped by the wall-time budget 4 s after 9 iterations",
         "stopped_by_budget": True},
    ]}  # fmt: skip
    _, kinds, reasons = classify(_summary(task=[missed], ocp=last))
    assert kinds == ["budget", "missed"] and "after 9 iterations" in reasons[0]
    # the homotopy on the passive targets stopped by the budget (its own stop, or its last step cut)
    homotopy = {"steps": [{"message": "FDDP converged in 65 iterations"}], "stopped": None}
    stopped = {**homotopy, "stopped": "the wall-time budget ran out before the step at 0.25 of the swing"}
    started = {
        **spent,
        "tube_search_stopped": None,
        "stages": {**spent["stages"], "hard_start": {"homotopy": stopped}},
    }
    _, kinds, reasons = classify(_summary(task=[missed], ocp=started))
    assert kinds == ["budget", "missed"] and "before the step at 0.25 of the swing" in reasons[0]
    step_cut = {
        **homotopy,
        "steps": [
            {
                "message": "FDDP stopped by the wall-time budget 9 s after 80 iterations",
                "stopped_by_budget": True,
            }
        ],
    }
    started["stages"]["hard_start"]["homotopy"] = step_cut
    assert classify(_summary(task=[missed], ocp=started))[1] == ["budget", "missed"]
    started["stages"]["hard_start"]["homotopy"] = homotopy  # it ran to the end: not a budget reason
    assert classify(_summary(task=[missed], ocp=started))[1] == ["missed"]
    # the soft solve from rest cut by its budget (reported in the hard start, or as the soft stage)
    rest_cut = {
        "message": "FDDP stopped by the wall-time budget 36 s after 250 iterations",
        "stopped_by_budget": True,
    }
    started["stages"]["hard_start"]["from_rest"] = rest_cut
    assert classify(_summary(task=[missed], ocp=started))[1] == ["budget", "missed"]
    soft_cut = {**spent, "tube_search_stopped": None, "stages": {**spent["stages"], "soft": rest_cut}}
    assert classify(_summary(task=[missed], ocp=soft_cut))[1] == ["budget", "missed"]
    # an FDDP solve cut by its budget is a budget reason too, beside the convergence one
    fddp = {
        "converged": False,
        "message": "FDDP stopped by the wall-time budget 24 s after 111 iterations",
        "stopped_by_budget": True,
    }
    assert classify(_summary(task=[missed], ocp={**fddp, "iterations": 111}))[1] == [
        "convergence",
        "budget",
        "missed",
    ]
    # the statuses' own flags decide, never the words of a message
    assert classify(_summary(task=[missed], ocp={**fddp, "iterations": 111, "stopped_by_budget": False}))[
        1
    ] == [
        "convergence",
        "missed",
    ]
    worded = {**spent, "tube_search_stopped": None, "stages": {"csqp": {"message": "wall-time budget"}}}
    assert classify(_summary(task=[missed], ocp=worded))[1] == ["missed"]
    # the filter's CSQP, where the merit rescue ran after it, cut by the budget
    merit = {"message": "merit"}
    rescue = {"ran": True, "filter": rest_cut, "merit": merit, "chosen": "merit"}
    rescued = {**worded, "stages": {"csqp": merit, "rescue": rescue}}
    assert classify(_summary(task=[missed], ocp=rescued))[1] == ["budget", "missed"]
    # the rescue's own cut counts where the filter's plan was kept (and is the one in csqp)
    kept = {**rescue, "filter": merit, "merit": rest_cut, "chosen": "filter"}
    assert classify(_summary(task=[missed], ocp={**rescued, "stages": {"csqp": merit, "rescue": kept}}))[
        1
    ] == [
        "budget",
        "missed",
    ]


def test_worst_target_ranks_limits_by_their_use_like_every_ratio():
    small = target_entry("passive_final_joint_1", -30, -30.01, 0.01, 0.1, "deg")  # ratio 0.1
    large = target_entry("ee_final_position", 0, 0, 0.02, 0.01, "m")  # ratio 2
    inside = target_entry("joint_position_limits", 180, 90, 0.5, 1.0, "fraction of the limit")
    past = target_entry("joint_position_limits", 180, -361, 2.006, 1.0, "fraction of the limit")
    assert worst_target([small, inside]) == ("joint_position_limits", pytest.approx(0.5))
    assert worst_target([small, large, inside]) == ("ee_final_position", pytest.approx(2.0))
    assert worst_target([small, large, past]) == ("joint_position_limits", pytest.approx(2.006))
    unjudged = target_entry("ee_path_deviation", 0, None, float("nan"), 0.01, "m")
    assert worst_target([past, unjudged]) == ("ee_path_deviation", None)  # not judged ranks worst
    assert worst_target([]) == (None, None)


@pytest.mark.slow  # starts a Dask LocalCluster: ~6 s; make test-slow (and .ci/run) runs it
def test_dask_executor_gives_the_serial_atlas():
    distributed = pytest.importorskip("distributed")
    cells = build_cells([short("regulate-passive", 2.0)], ((1,),), "exact", SSRMS)
    cells += build_cells([load_scenario("track-ee")], ((2, 3), (1, 7)), "auto", SSRMS)

    def strip(records):
        return [{k: v for k, v in r.items() if k not in ("wall_s", "cpu_s")} for r in records]

    serial = run_atlas(cells, jobs=1)
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        on_cluster = run_atlas(cells, executor=client.get_executor())
    assert strip(on_cluster) == strip(serial)
    assert [r["status"] for r in serial] == ["met", "infeasible", "infeasible"]


def test_exact_without_a_plan_is_missed_not_failed():
    """track-ee with joint 2 free-swinging: joint 2 does not conserve its momentum (no exact
    first-order relation) and track-ee has no passive target for the PD fallback: missed, not run."""
    from fsjf.coupling.conservation import momentum_conservation
    from fsjf.coupling.partition import Partition

    gap, conserving = build_cells([load_scenario("track-ee")], ((2,), (1,)), "exact", SSRMS)
    robot = scenario_robot(gap.scenario)
    q0 = initial_configuration(robot, gap.scenario)
    for cell, conserves in ((gap, False), (conserving, True)):  # by finite differences of M
        check = momentum_conservation(robot, Partition.for_robot(robot, cell.failure_set), q0, step=1e-5)
        assert bool(np.all(check.conserving)) is conserves
    record = run_cell(gap)
    assert (
        record["status"] == "missed" and record["reason_kinds"] == ["no_plan"] and record["planner"] is None
    )
    assert "do not conserve" in record["reason"] and record["wall_s"] < 10.0
    assert planner_gap(conserving) is None  # joint 1 conserves its momentum: the exact plan exists


def test_a_constrained_cell_records_the_plan_that_ran_with_or_without_a_path(monkeypatch):
    """regulate-fixed-attitude has no ee path: its record names the plan that ran all the same,
    and carries no tube fields (they belong to a path)."""
    from types import SimpleNamespace

    missed = {"name": "base_attitude_change", "met": False, "ratio": 3.5, "error": 0.35, "tolerance": 0.1}
    summary = {
        "task_met": False, "task": [missed], "planner": "ocp", "planner_reason": "no exact plan",
        "peak_active_torque_Nm": 5.0, "completed": True,
        "ocp": {"constrained": True, "constrained_feasible": False, "executed_plan": "csqp-nearly-feasible",
                "iterations": 7, "converged": False},
    }  # fmt: skip
    monkeypatch.setattr(atlas_module, "run_scenario", lambda *a, **k: SimpleNamespace(summary=summary))
    [cell] = build_cells([short("regulate-fixed-attitude")], ((1,),), "auto", SSRMS)
    record = run_cell(cell)
    assert record["status"] == "missed" and record["executed_plan"] == "csqp-nearly-feasible"
    assert record["tube_tolerance_m"] is None and record["smallest_feasible_tube_m"] is None
    unconstrained = {**summary, "ocp": {"constrained": False, "executed_plan": "soft-only"}}
    monkeypatch.setattr(atlas_module, "run_scenario", lambda *a, **k: SimpleNamespace(summary=unconstrained))
    assert run_cell(cell)["executed_plan"] is None  # no constrained solve: no plan label
