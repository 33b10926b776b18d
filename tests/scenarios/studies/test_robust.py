"""Monte Carlo robustness study: the nominal plant reproduces `fsjf run`, smc meets the
target like pd, trials do not depend on the job count, the report's statistics."""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path

import numpy as np
import pytest

from fsjf.errors import InvalidArgumentError, ScenarioError
from fsjf.robot.perturbation import PlantUncertainty
from fsjf.scenarios.runner import run_scenario
from fsjf.scenarios.spec import load_scenario
from fsjf.scenarios.studies.robust import (
    MAX_JOINT_RATE_RAD_S,
    RobustStudy,
    joint_rate_guard,
    run_study,
    smc_design,
    trial_physics,
)
from fsjf.scenarios.studies.robust_report import (
    controller_summary,
    markdown_table,
    study_report,
    write_report,
)
from fsjf.sim.disturbance import DisturbanceBounds

NOMINAL = (PlantUncertainty(), DisturbanceBounds())
SHORT_LINE = Path(__file__).parents[1] / "data" / "track-ee-short-line.toml"


@pytest.fixture(scope="module")
def pd_regulate():
    return load_scenario("pd-regulate")


def test_nominal_plant_reproduces_fsjf_run_bit_for_bit(pd_regulate):
    study = RobustStudy(pd_regulate, *NOMINAL, trials=1)
    physics, plant, _ = trial_physics(study, "pd", 0, None)
    reference = run_scenario(pd_regulate, "exact").physics
    assert plant.model is not None
    assert np.array_equal(physics.t, reference.t)
    assert np.array_equal(physics.q, reference.q) and np.array_equal(physics.v, reference.v)


def test_smc_meets_pd_regulate_like_pd_without_uncertainty(pd_regulate):
    study = RobustStudy(pd_regulate, *NOMINAL, trials=1)
    trials = run_study(study)["trials"]
    assert [t["controller"] for t in trials] == ["pd", "smc"]
    for t in trials:
        assert t["task_met"] and t["final_error_deg"] <= 0.1
        assert 0 < t["settling_time_s"] < pd_regulate.duration_s
    # pd's settling time is that of the closed form of e'' + K_D e' + K_P e = 0 (fsjf run's check)
    closed = run_scenario(pd_regulate, "exact").summary["pd"]["closed_form_settling_time_s"][0]
    assert trials[0]["settling_time_s"] == pytest.approx(closed, abs=1.0 / 30 + 1e-9)


def test_trials_are_identical_for_any_job_count(pd_regulate):
    short = dataclasses.replace(pd_regulate, duration_s=1.5)
    study = RobustStudy(
        short,
        PlantUncertainty.relative(0.2, payload_kg=20.0),
        DisturbanceBounds(0.5, 0.5, 0.5),
        trials=2,
        seed=3,
    )
    one, two = run_study(study, jobs=1), run_study(study, jobs=2)
    strip = lambda rows: [{k: v for k, v in r.items() if k != "wall_s"} for r in rows]  # noqa: E731
    assert strip(one["trials"]) == strip(two["trials"]) and one["design"] == two["design"]
    masses = [r["plant_mass_kg"] for r in one["trials"]]
    assert masses[0] != masses[1] and masses[0] == masses[2]  # per-trial plants, shared by controllers


def test_smc_design_covers_the_gain_error(pd_regulate):
    study = RobustStudy(
        pd_regulate, PlantUncertainty.relative(0.2, payload_kg=20.0), DisturbanceBounds(0, 0, 0.5), 1
    )
    design = smc_design(study)
    assert 0.0 < design["gain_error"] < 0.95
    assert design["switching_gain"] >= 2 * design["disturbance_accel"] > 0
    assert design["boundary_layer"] / design["lam"] == pytest.approx(
        np.radians(design["guaranteed_error_deg"])
    )
    zero = smc_design(RobustStudy(pd_regulate, *NOMINAL, 1))
    assert zero["gain_error"] == 0.0


def test_smc_damps_the_self_motion(pd_regulate):
    """The SMC's null-space damping is 2 lam unless the scenario gives one; on the nominal
    plant it changes the active torques but not the passive joint's motion, which the
    sliding law alone sets (eq 78: zeta acts in the null space of M_PA)."""
    study = RobustStudy(dataclasses.replace(pd_regulate, duration_s=6.0), *NOMINAL, trials=1)
    design = smc_design(study)
    assert design["null_space_damping"] == pytest.approx(2.0 * design["lam"])
    given = dataclasses.replace(pd_regulate, pd={**pd_regulate.pd, "null_space_damping": 0.3})
    assert smc_design(RobustStudy(given, *NOMINAL, 1))["null_space_damping"] == 0.3
    damped, _, partition = trial_physics(study, "smc", 0, design)
    undamped, _, _ = trial_physics(study, "smc", 0, {**design, "null_space_damping": 0.0})
    passive = partition.passive_indices
    # the passive joint follows the same sliding law either way (its rows see zeta only
    # through M_PA (E - M_PA^+ M_PA) = 0), up to the integration tolerance
    np.testing.assert_allclose(damped.v[:, passive], undamped.v[:, passive], atol=1e-7)
    active = partition.active_indices
    assert not np.allclose(damped.tau[:, active], undamped.tau[:, active])


