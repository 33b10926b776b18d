"""Scenario -> OcpTask translation, the [ocp] schema, auto's choice, and a short OCP run
judged under physics (tau bound in the record, tau_b = tau_P = 0, momentum conserved)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pinocchio as pin
import pytest
from conftest import raw_scenario, scenario_setup
from fresh_cli import run_fresh

from fsjf.errors import InvalidArgumentError, ScenarioError
from fsjf.motion.ocp import OcpTask
from fsjf.scenarios.planners.ocp_task import (
    REFINE_MAX_KNOTS,
    REFINE_VELOCITY_BOUND_RAD_S,
    ocp_task_from_scenario,
    plan_scenario_ocp,
    refined_task,
    run_ocp,
)
from fsjf.scenarios.runner import run_scenario
from fsjf.scenarios.spec import load_scenario, scenario_dir, scenario_from_dict
from fsjf.sim.budget import GUARD_STATUS
from fsjf.sim.knot_defects import KNOT_DEFECT_WARN_DEG, KNOT_DEFECT_WARNING_START, knot_defects
from fsjf.sim.monitors import monitor


def test_translation_of_the_shipped_scenarios():
    s = load_scenario("regulate-passive")
    robot, _, q0 = scenario_setup(s)
    task = ocp_task_from_scenario(robot, s, q0)
    assert task.passive_targets_rad == {1: math.radians(-30.0), 4: math.radians(-30.0)}
    assert task.ee_target_m is None and not task.hold_base_attitude and task.rest_at_end
    assert task.knots == s.ocp["knots"] == 50 and task.integrator == "rk4"  # the file's [ocp] table
    # the soft barrier sits one degree inside the robot's [-180, 180] deg range
    assert task.position_bound_rad == pytest.approx(math.radians(179.0))
    assert task.position_bound_rad < min(robot.limits.upper_rad.min(), -robot.limits.lower_rad.max())
    assert task.use_robot_limits  # the default barrier keeps each joint inside the robot's limits
    # a knot choice given on the command line replaces the file's knots, whichever form it takes
    task = ocp_task_from_scenario(robot, s, q0, {"knot_interval_s": 2.0, "knots": None})
    assert task.knots == 20 and task.knot_interval_s == pytest.approx(2.0)
    file_interval = dataclasses.replace(s, ocp={"knot_interval_s": 2.0})
    assert ocp_task_from_scenario(robot, file_interval, q0, {"knots": 8}).knots == 8

    s = load_scenario("track-ee-and-regulate")
    robot, _, q0 = scenario_setup(s)
    task = ocp_task_from_scenario(robot, s, q0, {"knots": 20, "integrator": "euler", "tau_max_Nm": None})
    np.testing.assert_array_equal(task.ee_target_m, [4.0, 2.0, 3.0])
    refs = task.ee_references()
    pin.framesForwardKinematics(robot.model, robot.data, q0)
    np.testing.assert_allclose(refs[0], robot.data.oMf[robot.ee_frame_id].translation, atol=1e-12)
    # the line's points are collinear with the start and the target
    direction = np.array([4.0, 2.0, 3.0]) - refs[0]
    for p in refs:
        assert (
            np.linalg.norm(np.cross(p - refs[0], direction)) < 1e-9 * np.linalg.norm(direction) ** 2 + 1e-12
        )
    assert task.knots == 20 and task.integrator == "euler"

    assert task.ee_target_rotation is None and task.ee_rotation_references() is None  # no orientation

    s = load_scenario("regulate-fixed-attitude")
    robot, _, q0 = scenario_setup(s)
    assert ocp_task_from_scenario(robot, s, q0).hold_base_attitude

    # track-ee: the orientation target (pin.rpy of the file) and the geodesic from the start
    s = load_scenario("track-ee")
    robot, _, q0 = scenario_setup(s)
    task = ocp_task_from_scenario(robot, s, q0, {"knots": 20})
    target = pin.rpy.rpyToMatrix(np.radians(s.plan["ee_target_rpy_deg"]))
    np.testing.assert_allclose(task.ee_target_rotation, target, atol=1e-12)
    rotations = task.ee_rotation_references()
    pin.framesForwardKinematics(robot.model, robot.data, q0)
    np.testing.assert_allclose(rotations[0], robot.data.oMf[robot.ee_frame_id].rotation, atol=1e-12)
    angles = [np.linalg.norm(pin.log3(rotations[0].T @ r)) for r in rotations]
    assert np.all(np.diff(angles) >= -1e-12)  # moving away from the start along the geodesic


def test_ocp_table_is_validated_by_name():
    data = raw_scenario("regulate-passive")
    data["ocp"] = {"knots": 50, "integrator": "euler", "weights": {"control": 0.1}}
    s = scenario_from_dict(data)
    assert s.ocp == {"knots": 50, "integrator": "euler", "weights": {"control": 0.1}}
    for bad, needle in (
        ({"knotz": 3}, "'ocp.knotz': unknown"),
        ({"knots": 0}, "'ocp.knots'"),
        ({"integrator": "rk2"}, "'ocp.integrator'"),
        ({"tau_max_Nm": -1.0}, "'ocp.tau_max_Nm'"),
        ({"weights": {"speed": 1.0}}, "'ocp.weights.speed'"),
    ):
        data["ocp"] = bad
        with pytest.raises(ScenarioError, match=needle):
            scenario_from_dict(data)


def test_nan_ee_target_in_a_scenario_is_refused():
    data = raw_scenario("track-ee-and-regulate")
    data["plan"]["ee_target_m"] = [4.0, float("nan"), 3.0]
    with pytest.raises(ScenarioError, match="ee_target_m"):
        scenario_from_dict(data)


@pytest.fixture(scope="module")
def bounded_run():
    """Joint 1 passive -50 -> -30 deg in 20 s, 40 knots, |tau| <= 0.5 N m: auto picks ocp."""
    data = raw_scenario("regulate-passive")
    data.update(passive=[1], duration_s=20.0)
    data["plan"]["passive_target_deg"] = [-30.0]
    # the soft BoxFDDP solve alone: this test is about its torque bound (the constrained solve
    # has its own tests, test_ocp_hard.py; on this task its CSQP stage hits the QP cap)
    data["ocp"] = {"knots": 40, "position_bound_deg": 720.0, "hard_constraints": False}
    return run_scenario(scenario_from_dict(data), "auto", ocp_overrides={"tau_max_Nm": 0.5})


def test_bounded_ocp_run_meets_its_target_under_physics(bounded_run):
    run, s = bounded_run, bounded_run.summary
    assert (
        s["planner"] == "ocp" and s["planner_requested"] == "auto" and "torque bound" in s["planner_reason"]
    )
    assert s["ocp"]["converged"] and s["ocp"]["bounded"] and s["ocp"]["warm_start"] == "rest"
    physics = run.physics
    assert np.abs(physics.tau).max() <= 0.5 + 1e-9 and s["ocp"]["tau_bound_respected"]
    assert np.all(physics.tau[:, :6] == 0.0) and np.all(physics.tau[:, run.partition.passive_indices] == 0.0)
    final = math.degrees(physics.q[-1, run.robot.q_index(1)])
    assert abs(final + 30.0) < 0.1 and s["passive"][0]["final_error"] < 0.1
    assert s["passive"][0]["final"] == pytest.approx(final)
    mon = monitor(run.robot, physics)
    assert mon["momentum_drift"] == pytest.approx(s["momentum_drift"])
    assert mon["momentum_drift"] < 1e-6  # momentum ~1e2 SI: relative drift < 1e-8
    # the test widens the OCP's joint bound to 720 deg (no barrier: fast), so the plan may turn a
    # joint past the robot's [-180, 180] deg range: the verdict must say so, and nothing else
    assert s["ocp"]["position_bound_deg"] == pytest.approx(720.0)  # explicit: no robot limits
    task = {e["name"]: e for e in s["task"]}
    q = physics.q[:, 7:]
    inside = bool(np.all((q >= run.robot.limits.lower_rad) & (q <= run.robot.limits.upper_rad)))
    assert task["joint_position_limits"]["met"] == inside
    assert s["completed"] and [w for w in s["warnings"] if "joint_position_limits" not in w] == []


def test_execution_budget_override_stops_the_execution():
    """``execution_max_wall_s`` (the atlas's per-cell budget) stops the plan's execution on the
    physics, which then reports a truncated run, never a met task."""
    data = raw_scenario("regulate-passive")
    data.update(passive=[1], duration_s=20.0)
    data["plan"]["passive_target_deg"] = [-30.0]
    data["ocp"] = {"knots": 20, "position_bound_deg": 720.0}  # the plan is not judged: few knots
    run = run_scenario(scenario_from_dict(data), "ocp", ocp_overrides={"execution_max_wall_s": 1e-3})
    s = run.summary
    assert not s["completed"] and not s["task_met"] and run.physics.t[-1] < 20.0
    assert "wall-time budget" in run.physics.message


def test_ocp_planner_refuses_a_pd_scenario():
    with pytest.raises(InvalidArgumentError, match="PD scenario"):
        run_scenario(load_scenario("pd-regulate"), "ocp")


BAD_OCP_OPTIONS = [
    (["--knots", "0"], "--knots=0"),
    (["--tau-max", "-1"], "--tau-max=-1.0"),
    (["--integrator", "midpoint"], "invalid choice"),
]


@pytest.fixture(scope="module")
def cli_refusals(tmp_path_factory):
    """``fsjf run`` of each ``BAD_OCP_OPTIONS`` case, then of track-ee-and-regulate with its
    ee target moved 40 m out: all in one fresh interpreter, as ``python -m fsjf`` would."""
    folder = tmp_path_factory.mktemp("cli")
    bad = folder / "far.toml"
    text = scenario_dir().joinpath("track-ee-and-regulate.toml").read_text()
    bad.write_text(text.replace("ee_target_m = [4.0, 2.0, 3.0]", "ee_target_m = [40.0, 2.0, 3.0]"))
    lines = [
        ["run", "regulate-passive", "--out", str(folder / f"o{k}"), *argv]
        for k, (argv, _) in enumerate(BAD_OCP_OPTIONS)
    ]
    return run_fresh([*lines, ["run", str(bad), "--out", str(folder / "o")]])


@pytest.mark.parametrize(("argv", "needle"), BAD_OCP_OPTIONS)
def test_cli_bad_ocp_options(argv, needle, cli_refusals):
    proc = cli_refusals[BAD_OCP_OPTIONS.index((argv, needle))]
    assert proc.returncode == 2 and needle in proc.stderr and "Traceback" not in proc.stderr


def test_cli_far_ee_target_says_how_far(cli_refusals):
    proc = cli_refusals[-1]
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert "m too far" in proc.stderr and "from the system CoM" in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1


# slow: the shipped 40 s scenario end to end; an OCP run judged under physics also runs cheaply
# in test_bounded_ocp_run_meets_its_target_under_physics
@pytest.mark.slow
def test_shipped_regulate_fixed_attitude_is_met_by_auto_under_physics():
    """Section 5.1.4 with the default planner: ``auto`` picks the OCP (the exact plan leaves
    the joint range) and its executed run holds the base attitude within 0.1 deg over the
    whole run and brings joint 1 to 0 deg, recomputed here from the physics samples, with
    every joint inside [-180, 180] deg and momentum conserved."""
    s = load_scenario("regulate-fixed-attitude")
    run = run_scenario(s, "auto")
    robot, partition = run.robot, run.partition
    ocp = run.summary["ocp"]
    # a plan the solver stands behind: converged, or (the merit rescue's, short of its KKT
    # test) meeting every hard constraint
    assert run.planner == "ocp" and (ocp["converged"] or ocp["constrained_feasible"])
    q = run.physics.q
    rot0 = pin.Quaternion(q[0, 3:7]).normalized().toRotationMatrix()
    turned = [
        math.degrees(
            np.linalg.norm(pin.log3(rot0.T @ pin.Quaternion(qk[3:7]).normalized().toRotationMatrix()))
        )
        for qk in q
    ]
    assert max(turned) < 0.1
    assert abs(math.degrees(q[-1, robot.q_index(1)])) < 0.1
    cols = [robot.q_index(j) for j in robot.joint_numbers]
    assert np.abs(np.degrees(q[:, cols])).max() <= 180.0
    assert np.all(run.physics.tau[:, partition.passive_indices] == 0.0)
    mon = monitor(robot, run.physics)
    assert mon["momentum_drift"] < 1e-6  # SI; the momentum scale is ~1e4
    assert run.summary["task_met"]


@pytest.mark.slow
# its OCP has a 400 s budget of its own (all 150 CSQP iterations), beyond pytest-timeout's
# 300 s: 124 s on an idle machine, over 300 s on a slower one sharing its two cores
@pytest.mark.timeout(1200)
def test_fine_knots_meet_track_ee_and_regulate_with_joint_2_where_50_knots_miss():
    """``[ocp] fine_knots``: with joint 2 passive the 50-knot constrained plan moves the system
    CoM by decimetres (its RK4 knots do not conserve momentum) and misses the line under the
    physics; solved again at 200 knots from it, the plan keeps its CoM within 1 cm and the
    physics meets every target, recomputed here: the line within 1 cm at every sample, the
    ee at its target, joint 2 at 0 deg, every joint inside the range, momentum conserved."""
    from fsjf.scenarios.joint_inputs import with_overrides
    from fsjf.sim.knot_defects import COM_DRIFT_WARN_M
    from fsjf.sim.replay import ee_positions

    base = load_scenario("track-ee-and-regulate")
    robot, _, _ = scenario_setup(base)
    scenario = with_overrides(base, robot, passive=(2,), targets_deg=[0.0])
    overrides = {"knots": 50, "fine_knots": 200, "max_wall_s": 400.0}  # room for all 150 iterations
    run = run_scenario(scenario, "ocp", ocp_overrides=overrides, max_wall_s=900.0)  # the run's own budget
    robot, partition, physics = run.robot, run.partition, run.physics
    assert run.summary["completed"] and physics.t[-1] == pytest.approx(40.0), run.summary["stop_reason"]
    fine = run.summary["ocp"]["fine"]
    assert fine["chosen"] and run.summary["ocp"]["executed_plan"] == "csqp-fine-knots"
    assert fine["coarse_max_com_drift_m"] > 10 * COM_DRIFT_WARN_M > 10 * fine["fine_max_com_drift_m"]
    assert run.plan.task.knots == 200
    error = np.linalg.norm(ee_positions(robot, physics.q) - run.ee_desired_m, axis=1)
    assert error.max() <= 0.01 and error[-1] <= 0.01
    assert abs(math.degrees(physics.q[-1, robot.q_index(2)])) <= 0.1
    cols = [robot.q_index(j) for j in robot.joint_numbers]
    assert np.abs(np.degrees(physics.q[:, cols])).max() <= 180.0
    assert np.all(physics.tau[:, partition.passive_indices] == 0.0)
    assert monitor(robot, physics)["momentum_drift"] < 1e-6
    assert run.summary["task_met"]


def test_refined_task_halves_the_knot_interval_and_bounds_the_rates():
    task = OcpTask(40.0, knots=50)
    finer = refined_task(task)
    assert finer.knots == 100 and finer.knot_interval_s == pytest.approx(0.4)
    assert finer.velocity_bound_rad_s == REFINE_VELOCITY_BOUND_RAD_S
    assert refined_task(OcpTask(40.0, knots=REFINE_MAX_KNOTS - 20)).knots == REFINE_MAX_KNOTS  # capped
    assert (
        refined_task(OcpTask(40.0, knots=2 * REFINE_MAX_KNOTS)).knots == 2 * REFINE_MAX_KNOTS
    )  # never fewer
    capped = refined_task(OcpTask(40.0, knots=REFINE_MAX_KNOTS))  # only the bound changes
    assert capped.knots == REFINE_MAX_KNOTS and capped.velocity_bound_rad_s == REFINE_VELOCITY_BOUND_RAD_S
    assert (
        refined_task(OcpTask(40.0, knots=50, velocity_bound_rad_s=0.2)).velocity_bound_rad_s == 0.2
    )  # kept lower
    assert (
        refined_task(OcpTask(40.0, knots=REFINE_MAX_KNOTS, velocity_bound_rad_s=0.2)) is None
    )  # nothing to do


def _coarse_scenario(**ocp):
    """Joint 1 passive -50 -> -30 deg in 20 s on 10 Euler knots: far from the physics."""
    data = raw_scenario("regulate-passive")
    data.update(passive=[1], duration_s=20.0)
    data["plan"]["passive_target_deg"] = [-30.0]
    data["ocp"] = {
        "knots": 10,
        "integrator": "euler",
        "hard_constraints": False,
        **ocp,
    }  # refining: soft only
    return scenario_from_dict(data)


def test_a_coarse_plan_whose_execution_leaves_it_is_solved_again():
    s = _coarse_scenario()  # 10 Euler knots: 11 deg defects, the execution leaves the plan at 18 s
    robot, partition, q0 = scenario_setup(s)
    run = run_ocp(robot, partition, s, q0)
    refinement = run.summary["refinement"]
    first, refined = refinement["first"], refinement["refined"]
    assert first["knots"] == 10 and first["velocity_bound_rad_s"] is None
    assert first["knot_defect_max_deg"] > KNOT_DEFECT_WARN_DEG and "coarse" in refinement["why"]
    assert not first["execution_completed"] and "left the plan" in first["execution_message"]
    assert refined["knots"] == 20 and refined["velocity_bound_rad_s"] == REFINE_VELOCITY_BOUND_RAD_S
    assert refined["execution_completed"] and run.physics.success
    # the summary describes the plan that ran, and its defect is recomputed the same
    assert run.plan.task.knots == run.summary["knots"] == 20
    assert run.summary["velocity_bound_rad_s"] == REFINE_VELOCITY_BOUND_RAD_S
    defect = knot_defects(robot, partition, run.plan).max_angle_deg
    assert run.summary["knot_defects"]["max_angle_deg"] == pytest.approx(defect, rel=1e-9)
    assert defect == pytest.approx(refined["knot_defect_max_deg"], rel=1e-9)
    assert any("solved again from rest with 20 knots" in n for n in run.notes)
    assert refinement["chosen"] == "refined"  # its execution got further (to the end)
    # the solver facts in the summary are the refined plan's
    status = run.plan.status
    assert (run.summary["converged"], run.summary["iterations"]) == (status.converged, status.iterations)
    assert run.summary["warm_start"] == "rest" and refined["iterations"] == status.iterations
    assert sum(w.startswith(KNOT_DEFECT_WARNING_START) for w in run.warnings) == (
        defect > KNOT_DEFECT_WARN_DEG
    )


def test_no_refinement_when_the_execution_holds_or_when_turned_off():
    s = _coarse_scenario(knots=20)  # 4 deg defects, but the execution holds to the end
    robot, partition, q0 = scenario_setup(s)
    held = run_ocp(robot, partition, s, q0)
    assert held.physics.success and held.summary["refinement"] is None and held.plan.task.knots == 20
    assert held.summary["knot_defects"]["max_angle_deg"] > KNOT_DEFECT_WARN_DEG
    assert any(w.startswith(KNOT_DEFECT_WARNING_START) for w in held.warnings)  # said, not acted on
    for off in (
        run_ocp(robot, partition, _coarse_scenario(refine=False), q0),
        run_ocp(robot, partition, _coarse_scenario(), q0, overrides={"refine": False}),  # --no-refine
    ):
        assert off.summary["refinement"] is None and not off.physics.success and off.plan.task.knots == 10


def test_no_refinement_when_the_run_has_no_time_left_for_another_solve():
    s = _coarse_scenario()  # the execution leaves the plan, as above
    robot, partition, q0 = scenario_setup(s)
    left = iter([100.0, 1e-6])  # enough for the first execution; then less than the first solve took

    def clock():
        return {"max_wall_s": next(left), "progress": None}

    run = run_ocp(robot, partition, s, q0, clock=clock)
    assert run.physics.status == GUARD_STATUS  # the execution left the plan: refinement was due
    assert run.summary["refinement"] is None and run.plan.task.knots == 10


def test_fine_knots_is_checked_before_solving_and_a_note_where_it_cannot_apply():
    scenario = load_scenario("track-ee-and-regulate")
    robot, partition, q0 = scenario_setup(scenario)
    with pytest.raises(InvalidArgumentError, match="more knots than the plan's 10"):
        plan_scenario_ocp(robot, partition, scenario, q0, overrides={"knots": 10, "fine_knots": 10})
    soft = plan_scenario_ocp(
        robot, partition, scenario, q0, overrides={"knots": 10, "fine_knots": 40, "max_iterations": 5},
        constrained=False,
    )  # fmt: skip
    assert any("fine_knots applies to the constrained solve only" in n for n in soft.notes)
    assert "fine" not in soft.summary and soft.plan.task.knots == 10
