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
from fsjf.scenarios.joint_inputs import passive_targets_si
from fsjf.scenarios.runner import run_scenario
from fsjf.scenarios.spec import load_scenario
from fsjf.scenarios.studies.robust import (
    BANDWIDTH,
    MAX_JOINT_RATE_RAD_S,
    SELF_MOTION_RATE_RAD_S,
    RobustStudy,
    joint_rate_guard,
    nominal_bound_deg,
    run_study,
    smc_design,
    trial_physics,
)
from fsjf.scenarios.studies.robust_report import (
    bound_warnings,
    controller_summary,
    error_plot,
    markdown_table,
    study_conditions,
    study_report,
    write_report,
)
from fsjf.scenarios.studies.robust_task import disturbance_reach
from fsjf.sim.disturbance import DisturbanceBounds, draw_disturbance

NOMINAL = (PlantUncertainty(), DisturbanceBounds())
LIGHT = {"base_mass_kg": 100.0, "base_inertia_kg_m2": np.diag([100.0, 100.0, 100.0])}
SHORT_LINE = Path(__file__).parents[1] / "data" / "track-ee-short-line.toml"


@pytest.fixture(scope="module")
def pd_regulate():
    return load_scenario("pd-regulate")


@pytest.fixture(scope="module")
def pd_exact_run(pd_regulate):
    """``fsjf run pd-regulate --planner exact``: the closed-form settling time smc is judged by."""
    return run_scenario(pd_regulate, "exact")


def test_nominal_plant_reproduces_fsjf_run_bit_for_bit(pd_regulate):
    """On 4 s of pd-regulate (the same code path as the full 40 s, a tenth of the samples)."""
    short = dataclasses.replace(pd_regulate, duration_s=4.0)
    study = RobustStudy(short, *NOMINAL, trials=1)
    physics, plant, _ = trial_physics(study, "pd", 0, None)
    reference = run_scenario(short, "exact").physics
    assert plant.model is not None
    assert np.array_equal(physics.t, reference.t)
    assert np.array_equal(physics.q, reference.q) and np.array_equal(physics.v, reference.v)


def test_smc_meets_pd_regulate_like_pd_without_uncertainty(pd_regulate, pd_exact_run):
    study = RobustStudy(pd_regulate, *NOMINAL, trials=1)
    trials = run_study(study)["trials"]
    assert [t["controller"] for t in trials] == ["pd", "smc"]
    for t in trials:
        assert t["task_met"] and t["final_error_deg"] <= 0.1
        assert 0 < t["settling_time_s"] < pd_regulate.duration_s
    # pd's settling time is that of the closed form of e'' + K_D e' + K_P e = 0 (fsjf run's check)
    closed = pd_exact_run.summary["pd"]["closed_form_settling_time_s"][0]
    assert trials[0]["settling_time_s"] == pytest.approx(closed, abs=1.0 / 30 + 1e-9)


def test_trials_are_identical_for_any_job_count(pd_regulate):
    short = dataclasses.replace(pd_regulate, duration_s=0.5)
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
        np.radians(design["nominal_boundary_layer_error_deg"])
    )
    assert not design["band_covered"]  # D does not bound the model's error in C_PA: no claim
    zero = smc_design(RobustStudy(pd_regulate, *NOMINAL, 1))
    assert zero["gain_error"] == 0.0 and zero["band_covered"]
    assert np.radians(zero["nominal_boundary_layer_error_deg"]) <= 0.5 * study.band_rad * (1 + 1e-12)


def test_smc_design_covers_the_band_on_the_light_base(pd_regulate):
    """Light base, 0.5 N m: lambda is raised (from kd/2 = 0.25) so that phi/lambda <= band/2
    with the switching slope K/((1 - eps) phi) within the bandwidth, and the null-space
    damping keeps the wrist's self-motion below SELF_MOTION_RATE_RAD_S; the band is reached
    by the settling bound, within the scenario's 40 s."""
    study = RobustStudy(pd_regulate, PlantUncertainty(), DisturbanceBounds(0.5, 0.5, 0.5), 1, base=LIGHT)
    design = smc_design(study)
    lam, phi, band = design["lam"], design["boundary_layer"], study.band_rad
    assert design["band_covered"] and lam > 0.25 and design["k"] * lam == pytest.approx(0.25**2)
    assert design["settling_bound_s"] <= pd_regulate.duration_s
    assert phi / lam <= 0.5 * band * (1 + 1e-12)
    assert np.radians(design["nominal_boundary_layer_error_deg"]) <= 0.5 * band * (1 + 1e-12)
    assert design["switching_gain"] / ((1 - design["gain_error"]) * phi) <= BANDWIDTH * (1 + 1e-12)
    assert design["self_motion_accel"] > 9.0  # the wrist roll: 0.053 kg m^2, 0.5 N m
    assert design["null_space_damping"] == pytest.approx(design["self_motion_accel"] / SELF_MOTION_RATE_RAD_S)
    assert design["self_motion_rate_bound_rad_s"] == pytest.approx(SELF_MOTION_RATE_RAD_S)
    assert design["design_states"] > 1  # q0 and the nominal closed loop's samples


