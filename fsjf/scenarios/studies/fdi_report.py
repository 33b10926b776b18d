"""The fault-detection study's report: the table, the delay figure and the files of ``fsjf fdi``."""

from __future__ import annotations

import io
import json
from pathlib import Path

import numpy as np

from fsjf.fileio import write_output_files
from fsjf.scenarios.outputs import FDI_OUTPUT
from fsjf.scenarios.studies.fdi_recovery import recovery_summary
from fsjf.scenarios.studies.fdi_study import FdiStudy


def study_report(study: FdiStudy, trials: list[dict], recoveries: list[dict] = ()) -> dict:
    """The summary of every trial (JSON-ready; ``None`` where undefined, never NaN).

    ``detection_rate``, ``isolation_rate``, ``typed_rate``: over the faulty trials whose loss
    could be seen (the joint not listed as not detectable); ``not_isolated``: those of them not
    isolated to their joint alone (the must-show: none); ``not_detectable``: the others, each
    with its loss, the loss shown through the filter, its level [N m] and the decision's reason;
    ``false_alarms_per_hour`` over the fault-free telemetry; ``delay_s`` median and 95th
    percentile of the detected faults [s]; ``recovered_task_success`` from the ``recoveries``
    (:func:`fsjf.scenarios.studies.fdi_recovery.recovery_summary`; ``None`` without them).
    """
    faulty = [t for t in trials if t["kind"] == "faulty"]
    clean = [t for t in trials if t["kind"] == "fault-free"]
    seen = [t for t in faulty if not t["not_detectable"]]
    delays = np.array([t["delay_s"] for t in seen if t["detected"]], float)
    hours = sum(t["hours"] for t in clean)
    alarms = sum(len(t["alarms"]) for t in clean)

    def rate(key):
        return None if not seen else sum(bool(t[key]) for t in seen) / len(seen)

    return {
        "study": study.as_dict(),
        "faulty_trials": len(faulty), "fault_free_trials": len(clean), "detectable": len(seen),
        "incomplete_trials": [t["trial"] for t in faulty if not t["completed"]],
        "detection_rate": rate("detected"), "isolation_rate": rate("isolated"), "typed_rate": rate("typed"),
        "false_alarms": alarms, "fault_free_hours": hours,
        "false_alarms_per_hour": None if hours == 0.0 else alarms / hours,
        "delay_s": {
            "median": None if not delays.size else float(np.median(delays)),
            "p95": None if not delays.size else float(np.percentile(delays, 95)),
        },
        "not_isolated": [
            {k: t[k] for k in ("trial", "joint", "mode", "detected_joint", "detected_kind", "coupled", "shown_loss_nm", "level_nm", "shown_smoothed_loss_nm", "smoothed_level_nm")}
            for t in seen if not t["isolated"]
        ],
        "not_detectable": [
            {k: t[k] for k in ("trial", "joint", "mode", "loss_nm", "shown_loss_nm", "level_nm", "shown_smoothed_loss_nm", "smoothed_level_nm", "not_detectable_reason")}
            for t in faulty if t["not_detectable"]
        ],
        "recovered_task_success": recovery_summary(list(recoveries)),
        "recoveries": list(recoveries),
        "trials": trials,
    }  # fmt: skip


def _pct(x) -> str:
    return "-" if x is None else f"{100.0 * x:.1f} %"


def _recovered(success: dict | None) -> str:
    if not success:
        return "not measured (--recover N)"
    detected, oracle = success["detected recovery"], success["oracle recovery"]
    failed = f"; trials that failed: {success['failed']}" if success.get("failed") else ""
    return (
        f"ee target {detected['ee_target_met']} of {success['trials']} (oracle {oracle['ee_target_met']}, "
        f"none {success['no recovery']['ee_target_met']}); every target {detected['task_met']}{failed}"
    )


def markdown_table(report: dict) -> str:
    s, d = report["study"], report["delay_s"]
    fmt = lambda x: "-" if x is None else f"{x:.3g}"  # noqa: E731
    lines = [
        f"fault detection on {s['scenario']}: {report['faulty_trials']} faulty and {report['fault_free_trials']} "
        f"fault-free trials, seed {s['seed']}; noise {s['noise_deg']:g} deg, {s['noise_deg_s']:g} deg/s; "
        f"mass uncertainty {s['mass_uncertainty']:g}; K_O {s['gain_per_s']:g} /s, smoothing K_S "
        f"{s.get('smoothing_per_s', 0.0):g} /s, level {s['factor']:g} x max + "
        f"{s['floor_nm']:g} N m, persistence {s['persistence_s']:g} s",
        "",
        "| detected | isolated | typed | false alarms / h | delay median [s] | delay p95 [s] | not detectable | recovered task |",
        "|---:|---:|---:|---:|---:|---:|---:|---|",
        f"| {_pct(report['detection_rate'])} | {_pct(report['isolation_rate'])} | {_pct(report['typed_rate'])} "
        f"| {fmt(report['false_alarms_per_hour'])} | {fmt(d['median'])} | {fmt(d['p95'])} "
        f"| {len(report['not_detectable'])} of {report['faulty_trials']} | {_recovered(report['recovered_task_success'])} |",
        "",
        "Rates over the faulty trials whose loss could be seen; a joint whose total loss could not show above its "
        "level is not detectable (listed in fdi.json with its loss, the loss shown, its level and the reason).",
        f"Detectable faults not isolated to their joint alone: "
        f"{[t['trial'] for t in report['not_isolated']] or 'none'}.",
        f"Faulty trials whose run stopped at its wall-time budget (judged on the samples they have): "
        f"{report['incomplete_trials'] or 'none'}.",
    ]
    return "\n".join(lines) + "\n"


def delay_png(report: dict) -> bytes:
    """A histogram of the detection delays [s]."""
    from matplotlib.figure import Figure

    delays = [t["delay_s"] for t in report["trials"] if t["kind"] == "faulty" and t["detected"]]
    fig = Figure(figsize=(7.0, 3.6), dpi=100, layout="constrained")
    ax = fig.subplots()
    ax.hist(delays or [0.0], bins=30, color="tab:blue")
    ax.set_xlabel("detection delay after the failure [s]")
    ax.set_ylabel("faulty trials")
    ax.set_title(f"fsjf fdi: {len(delays)} detected of {report['faulty_trials']} faulty trials")
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


def write_report(report: dict, out_dir: str | Path) -> list[Path]:
    files = {
        "fdi.json": json.dumps(report, indent=2, allow_nan=False) + "\n",
        "fdi.md": markdown_table(report),
        "fdi.png": delay_png(report),
    }
    return write_output_files(out_dir, files, FDI_OUTPUT)


__all__ = ["delay_png", "markdown_table", "study_report", "write_report"]
