"""--planner task-pd and ocp+task-pd: the summary block, the plan reference, bad input,
the infeasible target explained, and the must-show of issue 13 on its feasible variant."""

from __future__ import annotations

import dataclasses
from types import SimpleNamespace

import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_Q_DEG

from fsjf.cli import main
from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.robot.state import make_configuration
from fsjf.scenarios.planners.task_pd_task import plan_reference
from fsjf.scenarios.runner import run_scenario
from fsjf.scenarios.spec import load_scenario

TASK_PD_KEYS = {"gains", "weights", "damping", "sigma_min", "near_singularity", "singular_times_s"}


@pytest.mark.slow  # a whole task-pd run: ~8 s; make test-slow (and .ci/run) runs it
def test_task_pd_meets_regulate_passive_with_a_non_conserving_joint():
    """regulate-passive (joints 1 and 4; joint 4 conserves no momentum, so no exact
    first-order plan exists): task-pd brings both to -30 deg within 0.1 deg and keeps every
    joint inside [-180, 180] deg, judged under the physics; the summary block."""
    run = run_scenario("regulate-passive", planner="task-pd")
    s = run.summary
    assert s["planner"] == "task-pd" and "task-space PD" in s["method"]
    assert s["completed"] and s["task_met"], s["warnings"]
    passive_q = [run.robot.q_index(j) for j in (1, 4)]
    np.testing.assert_allclose(np.degrees(run.physics.q[-1, passive_q]), [-30.0, -30.0], atol=0.1)
    assert np.abs(np.degrees(run.physics.q[:, 7:])).max() <= 180.0
    block = s["task_pd"]
    assert TASK_PD_KEYS <= set(block)
    assert isinstance(block["sigma_min"], float) and block["sigma_min"] > 0
    assert block["near_singularity"] is False and block["singular_times_s"] == []
    assert block["peak_active_torque_Nm"] == pytest.approx(s["peak_active_torque_Nm"])


def test_more_task_rows_than_active_joints_is_bad_input(tmp_path, capsys):
    """track-ee has 6 rows; joints 1 and 4 passive leave 5 active joints."""
    scenario = dataclasses.replace(load_scenario("track-ee"), passive=(1, 4))
    with pytest.raises(
        InvalidArgumentError, match="6 task rows .*5 active joints.*fewer active joints than task rows"
    ):
        run_scenario(scenario, planner="task-pd")
    status = main(
        ["run", "track-ee", "--passive", "1,4", "--planner", "task-pd", "--out", str(tmp_path / "x")]
    )
    err = capsys.readouterr().err.strip().splitlines()
    assert status == 2 and len(err) == 1 and "fewer active joints than task rows" in err[0]
    with pytest.raises(SystemExit) as info:  # a misspelt planner: argparse's choices
        main(["run", "track-ee", "--planner", "task_pd", "--out", str(tmp_path / "y")])
    assert info.value.code == 2 and "invalid choice: 'task_pd'" in capsys.readouterr().err


