"""The fault-detection study: seeded trials, the same for any executor, judged against the
failure each one drew, and every false alarm counted."""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

import pytest

from fsjf.analysis.executors import run_tasks
from fsjf.errors import InvalidArgumentError
from fsjf.scenarios.studies.fdi_report import markdown_table, study_report
from fsjf.scenarios.studies.fdi_study import FAILURE_KINDS, FdiStudy, run_trial

STUDY = FdiStudy(trials=3, latest_s=6.0, watch_s=1.0, noise_deg=5.73e-5, noise_deg_s=5.73e-4)


def _tasks(study):
    return [(study, kind, i) for kind in ("faulty", "fault-free") for i in range(study.trials)]


@pytest.fixture(scope="module")
def trials():
    return run_tasks(_tasks(STUDY), run_trial, jobs=1)


def _same(a, b):
    return [{k: v for k, v in t.items() if k != "wall_s"} for t in a] == [
        {k: v for k, v in t.items() if k != "wall_s"} for t in b
    ]


@pytest.mark.slow  # the nominal 7 s run and six trials: ~15 s; make test-slow (and .ci/run) runs it
def test_every_drawn_failure_is_found_on_its_joint_as_its_kind(trials):
    faulty = [t for t in trials if t["kind"] == "faulty"]
    assert len(faulty) == 3 and all(t["completed"] for t in faulty)
    for t in faulty:
        assert STUDY.earliest_s <= t["t_fail_s"] <= STUDY.latest_s and t["mode"] in FAILURE_KINDS
        if not t["not_detectable"]:
            assert t["detected"] and t["detected_joint"] == t["joint"] and t["isolated"], t
            assert t["detected_kind"] == FAILURE_KINDS[t["mode"]] and 0.0 < t["delay_s"] <= STUDY.watch_s
    clean = [t for t in trials if t["kind"] == "fault-free"]
    assert len(clean) == 3 and all(t["alarms"] == [] for t in clean)


@pytest.mark.slow  # the same module fixture; make test-slow (and .ci/run) runs it
def test_the_same_trials_on_threads_and_a_report(trials):
    with ThreadPoolExecutor(2) as pool:
        again = run_tasks(_tasks(STUDY), run_trial, executor=pool)
    assert _same(trials, again)
    report = study_report(STUDY, trials)
    assert report["faulty_trials"] == report["fault_free_trials"] == 3 and report["false_alarms"] == 0
    assert report["recovered_task_success"] is None and "not measured" in markdown_table(report)
    seen = [t for t in trials if t["kind"] == "faulty" and not t["not_detectable"]]
    assert report["detection_rate"] == (1.0 if seen else None)


def test_bad_settings_are_refused():
    with pytest.raises(InvalidArgumentError, match="latest_s"):
        FdiStudy(earliest_s=5.0, latest_s=4.0)
    with pytest.raises(InvalidArgumentError, match="mass_uncertainty"):
        FdiStudy(mass_uncertainty=1.0)


def _faulty(trial, **kw):
    out = {
        "kind": "faulty", "trial": trial, "joint": 2, "mode": "locked", "t_fail_s": 5.0, "loss_nm": 200.0,
        "shown_loss_nm": 190.0, "completed": True, "detected": True, "isolated": True, "typed": True,
        "detected_joint": 2, "detected_kind": "locked", "isolation_ratio": 14.0, "coupled": [1], "delay_s": 0.05,
        "level_nm": 20.0, "not_detectable": False, "not_detectable_reason": None, "wall_s": 1.0,
        "shown_smoothed_loss_nm": 150.0, "smoothed_level_nm": 3.0, "detected_channel": "raw",
    }  # fmt: skip
    return out | kw


def test_the_report_lists_wrong_isolations_and_the_losses_not_detectable_with_their_reason():
    """Rates are over the detectable faults; a wrong isolation is listed (the must-show wants none),
    and a loss below its level is listed as not detectable with the decision's reason, not as a
    missed isolation."""
    reason = "a total loss of its command ... would show at most 0.05 N m ..."
    trials = [
        _faulty(0),
        _faulty(1, isolated=False, detected_joint=1, detected_kind="unexplained", typed=False),
        _faulty(2, joint=7, mode="free", loss_nm=1e-4, shown_loss_nm=1e-4, level_nm=0.13, detected=False,
                isolated=False, typed=False, detected_joint=None, detected_kind=None, delay_s=None,
                not_detectable=True, not_detectable_reason=reason, shown_smoothed_loss_nm=5e-5,
                smoothed_level_nm=0.02),
        {"kind": "fault-free", "trial": 0, "alarms": [], "hours": 0.01, "wall_s": 1.0},
    ]  # fmt: skip
    report = study_report(STUDY, trials)
    assert report["detectable"] == 2 and report["detection_rate"] == 1.0 and report["isolation_rate"] == 0.5
    assert [(t["trial"], t["detected_joint"]) for t in report["not_isolated"]] == [(1, 1)]
    (quiet,) = report["not_detectable"]
    assert (quiet["trial"], quiet["not_detectable_reason"]) == (2, reason)
    assert (quiet["shown_smoothed_loss_nm"], quiet["smoothed_level_nm"]) == (5e-5, 0.02)  # both channels
    assert "not isolated to their joint alone: [1]" in markdown_table(report)