@pytest.mark.slow  # a disturbed 8 s light-base trial and its design: ~8 s; make test-slow (and .ci/run)
def test_smc_design_bounds_hold_along_a_trial(pd_regulate):
    """On a nominal-model trial under the disturbance, light base: the passive and active joint
    accelerations the disturbance causes stay within disturbance_accel and self_motion_accel
    (sampled along the nominal closed loop, checked along the disturbed run), the wrist turns
    within self_motion_rate_bound_rad_s, and s within the reaching bound of settling_bound."""
    short = dataclasses.replace(pd_regulate, duration_s=8.0)
    study = RobustStudy(short, PlantUncertainty(), DisturbanceBounds(0.5, 0.5, 0.5), 2, seed=1, base=LIGHT)
    design = smc_design(study)
    physics, plant, partition = trial_physics(study, "smc", 1, design)  # trial 1: 6.3 rad/s before
    assert physics.success
    disturbance = draw_disturbance(plant, study.disturbance, study.trial_rngs(1)[1])
    passive, active = partition.passive_indices, partition.active_indices
    caused = []
    for t, q, v in zip(physics.t[::3], physics.q[::3], physics.v[::3], strict=True):
        accel = disturbance_reach(plant, study.disturbance, q)[1] @ disturbance(t, q, v)
        caused.append((np.abs(accel[passive]).max(), np.abs(accel[active]).max()))
    caused = np.array(caused)
    assert caused[:, 0].max() <= design["disturbance_accel"]
    assert caused[:, 1].max() <= design["self_motion_accel"]
    assert np.abs(physics.v[:, -1]).max() <= design["self_motion_rate_bound_rad_s"]
    target = passive_targets_si(plant, short)[0]
    e = target - physics.q[:, [plant.q_index(j) for j in partition.passive]][:, 0]
    s = -physics.v[:, passive[0]] + design["lam"] * e
    # the reaching bound of the settling time: |s(t)| <= (s0 + eta/k) exp(-k t) - eta/k, or phi
    c = (design["switching_gain"] - design["disturbance_accel"]) / design["k"]
    sigma = (abs(s[0]) + c) * np.exp(-design["k"] * physics.t) - c
    assert np.all(np.abs(s) <= np.maximum(sigma, design["boundary_layer"]) * (1 + 1e-6))
    assert np.abs(s[-1]) < 0.5 * abs(s[0])  # and it did move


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


# slow: a task-pd run, its trial and a two-controller study; the bit-for-bit nominal-plant check
# runs cheaply for pd in test_nominal_plant_reproduces_fsjf_run_bit_for_bit
@pytest.mark.slow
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


def _smc_rows(errors_completed):
    return [_row("smc", e, e <= 0.1, None, 1.0, 1.0) | {"completed": c} for e, c in errors_completed]


#: An smc design as smc_design returns it (numbers of the seed-3, 50 kg study), phi/lambda 0.05 deg.
DESIGN = {
    "lam": 0.25,
    "k": 0.25,
    "boundary_layer": 2.181661564992912e-4,
    "gain_error": 0.37,
    "switching_gain": 1e-4,
    "disturbance_accel": 0.0,
    "bandwidth_per_s": 25.0,
    "nominal_boundary_layer_error_deg": 0.05,
    "null_space_damping": 0.5,
}


def test_trials_outside_the_nominal_bound_are_counted_and_warned(pd_regulate, tmp_path):
    """Only completed smc trials count; the bound itself is inside; pd has no bound of its own."""
    smc = _smc_rows([(0.01, True), (0.2, True), (0.06, True), (5.0, False), (0.05, True), (0.049, True)])
    pd = [_row("pd", 0.3, False, None, 1.0, 1.0)] * 6
    study = RobustStudy(pd_regulate, *NOMINAL, trials=6, controllers=("pd", "smc"))
    report = study_report(study, {"design": DESIGN, "trials": pd + smc})
    saved = json.loads(write_report(report, tmp_path / "out")[2].read_text())
    bound = saved["smc_design"]["nominal_boundary_layer_error_deg"]
    independent = sum(
        t["completed"] and t["final_error_deg"] > bound
        for t in saved["trial_results"]
        if t["controller"] == "smc"
    )
    assert independent == 2
    assert saved["controllers"]["smc"]["trials_outside_nominal_bound"] == independent
    assert "trials_outside_nominal_bound" not in saved["controllers"]["pd"]
    assert "not a guarantee" in saved["smc_design"]["nominal_boundary_layer_error_meaning"]
    [warning] = bound_warnings(saved)
    assert warning.startswith("smc: 2 of 5 completed trials") and "0.05 deg" in warning
    md = markdown_table(saved)
    assert f"**Warning:** {warning}" in md and "2 of 5 completed trials end outside it" in md
    inside = study_report(study, {"design": DESIGN, "trials": pd + _smc_rows([(0.01, True)] * 6)})
    assert inside["controllers"]["smc"]["trials_outside_nominal_bound"] == 0
    assert bound_warnings(inside) == [] and "Warning" not in markdown_table(inside)


