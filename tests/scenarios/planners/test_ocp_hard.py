"""The constrained OCP of a scenario (issue 23): hard constraints from the robot and the
task's [targets], both stages in summary["ocp"], the executed physics judged independently,
auto's choice, and bad input."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import raw_scenario, scenario_setup
from fresh_cli import run_fresh

from fsjf.motion.ocp_constraints import DEFAULT_POSITION_MARGIN_RAD, EE_BOX_FRACTION, TERMINAL_FRACTION
from fsjf.scenarios.planners.ocp_hard import NO_FEASIBLE_PLAN, scenario_hard_constraints
from fsjf.scenarios.planners.ocp_task import ocp_task_from_scenario
from fsjf.scenarios.planners.planner_choice import choose_planner
from fsjf.scenarios.runner import run_scenario
from fsjf.scenarios.spec import load_scenario, scenario_dir, scenario_from_dict
from fsjf.sim.replay import ee_positions


def _coarse_line(**ocp):
    """track-ee-and-regulate (joint 1 -> 0 deg, the ee on its 1 cm line) on 20 RK4 knots, and
    no soft joint barrier (position_bound_deg = 720): the soft stage then turns a joint far
    past 180 deg (measured 231 deg), which the hard range must undo."""
    data = raw_scenario("track-ee-and-regulate")
    data["ocp"] = {"knots": 20, "velocity_bound_rad_s": 0.5, "position_bound_deg": 720.0, **ocp}
    return scenario_from_dict(data)


@pytest.fixture(scope="module")
def coarse_run():
    return run_scenario(_coarse_line(), "ocp")


def test_constraints_come_from_the_targets_and_are_tighter():
    s = load_scenario("track-ee-and-regulate")
    robot, _, q0 = scenario_setup(s)
    hard = scenario_hard_constraints(robot, s, ocp_task_from_scenario(robot, s, q0, {"knots": 4}))
    assert hard.ee_path_tolerance_m == s.targets["ee_path_deviation_m"] == 0.01
    assert hard.ee_final_tolerance_m == s.targets["ee_final_position_m"]
    assert hard.passive_tolerance_rad == pytest.approx(math.radians(s.targets["passive_final_deg"]))
    assert hard.velocity_bound_rad_s == s.ocp["velocity_bound_rad_s"]
    assert hard.base_attitude_tolerance_rad is None and hard.rest
    assert (hard.position_lower_rad, hard.position_upper_rad) == (-math.pi, math.pi)
    assert hard.position_margin_rad == DEFAULT_POSITION_MARGIN_RAD > 0
    # the box's corner (Euclidean) and the terminal passive bound sit inside the tolerances
    assert math.sqrt(3) * EE_BOX_FRACTION < 1.0 and TERMINAL_FRACTION < 1.0
    s = load_scenario("regulate-fixed-attitude")
    robot, _, q0 = scenario_setup(s)
    hard = scenario_hard_constraints(robot, s, ocp_task_from_scenario(robot, s, q0))
    assert hard.base_attitude_tolerance_rad == pytest.approx(math.radians(0.1))
    assert hard.ee_path_tolerance_m is None and hard.ee_final_tolerance_m is None
    assert hard.velocity_bound_rad_s == 0.5  # no bound in the file nor on the robot: the default


def test_coarse_constrained_run_stays_inside_the_range_the_soft_plan_breaks(coarse_run):
    run, s = coarse_run, coarse_run.summary
    robot, partition = run.robot, run.partition
    cols = [robot.q_index(j) for j in robot.joint_numbers]
    assert s["planner"] == "ocp" and s["ocp"]["constrained"] and s["ocp"]["executed_plan"] == "csqp"
    # the soft stage breaks the range by degrees (plan_violations: forward kinematics on its states)
    assert s["ocp"]["stages"]["soft"]["violations"]["joint_range"] > math.radians(5.0)
    q = np.degrees(run.physics.q[:, cols])
    assert np.abs(q).max() <= 180.0 and s["completed"]  # every joint, every saved sample
    # the targets, recomputed from the physics samples
    ee = ee_positions(robot, run.physics.q)
    assert np.linalg.norm(ee - run.ee_desired_m, axis=1).max() < 0.01
    assert np.linalg.norm(ee[-1] - [4.0, 2.0, 3.0]) < 0.01
    assert abs(math.degrees(run.physics.q[-1, robot.q_index(1)])) < 0.1
    assert np.all(run.physics.tau[:, :6] == 0.0) and np.all(
        run.physics.tau[:, partition.passive_indices] == 0.0
    )
    assert s["task_met"] and not [w for w in s["warnings"] if NO_FEASIBLE_PLAN in w]


def test_summary_records_both_stages(coarse_run):
    o = coarse_run.summary["ocp"]
    soft, csqp = o["stages"]["soft"], o["stages"]["csqp"]
    for stage in (soft, csqp):
        assert stage["iterations"] >= 1 and stage["wall_s"] > 0.0 and isinstance(stage["converged"], bool)
    assert soft["solver"] in ("FDDP", "BoxFDDP") and csqp["solver"] == "CSQP"
    assert soft["violations"]["joint_range"] > math.radians(5.0)  # the soft stage breaks the range
    assert csqp["converged"] and csqp["feasible"] and csqp["kkt"] <= 1e-3
    assert 0.0 <= csqp["constraint_norm"] < 1e-3 and 0.0 <= csqp["gap_norm"] < 1e-6
    assert csqp["qp_iterations"] >= 1 and csqp["violations"]["ee_path_norm_m"] < 0.01
    assert o["stages"]["wall_s"] == pytest.approx(soft["wall_s"] + csqp["wall_s"])
    assert o["constraints"]["ee_path_tolerance_m"] == 0.01 and o["constrained_feasible"]
    assert o["stages"]["hard_start"] == {"warm_start_from": "rest"}  # the default: no homotopy ran
    assert o["iterations"] == csqp["iterations"]  # the top-level facts are the plan that ran
    assert "two stages" in coarse_run.summary["method"]


@pytest.mark.slow  # a CSQP run and the 40 s physics: ~5 s; make test-slow (and .ci/run) runs it
def test_a_torque_bound_too_small_is_a_verdict_with_the_reason():
    s = _coarse_line(knots=10, max_wall_s=5.0, tau_max_Nm=1e-4, refine=False)
    run = run_scenario(s, "ocp")
    o = run.summary
    assert not o["task_met"] and not o["ocp"]["constrained_feasible"]
    assert o["ocp"]["executed_plan"] == "soft-only"
    failed = [w for w in o["warnings"] if w.startswith(NO_FEASIBLE_PLAN)]
    assert len(failed) == 1 and "soft-only plan" in failed[0]
    assert np.abs(run.physics.tau[:, run.partition.active_indices]).max() <= 1e-4 + 1e-9


@pytest.mark.slow  # a whole auto run with CSQP: ~8 s; make test-slow (and .ci/run) runs it
def test_auto_picks_the_constrained_ocp_where_the_exact_plan_breaks_the_range():
    s = load_scenario("track-ee-and-regulate")
    robot, partition, q0 = scenario_setup(s)
    picked, why = choose_planner(robot, partition, s, q0)
    assert picked == "ocp" and "outside its range" in why and "constrained" in why


BAD_TUBES_OR_BOUNDS = [
    (("ee_path_deviation_m = 0.01", "ee_path_deviation_m = 0.0"), [], "ee_path_deviation_m"),
    (("ee_path_deviation_m = 0.01", "ee_path_deviation_m = -0.01"), [], "ee_path_deviation_m"),
    (None, ["--tau-max", "0"], "--tau-max"),
    (None, ["--tau-max", "-2"], "--tau-max"),
]


@pytest.fixture(scope="module")
def bad_tube_runs(tmp_path_factory):
    """``fsjf run --planner ocp`` of each ``BAD_TUBES_OR_BOUNDS`` case (track-ee-and-regulate,
    edited), all in one fresh interpreter, as ``python -m fsjf`` would."""
    lines = []
    for edit, argv, _ in BAD_TUBES_OR_BOUNDS:
        folder = tmp_path_factory.mktemp("bad-tube")
        text = scenario_dir().joinpath("track-ee-and-regulate.toml").read_text()
        if edit is not None:
            assert edit[0] in text
            text = text.replace(*edit)
        path = folder / "bad.toml"
        path.write_text(text)
        lines.append(["run", str(path), "--planner", "ocp", "--out", str(folder / "o"), *argv])
    return run_fresh(lines)


@pytest.mark.parametrize(("edit", "argv", "needle"), BAD_TUBES_OR_BOUNDS)
def test_cli_bad_tube_or_torque_bound_is_one_line_exit_2(edit, argv, needle, bad_tube_runs):
    proc = bad_tube_runs[BAD_TUBES_OR_BOUNDS.index((edit, argv, needle))]
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert needle in proc.stderr and len(proc.stderr.strip().splitlines()) == 1


def test_ocp_hard_start_reaches_the_two_stage_solve(monkeypatch):
    """``[ocp] hard_start`` is handed on to plan_two_stage (the default "rest")."""
    from fsjf.scenarios.planners import ocp_hard, ocp_task

    seen = []

    class Stop(Exception):
        pass

    def capture(*args, hard_start, **kwargs):
        seen.append(hard_start)
        raise Stop

    monkeypatch.setattr(ocp_hard, "plan_two_stage", capture)
    for given, expected in (({}, "rest"), ({"hard_start": "homotopy"}, "homotopy")):
        s = _coarse_line(**given)
        robot, partition, q0 = scenario_setup(s)
        with pytest.raises(Stop):
            ocp_task.plan_scenario_ocp(robot, partition, s, q0)
        assert seen[-1] == expected


def test_the_soft_stage_and_the_failure_say_what_the_homotopy_gave():
    from fsjf.motion.ocp_homotopy import HomotopyStart
    from fsjf.scenarios.planners.ocp_hard import homotopy_outcome, soft_stage_in_words

    steps = [
        {"fraction": 0.0, "iterations": 65, "wall_s": 2.5},
        {"fraction": 1.0, "iterations": 92, "wall_s": 4.0},
    ]
    cut = "the wall-time budget ran out before the step at 0.5 of the swing"
    words = homotopy_outcome(HomotopyStart(steps=steps, stopped=cut))
    assert cut in words and "2 steps, 157 FDDP iterations" in words  # 65 + 92
    unconverged = HomotopyStart(steps=steps, complete=True)  # no plan: not converged
    assert "did not converge at the task's own targets" in homotopy_outcome(unconverged)
    rest = {"iterations": 300, "wall_s": 15.0, "converged": False}
    plain = soft_stage_in_words({"soft": rest})
    assert plain == "soft FDDP 300 iterations, 15.00 s (not converged)" and "homotopy" not in plain
    last = {"iterations": 182, "wall_s": 7.0, "converged": True}
    hard_start = {
        "warm_start_from": "homotopy", "from_rest": rest,
        "homotopy": HomotopyStart(steps=steps, complete=True).as_dict(),  # as the summary holds it
    }  # fmt: skip
    words = soft_stage_in_words({"soft": last, "hard_start": hard_start})
    # the solve from rest is reported, not the homotopy's last step that stands in "soft"
    assert words.startswith("soft FDDP 300 iterations") and "(2 steps, 157 iterations" in words
    assert "CSQP started from the homotopy plan" in words


@pytest.mark.parametrize(
    ("executed", "words"),
    [
        ("soft-only", "the soft-only solve, as the constrained solve found no feasible plan"),
        ("csqp-nearly-feasible", "CSQP's last iterate, nearly feasible (no plan met every hard constraint)"),
        (
            "csqp-widened-tube",
            "CSQP in the widened ee path tube of 0.02 m (no feasible plan in the task's own",
        ),
        ("csqp-fine-knots", "CSQP at 100 finer knots, from the constrained plan"),
    ],
)
def test_the_method_names_the_plan_that_ran_where_none_was_feasible(executed, words):
    """A run's method says what ran, not the soft-only solve whatever ran (as before)."""
    from types import SimpleNamespace

    from fsjf.scenarios.planners.ocp_hard import constrained_solve_in_words

    status = SimpleNamespace(solver="CSQP", converged=False, iterations=203, wall_s=50.0)
    plan = SimpleNamespace(status=status, task=SimpleNamespace(knots=100, integrator="rk4"))
    ocp = {"constrained": True, "constrained_feasible": False, "executed_plan": executed,
           "smallest_feasible_tube_m": 0.020000000000000004}  # fmt: skip
    text = constrained_solve_in_words(ocp, plan)
    assert text.startswith(words) and text.endswith(
        "CSQP, 100 RK4 knots, NOT converged in 203 iterations, 50.00 s"
    )
    assert constrained_solve_in_words({"constrained": False}, plan).startswith(
        "Crocoddyl CSQP, 100 RK4 knots"
    )
