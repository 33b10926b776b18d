"""The recovered task of the fault-detection study (``fsjf fdi --recover N``).

A detection trial (:mod:`fsjf.scenarios.studies.fdi_study`) watches its failure for
``watch_s`` and stops: it does not re-plan.  A recovery trial takes the same failure (the
same joint, kind and time, drawn by :func:`~fsjf.scenarios.studies.fdi_study.draw_trial`) and
runs the whole task with it as an event scenario with detection in the loop
(:func:`fsjf.scenarios.runner.run_scenario` with ``events`` and ``detect``; the scenario's own
events are dropped), so the three recoveries are judged side by side
(:mod:`fsjf.scenarios.events.event_task`): oracle (re-planned at the failure), detected
(re-planned at the detection, under the failure set the observer isolated) and none.

The detection's noise and observer model are the study's settings, drawn from the trial's
noise seed through ``[detect]``'s own rule (its ``seed``), so they are other draws than the
detection trial's: the same distribution, not the same numbers.

Success is read two ways, both under the physics: ``task_met`` (every target of the
scenario, as ``fsjf run`` judges it) and ``ee_target_met`` (the ee within the scenario's
``ee_final_position_m`` of its target at the end).  On fail-during-track the task's
orientation and path targets cannot all be held once a second joint is free (the oracle run
misses them too), so the ee target is the one that says whether the recovery worked.
A re-plan costs tens of seconds, twice per trial; that is why ``N`` is separate.
"""

from __future__ import annotations

import dataclasses
import time

from fsjf.scenarios.events.detect_spec import DETECT_KEYS
from fsjf.scenarios.runner import run_scenario
from fsjf.scenarios.spec import load_scenario
from fsjf.scenarios.studies.fdi_study import draw_trial, nominal
from fsjf.scenarios.targets import target_tolerance


def recovery_trial(task: tuple) -> dict:
    """Recovery trial ``(study, index)``: faulty trial ``index``'s failure, run to the task's
    end with the oracle, detected and no recovery (module docstring).  JSON-ready record:
    the failure, the detection, per run the ee error [m] and the verdicts, and the run's
    ``completed``, ``message`` and ``warnings`` (why a re-plan or its execution fell short)."""
    study, index = task
    start = time.perf_counter()
    robot, _, believed, _, _, _ = nominal(study)
    noise_seed, _, (joint, mode, t_f) = draw_trial(study, "faulty", index, robot, believed)
    scenario = dataclasses.replace(load_scenario(study.scenario), events=())
    # the [detect] keys the study has (the same names), seeded by the trial's noise seed
    detect = {key: getattr(study, key) for key in DETECT_KEYS if hasattr(study, key)} | {"seed": noise_seed}
    run = run_scenario(scenario, events=[{"t_s": t_f, "joint": joint, "becomes": mode}], detect=detect)
    summary = run.summary
    has_ee = any(row["ee_final_error_m"] is not None for row in summary.get("comparison", []))
    tolerance = target_tolerance(scenario, "ee_final_position_m") if has_ee else None
    rows = {}
    for row in summary.get("comparison", []):
        error = row["ee_final_error_m"]
        rows[row["run"]] = {
            "task_met": bool(row["task_met"]),
            "ee_final_error_m": error,
            "ee_target_met": None if error is None or tolerance is None else bool(error <= tolerance),
            "replan_at_s": row["replan_at_s"],
        }
    detection = summary.get("detection") or {}
    return {
        "trial": index, "joint": joint, "mode": mode, "t_fail_s": t_f,
        "detected": bool(detection.get("detected")), "delay_s": detection.get("delay_s"),
        "isolation_correct": detection.get("isolation_correct"), "runs": rows,
        "ee_tolerance_m": tolerance, "completed": bool(summary.get("completed", True)),
        "message": summary.get("message"), "warnings": list(summary.get("warnings", [])),
        "wall_s": time.perf_counter() - start,
    }  # fmt: skip


def failed_recovery(task: tuple, exc: BaseException) -> dict:
    """The record of recovery trial ``task`` = ``(study, index)`` that raised ``exc`` (or whose
    worker died): counted, not met, with the error (``run_tasks``' ``on_error``)."""
    return {"trial": task[1], "error": f"{type(exc).__name__}: {exc}", "detected": False, "runs": {}}


def recovery_summary(records: list[dict]) -> dict | None:
    """Per run (``oracle recovery``, ``detected recovery``, ``no recovery``): how many of the
    recovery trials met the task and the ee target; ``failed``: the trials that raised (their
    errors are in their records, and they count as not met); ``None`` without recovery trials."""
    if not records:
        return None
    names = ("oracle recovery", "detected recovery", "no recovery")
    out = {
        "trials": len(records),
        "detected": sum(r["detected"] for r in records),
        "failed": [r["trial"] for r in records if "error" in r],
    }
    for name in names:
        runs = [r["runs"].get(name) for r in records]
        out[name] = {
            "task_met": sum(bool(x and x["task_met"]) for x in runs),
            "ee_target_met": sum(bool(x and x["ee_target_met"]) for x in runs),
        }
    out["meaning"] = (
        "faulty trials 0..N-1 run to the task's end as event scenarios with detection in the loop; "
        "ee_target_met: the ee within the scenario's ee_final_position_m of its target at the end"
    )
    return out


__all__ = ["failed_recovery", "recovery_summary", "recovery_trial"]