def test_plan_reference_hermite_through_the_knots(ssrms_light):
    """A smooth fake plan: the reference equals it at the knots, and between knots it is
    within the cubic interpolation error; its rate is the derivative of its value."""
    robot = ssrms_light
    part = Partition.for_robot(robot, [4])
    t = np.linspace(0.0, 4.0, 41)
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))

    def joints(s):
        return np.radians(PAPER_Q_DEG) + 0.3 * np.sin(0.5 * s + np.arange(7))

    def joint_rates(s):
        return 0.15 * np.cos(0.5 * s + np.arange(7))

    qs = np.array([np.concatenate([q0[:7], joints(s)]) for s in t])
    vs = np.array([np.concatenate([np.zeros(6), joint_rates(s)]) for s in t])
    plan = SimpleNamespace(t=t, q=qs, v=vs)
    ref = plan_reference(robot, part, plan)
    for s in (0.0, 1.05, 2.37, 4.0):
        theta, rate, acc = ref.passive(s)
        assert theta[0] == pytest.approx(joints(s)[3], abs=1e-5)
        assert rate[0] == pytest.approx(joint_rates(s)[3], abs=1e-4)
        assert acc[0] == pytest.approx(-0.075 * np.sin(0.5 * s + 3), abs=5e-3)
        th_a, rate_a, _ = ref.active(s)
        np.testing.assert_allclose(th_a, np.delete(joints(s), 3), atol=1e-5)
        q = np.concatenate([q0[:7], joints(s)])
        pin.framesForwardKinematics(robot.model, robot.data, q)
        np.testing.assert_allclose(
            ref.ee(s).position, robot.data.oMf[robot.ee_frame_id].translation, atol=1e-4
        )
    h = 1e-5
    fd = (ref.ee(2.05 + h).position - ref.ee(2.05 - h).position) / (2 * h)
    np.testing.assert_allclose(ref.ee(2.05).velocity, fd, atol=1e-8)
    fd_acc = (ref.ee(2.05 + h).velocity - ref.ee(2.05 - h).velocity) / (2 * h)
    np.testing.assert_allclose(ref.ee(2.05).acceleration, fd_acc, atol=1e-6)


def _with_task_pd(table: dict) -> dict:
    import tomllib

    from fsjf.scenarios.spec import scenario_dir

    data = tomllib.loads(scenario_dir().joinpath("track-ee-and-regulate.toml").read_text())
    data["task_pd"] = table
    return data


def test_task_pd_table_is_validated():
    from fsjf.errors import ScenarioError
    from fsjf.scenarios.planners.task_pd_task import DEFAULTS, settings_of
    from fsjf.scenarios.spec import scenario_from_dict

    ok = scenario_from_dict(_with_task_pd({"kp": 2, "kd": {"passive": 3.0}, "weights": {"passive": 0.5}}))
    settings = settings_of(ok)
    assert (
        settings["kp"] == 2.0
        and settings["kd"] == {"passive": 3.0}
        and settings["weights"] == {"passive": 0.5}
    )
    assert settings["null_space_damping"] == DEFAULTS["null_space_damping"]
    bad = [
        ({"kp": float("nan")}, "task_pd.kp"),
        ({"kd": -1.0}, "task_pd.kd"),
        ({"weights": 0.0}, "task_pd.weights"),
        ({"kp": {"wrist": 1.0}}, "task_pd.kp.wrist"),
        ({"singular_threshold": 0.0}, "task_pd.singular_threshold"),
        ({"metric": "energy"}, "task_pd.metric"),
        ({"gain": 1.0}, "task_pd.gain"),
    ]
    for table, key in bad:
        with pytest.raises(ScenarioError, match=key.replace(".", r"\.")):
            scenario_from_dict(_with_task_pd(table))


def test_the_shipped_joint_4_target_is_reported_infeasible_with_the_reason():
    """track-ee-and-regulate with joint 4 -> 0 deg: the fixed CoM puts the target out of
    reach (fsjf.motion.reachability): by default nothing runs; attempted, task-pd says so, and
    the physics misses it."""
    scenario = dataclasses.replace(load_scenario("track-ee-and-regulate"), passive=(4,), duration_s=5.0)
    stopped = run_scenario(scenario, planner="task-pd").summary
    assert stopped["planner"] is None and stopped["t_end_s"] == 0.0 and not stopped["task_met"]
    assert "joint 4 at 0 deg" in stopped["infeasible"]
    s = run_scenario(scenario, planner="task-pd", max_wall_s=3.0, attempt_infeasible=True).summary
    reason = [w for w in s["warnings"] if w.startswith("reachability:")]
    assert len(reason) == 1 and "infeasible for any planner" in reason[0] and "joint 4 at 0 deg" in reason[0]
    assert s["task_met"] is False
    assert not {t["name"]: t for t in s["task"]}["ee_final_position"]["met"]