@pytest.mark.slow  # a study of closed-loop runs: ~8 s; make test-slow (and .ci/run) runs it
def test_the_nominal_bound_is_no_guarantee(pd_regulate, tmp_path):
    """The issue's counterexample (seed 3, 20 % uncertainty, 50 kg payload, Table 2 base):
    trial 0 of smc ends outside phi/lambda though it completed, so the design's phi/lambda is
    no guarantee and robust.json must not call it one; the count in the summary is the count
    of the per-trial final errors above it."""
    study = RobustStudy(
        pd_regulate,
        PlantUncertainty.relative(0.2, payload_kg=50.0),
        DisturbanceBounds(),
        trials=2,
        seed=3,
        controllers=("smc",),
    )
    report = study_report(study, run_study(study))
    saved = json.loads(write_report(report, tmp_path / "out")[2].read_text())
    bound = saved["smc_design"]["nominal_boundary_layer_error_deg"]
    design = saved["smc_design"]
    assert bound == pytest.approx(np.degrees(design["boundary_layer"] / design["lam"]))  # phi/lambda
    outside = [t for t in saved["trial_results"] if t["completed"] and t["final_error_deg"] > bound]
    assert len(outside) >= 1
    assert saved["controllers"]["smc"]["trials_outside_nominal_bound"] == len(outside)
    assert "guarantee" not in " ".join(saved["smc_design"]).lower()  # no key claims a guarantee
    assert len(bound_warnings(saved)) == 1


def test_conditions_are_stated_alike_in_markdown_and_figure(pd_regulate):
    """robust.md and robust.png's title state the conditions in the same words, and the words
    carry the study's values (mass uncertainty, payload, disturbance, base, trials, seed)."""
    study = RobustStudy(
        pd_regulate,
        PlantUncertainty.relative(0.3, payload_kg=12.5),
        DisturbanceBounds(base_force_N=0.7, base_torque_Nm=0.4, joint_torque_Nm=0.2),
        trials=6,
        seed=11,
        controllers=("pd", "smc"),
        base={"base_mass_kg": 250.0, "base_inertia_kg_m2": np.diag([90.0, 80.0, 70.0])},
    )
    rows = [_row("pd", 0.3, False, None, 1.0, 1.0)] * 6 + _smc_rows([(0.01, True)] * 6)
    report = study_report(study, {"design": DESIGN, "trials": rows})
    conditions = study_conditions(report)
    text = " ".join(conditions)
    for stated in (
        "controllers pd, smc",
        "6 per controller, seed 11",
        "mass uncertainty 0.3",
        "payload 12.5 kg",
        "base force 0.7 N, base moment 0.4 N m, joint torques 0.2 N m",
        "m_0 250 kg, I_0 diag(90, 80, 70) kg m^2 (--base override)",
    ):
        assert stated in text, stated
    md = markdown_table(report)
    assert all(line in md for line in conditions)
    assert error_plot(report).get_suptitle().split() == text.split()
    nominal = study_report(RobustStudy(pd_regulate, *NOMINAL, trials=6), {"design": DESIGN, "trials": rows})
    assert "Disturbance: none" in markdown_table(nominal) and "mass uncertainty 0 " in markdown_table(nominal)
    assert "m_0 1e+06 kg" in markdown_table(nominal)  # the robot's own (Table 2) base


def test_an_older_robust_json_still_reads(pd_regulate):
    """A robust.json written before the rename (guaranteed_error_deg, no version, base or count)."""
    study = RobustStudy(pd_regulate, *NOMINAL, trials=1)
    report = study_report(
        study, {"design": DESIGN, "trials": _smc_rows([(0.2, True)]) + [_row("pd", 0.3, False, None, 1, 1)]}
    )
    old = {k: v for k, v in report.items() if k not in ("fsjf_version", "nominal_base")}
    old["smc_design"] = {k: v for k, v in DESIGN.items() if k != "nominal_boundary_layer_error_deg"}
    old["smc_design"]["guaranteed_error_deg"] = 0.05
    old["controllers"] = {
        k: {n: x for n, x in s.items() if n != "trials_outside_nominal_bound"}
        for k, s in report["controllers"].items()
    }
    assert nominal_bound_deg(old["smc_design"]) == 0.05
    md = markdown_table(old)
    assert "fsjf unknown" in md and "(not recorded)" in md and "Warning" not in md
    assert error_plot(old).get_suptitle()