def test_bad_studies_are_refused(pd_regulate):
    with pytest.raises(ScenarioError):
        RobustStudy(load_scenario("track-ee"), *NOMINAL, trials=1)
    with pytest.raises(InvalidArgumentError):
        RobustStudy(pd_regulate, *NOMINAL, trials=0)
    with pytest.raises(InvalidArgumentError):
        RobustStudy(pd_regulate, *NOMINAL, trials=1, controllers=("pd", "lqr"))


def _row(kind, err, met, settle, peak, chat):
    return {
        "controller": kind,
        "final_error_deg": err,
        "task_met": met,
        "completed": True,
        "settling_time_s": settle,
        "peak_torque_Nm": peak,
        "chattering_Nm_per_s": chat,
    }


def test_summary_statistics_and_files(pd_regulate, tmp_path):
    rows = [
        _row("pd", e, e <= 0.1, s, 10.0 * e, 1.0)
        for e, s in [(0.01, 20.0), (0.05, 25.0), (0.3, None), (0.02, 21.0)]
    ]
    s = controller_summary(rows, "pd")
    assert s["task_met"] == 3 and s["success_rate"] == 0.75
    assert s["final_error_deg"]["median"] == pytest.approx(0.035) and s["final_error_deg"]["max"] == 0.3
    assert s["settling_time_s"]["never"] == 1 and s["settling_time_s"]["max"] == 25.0
    study = RobustStudy(pd_regulate, *NOMINAL, trials=4, controllers=("pd",))
    report = study_report(study, {"design": None, "trials": rows})
    assert "| pd | 3/4 (75 %)" in markdown_table(report)
    paths = write_report(report, tmp_path / "out")
    assert [p.name for p in paths] == ["robust.md", "robust.png", "robust.json"]
    assert paths[1].read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert json.loads(paths[2].read_text())["controllers"]["pd"]["task_met"] == 3


def test_task_controllers_on_the_nominal_plant_reproduce_fsjf_run_task_pd():
    """An ee task (the short line, joint 1 passive): a task-pd trial on a plant identical to
    the nominal model is ``fsjf run --planner task-pd`` bit for bit, and meets every target
    (limits included); task-smc on the same rows meets them too."""
    line = load_scenario(SHORT_LINE)
    study = RobustStudy(line, *NOMINAL, trials=1, controllers=("task-pd", "task-smc"))
    physics, _, _ = trial_physics(study, "task-pd", 0, None)
    reference = run_scenario(line, "task-pd")
    assert reference.summary["task_met"], reference.summary["warnings"]
    assert np.array_equal(physics.t, reference.physics.t)
    assert np.array_equal(physics.q, reference.physics.q) and np.array_equal(physics.v, reference.physics.v)
    result = run_study(study)
    assert result["design"]["gain_error"] == 0.0
    for trial in result["trials"]:
        assert trial["task_met"] and trial["missed"] == [], trial
        assert trial["ee_final_error_m"] <= line.targets["ee_final_position_m"]
        assert trial["ee_path_deviation_m"] <= line.targets["ee_path_deviation_m"]
    report = study_report(study, result)
    assert report["controllers"]["task-smc"]["ee_final_error_m"]["max"] <= 0.01
    assert "[m]" in markdown_table(report)


def test_task_controllers_need_a_plan_scenario(pd_regulate):
    line = load_scenario(SHORT_LINE)
    with pytest.raises(ScenarioError, match="task-pd.*needs kind = plan"):
        RobustStudy(pd_regulate, *NOMINAL, trials=1, controllers=("pd", "task-pd"))
    with pytest.raises(ScenarioError, match="smc needs kind = pd"):
        RobustStudy(line, *NOMINAL, trials=1, controllers=("task-pd", "smc"))
    with pytest.raises(InvalidArgumentError, match="task-lqr"):
        RobustStudy(line, *NOMINAL, trials=1, controllers=("task-lqr",))


def test_joint_rate_guard_names_the_joint_past_one_turn_per_second():
    v = np.zeros(13)
    v[:6] = 50.0  # base rows are not joint rates
    v[6 + 4] = 0.99 * MAX_JOINT_RATE_RAD_S
    assert joint_rate_guard(0.0, None, v) is None
    v[6 + 4] = -1.01 * MAX_JOINT_RATE_RAD_S
    why = joint_rate_guard(0.0, None, v)
    assert why.startswith("joint 5 turns at") and "diverged" in why
