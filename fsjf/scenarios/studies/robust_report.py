"""The report of a robustness study (:mod:`fsjf.scenarios.studies.robust`): per-controller
statistics, ``robust.json``, ``robust.md`` (a markdown table) and ``robust.png`` (box plot
of the final errors per controller), written atomically as one directory."""

from __future__ import annotations

import dataclasses
import io
import json
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from fsjf.fileio import write_output_files
from fsjf.scenarios.outputs import ROBUST_OUTPUT
from fsjf.scenarios.studies.robust import RobustStudy


def _stats(values) -> dict:
    """median, 95th percentile and max of ``values`` (None entries dropped; all None -> None)."""
    x = np.array([v for v in values if v is not None], dtype=float)
    if x.size == 0:
        return {"median": None, "p95": None, "max": None}
    return {"median": float(np.median(x)), "p95": float(np.percentile(x, 95)), "max": float(x.max())}


def controller_summary(trials: list[dict], kind: str) -> dict:
    """Success rate and distributions of the trials of controller ``kind``."""
    rows = [t for t in trials if t["controller"] == kind]
    met = sum(t["task_met"] for t in rows)
    settle = [t["settling_time_s"] for t in rows]
    return {
        "trials": len(rows),
        "task_met": met,
        "success_rate": met / len(rows) if rows else None,
        "completed": sum(t["completed"] for t in rows),
        "final_error_deg": _stats(t["final_error_deg"] for t in rows),
        "settling_time_s": {**_stats(settle), "never": sum(s is None for s in settle)},
        "peak_torque_Nm": _stats(t["peak_torque_Nm"] for t in rows),
        "chattering_Nm_per_s": _stats(t["chattering_Nm_per_s"] for t in rows),
        **(
            {
                "ee_final_error_m": _stats(t["ee_final_error_m"] for t in rows),
                "ee_path_deviation_m": _stats(t["ee_path_deviation_m"] for t in rows),
                "missed": {
                    n: sum(n in t["missed"] for t in rows)
                    for n in sorted({m for t in rows for m in t["missed"]})
                },
            }
            if rows and "ee_final_error_m" in rows[0]
            else {}
        ),
    }


def study_report(study: RobustStudy, result: dict) -> dict:
    """The content of ``robust.json``: the study's settings, the SMC design, per-controller
    summaries and every trial."""
    sc = study.scenario
    return {
        "scenario": sc.name,
        "kind": sc.kind,
        "settle_band_deg": sc.pd.get("settle_band_deg"),
        "passive_target_deg": list((sc.pd if sc.kind == "pd" else sc.plan).get("passive_target_deg", [])),
        "targets": dict(sc.targets),
        "duration_s": sc.duration_s,
        "base": None if study.base is None else {k: np.asarray(v).tolist() for k, v in study.base.items()},
        "robot": study.robot_path or "ssrms",
        "trials": study.trials,
        "seed": study.seed,
        "uncertainty": dataclasses.asdict(study.uncertainty),
        "disturbance": dataclasses.asdict(study.disturbance),
        "task_met_meaning": "completed, and every passive joint ends within settle_band_deg of its target"
        if sc.kind == "pd"
        else "completed, and every [targets] entry and the joint limits met under the plant (as fsjf run)",
        "chattering_meaning": "total variation of the active torques per second over the 30 Hz samples [N m/s]",
        "smc_design": result["design"],
        "controllers": {kind: controller_summary(result["trials"], kind) for kind in study.controllers},
        "trial_results": result["trials"],
    }


def _fmt(x, spec=".3g") -> str:
    return "-" if x is None else format(x, spec)


def markdown_table(report: dict) -> str:
    """One row per controller: success rate, final error, settling time, peak torque, chattering."""
    key, unit = _error_key(report)
    judged = (
        f"band {report['settle_band_deg']} deg"
        if key == "final_error_deg"
        else f"targets {report['targets']}"
    )
    lines = [
        f"Scenario {report['scenario']}: {report['trials']} trials, seed {report['seed']}, {judged}",
        "",
        f"| controller | success | final error median / p95 / max [{unit}] | settling median / max [s] "
        "(never) | peak torque median / max [N m] | chattering median / max [N m/s] |",
        "|---|---|---|---|---|---|",
    ]
    for kind, s in report["controllers"].items():
        e, t, p, c = s[key], s["settling_time_s"], s["peak_torque_Nm"], s["chattering_Nm_per_s"]
        lines.append(
            f"| {kind} | {s['task_met']}/{s['trials']} ({100 * s['success_rate']:.0f} %) | "
            f"{_fmt(e['median'])} / {_fmt(e['p95'])} / {_fmt(e['max'])} | "
            f"{_fmt(t['median'])} / {_fmt(t['max'])} ({t['never']}) | "
            f"{_fmt(p['median'])} / {_fmt(p['max'])} | {_fmt(c['median'])} / {_fmt(c['max'])} |"
        )
    return "\n".join(lines) + "\n"


def _error_key(report: dict) -> tuple[str, str]:
    """The final error a report shows: the passive error [deg] (kind pd) or the ee's [m]."""
    return ("ee_final_error_m", "m") if report.get("kind") == "plan" else ("final_error_deg", "deg")


def error_figure(report: dict) -> bytes:
    """PNG: box plot of the final passive errors [deg] per controller, log scale, with the band."""
    fig = Figure(figsize=(6.4, 4.2), dpi=100, layout="constrained")
    ax = fig.add_subplot()
    kinds = list(report["controllers"])
    key, _ = _error_key(report)
    data = [[max(t[key], 1e-15) for t in report["trial_results"] if t["controller"] == k] for k in kinds]
    ax.boxplot(data, tick_labels=kinds, whis=(0, 100))
    if key == "final_error_deg":
        ax.axhline(report["settle_band_deg"], color="black", linestyle=":", label="settle band (target)")
    else:
        ax.axhline(report["targets"].get("ee_final_position_m", 0.01), color="black", linestyle=":",
                   label="ee final position tolerance (target)")  # fmt: skip
    ax.set_yscale("log")
    ax.set_xlabel("controller (designed on the nominal model)")
    ax.set_ylabel(
        "final passive error |theta_d - theta_P| [deg]"
        if key == "final_error_deg"
        else "final ee error |p_d - p_ee| [m]"
    )
    rates = ", ".join(f"{k} {100 * report['controllers'][k]['success_rate']:.0f} %" for k in kinds)
    ax.set_title(f"{report['scenario']}: {report['trials']} perturbed plants (success {rates})")
    ax.legend(loc="best")
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png")
    return buffer.getvalue()


def write_report(report: dict, out_dir: str | Path) -> list[Path]:
    """``robust.md``, ``robust.png`` and ``robust.json`` in ``out_dir`` (all or nothing; files there that
    fsjf did not write are kept: :func:`fsjf.fileio.output_directory`)."""
    files = {
        "robust.md": markdown_table(report),
        "robust.png": error_figure(report),
        "robust.json": json.dumps(report, indent=2, allow_nan=False) + "\n",
    }
    return write_output_files(out_dir, files, ROBUST_OUTPUT)


__all__ = ["controller_summary", "error_figure", "markdown_table", "study_report", "write_report"]
