"""The study's recovery trials: the same failure as the detection trial, handed to the event
scenario runner with the study's detection settings, and counted per recovery."""

from __future__ import annotations

import pytest

from fsjf.scenarios.studies import fdi_recovery
from fsjf.scenarios.studies.fdi_report import markdown_table, study_report
from fsjf.scenarios.studies.fdi_study import FdiStudy, run_trial

STUDY = FdiStudy(trials=2, latest_s=6.0, watch_s=1.0, noise_deg=5.73e-5, noise_deg_s=5.73e-4)


def _row(run, error, met=False, at=None):
    return {"run": run, "ee_final_error_m": error, "task_met": met, "replan_at_s": at, "peak_torque_Nm": 1.0}


@pytest.mark.slow  # the nominal 7 s run and one detection trial: ~10 s; make test-slow (and .ci/run)
def test_a_recovery_trial_runs_the_detection_trials_failure(monkeypatch):
    """The event handed to the runner is the detection trial's joint, kind and time; the
    scenario's own event (joint 3 at 12 s) is dropped; [detect] carries the study's noise,
    model error and rule.  The runner is a stand-in that records what it got."""
    seen = {}

    class Run:
        summary = {
            "completed": True,
            "detection": {"detected": True, "delay_s": 0.2, "isolation_correct": True},
            "comparison": [
                _row("oracle recovery", 1e-5, at=3.0),
                _row("detected recovery", 0.02, at=3.2),
                _row("no recovery", 4.0),
            ],
        }

    def fake_run(scenario, **kwargs):
        seen.update(scenario=scenario, **kwargs)
        return Run()

    monkeypatch.setattr(fdi_recovery, "run_scenario", fake_run)
    record = fdi_recovery.recovery_trial((STUDY, 1))
    detection = run_trial((STUDY, "faulty", 1))
    assert seen["events"] == [
        {"t_s": detection["t_fail_s"], "joint": detection["joint"], "becomes": detection["mode"]}
    ]
    assert (record["joint"], record["mode"], record["t_fail_s"]) == (
        detection["joint"],
        detection["mode"],
        detection["t_fail_s"],
    )
    assert seen["scenario"].events == () and seen["scenario"].name == STUDY.scenario
    detect = seen["detect"]
    assert (detect["noise_deg_s"], detect["noise_deg"], detect["watch_s"]) == (5.73e-4, 5.73e-5, 1.0)
    assert detect["smoothing_per_s"] == STUDY.smoothing_per_s and detect["factor"] == STUDY.factor
    runs = record["runs"]
    assert record["ee_tolerance_m"] == 0.01  # fail-during-track's ee_final_position_m
    assert [runs[k]["ee_target_met"] for k in ("oracle recovery", "detected recovery", "no recovery")] == [
        True,
        False,
        False,
    ]


def test_the_summary_counts_each_recovery_and_the_table_says_it():
    def record(oracle, detected, none):
        runs = {
            "oracle recovery": {"task_met": False, "ee_target_met": oracle},
            "detected recovery": {"task_met": detected, "ee_target_met": detected},
            "no recovery": {"task_met": False, "ee_target_met": none},
        }
        return {"detected": True, "runs": runs}

    summary = fdi_recovery.recovery_summary([record(True, True, False), record(True, False, False)])
    assert summary["trials"] == 2 and summary["detected"] == 2
    assert summary["oracle recovery"] == {"task_met": 0, "ee_target_met": 2}
    assert summary["detected recovery"] == {"task_met": 1, "ee_target_met": 1}
    assert summary["no recovery"]["ee_target_met"] == 0
    assert fdi_recovery.recovery_summary([]) is None
    report = study_report(STUDY, [], [record(True, True, False)])
    assert "ee target 1 of 1 (oracle 1, none 0); every target 1" in markdown_table(report)
    assert "not measured (--recover N)" in markdown_table(study_report(STUDY, []))
