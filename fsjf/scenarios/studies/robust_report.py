"""The report of a robustness study (:mod:`fsjf.scenarios.studies.robust`): per-controller
statistics, ``robust.json``, ``robust.md`` (a markdown table) and ``robust.png`` (box plot
of the final errors per controller), written atomically as one directory.

``robust.md`` (which ``fsjf robust`` prints), and ``robust.png``'s title state what was
perturbed and how the study ran, in the words of one function, :func:`study_conditions`,
read from the report itself (so an older ``robust.json`` gives them too).
"""

from __future__ import annotations

import dataclasses
import io
import json
import textwrap
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from fsjf.fileio import write_output_files
from fsjf.robot.summary import fsjf_version
from fsjf.scenarios.outputs import ROBUST_OUTPUT
from fsjf.scenarios.spec import passive_target_of
from fsjf.scenarios.studies.robust import NOMINAL_BOUND_MEANING, RobustStudy, nominal_bound_deg


def _stats(values) -> dict:
    """median, 95th percentile and max of ``values`` (None entries dropped; all None -> None)."""
    x = np.array([v for v in values if v is not None], dtype=float)
    if x.size == 0:
        return {"median": None, "p95": None, "max": None}
    return {"median": float(np.median(x)), "p95": float(np.percentile(x, 95)), "max": float(x.max())}


def trials_outside_bound(rows: list[dict], bound_deg: float) -> int:
    """How many completed trials of ``rows`` end with a final passive error [deg] above ``bound_deg``."""
    return sum(
        1
        for t in rows
        if t["completed"] and t["final_error_deg"] is not None and t["final_error_deg"] > bound_deg
    )


def controller_summary(trials: list[dict], kind: str, nominal_bound: float | None = None) -> dict:
    """Success rate and distributions of the trials of controller ``kind``; with
    ``nominal_bound`` (the SMC's phi/lambda [deg]) also ``trials_outside_nominal_bound``,
    the completed trials that end beyond it."""
    rows = [t for t in trials if t["controller"] == kind]
    met = sum(t["task_met"] for t in rows)
    settle = [t["settling_time_s"] for t in rows]
    bound = (
        {}
        if nominal_bound is None
        else {"trials_outside_nominal_bound": trials_outside_bound(rows, nominal_bound)}
    )
    return {
        "trials": len(rows),
        "task_met": met,
        "success_rate": met / len(rows) if rows else None,
        "completed": sum(t["completed"] for t in rows),
        **bound,
        "final_error_deg": _stats(t["final_error_deg"] for t in rows),
        "settling_time_s": {**_stats(settle), "never": sum(s is None for s in settle)},
        "peak_torque_Nm": _stats(t["peak_torque_Nm"] for t in rows),
        "chattering_Nm_per_s": _stats(t["chattering_Nm_per_s"] for t in rows),
        **(
            {
                "excitation": {
                    k: _stats(t["excitation"][k] for t in rows)
                    for k in (
                        "duration_s",
                        "base_turn_deg",
                        "base_peak_turn_deg",
                        "base_displacement_m",
                        "passive_excursion_deg",
                        "peak_torque_Nm",
                    )
                }
            }
            if rows and "excitation" in rows[0]
            else {}
        ),
        **(
            {"not_positive_definite": sum(not t["identification"]["positive_definite"] for t in rows)}
            if rows and "identification" in rows[0]
            else {}
        ),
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


def _base_source(study: RobustStudy) -> str:
    if study.base:
        return "override"
    return "scenario" if study.scenario.base_mass_kg is not None else "robot"


def study_report(study: RobustStudy, result: dict) -> dict:
    """The content of ``robust.json``: the study's settings (with the nominal base in use and
    the fsjf version), the SMC design (with what its phi/lambda means), per-controller
    summaries (smc's with ``trials_outside_nominal_bound``) and every trial."""
    sc = study.scenario
    given = passive_target_of(sc) or ((), ())
    design = result["design"]
    bound = nominal_bound_deg(design) if "smc" in study.controllers else None
    if bound is not None:
        design = {**design, "nominal_boundary_layer_error_meaning": NOMINAL_BOUND_MEANING}
    robot = study.nominal()[0]
    return {
        "fsjf_version": fsjf_version(),
        "scenario": sc.name,
        "kind": sc.kind,
        "settle_band_deg": sc.pd.get("settle_band_deg"),
        "passive_target": [
            {"joint": j, "value": v, "unit": u} for j, v, u in zip(sc.passive, *given, strict=False)
        ],
        "targets": dict(sc.targets),
        "duration_s": sc.duration_s,
        "base": None if study.base is None else {k: np.asarray(v).tolist() for k, v in study.base.items()},
        "robot": study.robot_path or "ssrms",
        "nominal_base": {
            "base_mass_kg": float(robot.base_mass_kg),
            "base_inertia_kg_m2": np.asarray(robot.base_inertia_kg_m2, float).tolist(),
            "source": _base_source(study),
        },
        "trials": study.trials,
        "seed": study.seed,
        "uncertainty": dataclasses.asdict(study.uncertainty),
        "disturbance": dataclasses.asdict(study.disturbance),
        "task_met_meaning": "completed, and every passive joint ends within settle_band_deg of its target"
        if sc.kind == "pd"
        else "completed, and every [targets] entry and the joint limits met under the plant (as fsjf run)",
        "chattering_meaning": "total variation of the active torques per second over the 30 Hz samples [N m/s]",
        "smc_design": design,
        "controllers": {
            kind: controller_summary(result["trials"], kind, bound if kind == "smc" else None)
            for kind in study.kinds
        },
        "identify": study.identify,
        "identify_noise_rad": study.identify_noise_rad,
        "excitation": result.get("excitation"),
        "trial_results": result["trials"],
    }


def _fmt(x, spec=".3g") -> str:
    return "-" if x is None else format(x, spec)


def _judged(report: dict) -> str:
    if report.get("kind") == "plan":
        return f"targets {report['targets']}"
    if "passive_target" in report:
        targets = ", ".join(
            f"joint {t['joint']} {t['value']:g} {t['unit']}" for t in report["passive_target"]
        )
    else:  # robust.json written before the targets carried their units
        targets = f"{report['passive_target_deg']} deg"
    return f"band {report['settle_band_deg']:g} deg about passive target {targets}"


def _uncertainty_text(u: dict) -> str:
    if u["mass"] == u["inertia"] == u["centroid"] == u["rotation_rad"] == 0.0:
        text = "mass uncertainty 0 (the nominal masses and inertias)"
    else:
        text = (
            f"mass uncertainty {u['mass']:g} (masses within +-{100 * u['mass']:g} %, principal second "
            f"moments +-{100 * u['inertia']:g} %, centroids within {u['centroid']:g} radii of gyration, "
            f"principal axes turned by <= {u['rotation_rad']:g} rad; base body {'included' if u['base'] else 'exact'})"
        )
    if not u["payload_kg"]:
        return text + "; no payload"
    size = u["payload_size_m"]
    return (
        f"{text}; payload {u['payload_kg']:g} kg at the ee, unknown to the controllers (centroid within "
        f"{u['payload_offset_m']:g} m of the ee, a box of half-sides {size / 2:g}-{size:g} m)"
    )


def _disturbance_text(d: dict) -> str:
    if d["base_force_N"] == d["base_torque_Nm"] == d["joint_torque_Nm"] == 0.0:
        return "none"
    return (
        f"band-limited (<= {d['cutoff_hz']:g} Hz, {d['components']} sinusoids per channel), each component "
        f"within: base force {d['base_force_N']:g} N, base moment {d['base_torque_Nm']:g} N m, "
        f"joint torques {d['joint_torque_Nm']:g} N m"
    )


def _base_text(report: dict) -> str:
    base = report.get("nominal_base")
    if base is None:  # an older robust.json: only the override was recorded
        if report.get("base") is None:
            return "the scenario's or the robot's own (not recorded)"
        base = {**report["base"], "source": "override"}
    inertia = np.asarray(base["base_inertia_kg_m2"], float)
    shown = (
        "diag(" + ", ".join(f"{x:g}" for x in np.diag(inertia)) + ")"
        if np.array_equal(inertia, np.diag(np.diag(inertia)))
        else str(inertia.tolist())
    )
    source = {"override": "--base override", "scenario": "the scenario's [base]", "robot": "the robot's own"}
    return (
        f"m_0 {base['base_mass_kg']:g} kg, I_0 {shown} kg m^2 ({source.get(base['source'], base['source'])})"
    )


def study_conditions(report: dict) -> list[str]:
    """The conditions of a study, one line each, from its ``report`` (:func:`study_report`,
    or an older ``robust.json``): scenario, controllers, robot and fsjf version; trials and
    seed; the plants (mass uncertainty, payload); the disturbance; the nominal base.
    ``robust.md``, the stdout of ``fsjf robust`` and ``robust.png``'s title all show them."""
    return [
        f"Scenario {report['scenario']} (kind {report.get('kind', 'pd')}, {report['duration_s']:g} s, "
        f"judged by its {_judged(report)}); controllers {', '.join(report['controllers'])}, designed on "
        f"the nominal model; robot {report['robot']}; fsjf {report.get('fsjf_version', 'unknown')}",
        f"Trials: {report['trials']} per controller, seed {report['seed']} (one plant and disturbance "
        "per trial, shared by the controllers)",
        f"Plants: {_uncertainty_text(report['uncertainty'])}",
        f"Disturbance: {_disturbance_text(report['disturbance'])}",
        f"Base (nominal): {_base_text(report)}",
    ]


def bound_warnings(report: dict) -> list[str]:
    """One line per controller with completed trials ending outside the SMC's nominal
    boundary-layer error phi/lambda (``trials_outside_nominal_bound``); none for an older report."""
    bound = nominal_bound_deg(report.get("smc_design"))
    lines = []
    for kind, s in report["controllers"].items():
        if s.get("trials_outside_nominal_bound"):
            lines.append(
                f"{kind}: {s['trials_outside_nominal_bound']} of {s['completed']} completed trials end "
                f"outside its nominal boundary-layer error phi/lambda = {bound:.3g} deg, a bound for plants "
                "within the design's estimated gain error and disturbance, not a guarantee (on those plants "
                "the sliding condition failed, or the run ended before s reached the layer)"
            )
    return lines


def markdown_table(report: dict) -> str:
    """The study's conditions (:func:`study_conditions`), then one row per controller:
    success rate, final error, settling time, peak torque, chattering; then the SMC's nominal
    bound with how many trials end outside it, and a warning line when any do."""
    key, unit = _error_key(report)
    head, *rest = study_conditions(report)
    lines = [
        head,
        "",
        *(f"- {line}" for line in rest),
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
    bound = nominal_bound_deg(report.get("smc_design"))
    outside = report["controllers"].get("smc", {}).get("trials_outside_nominal_bound")
    if bound is not None and outside is not None:
        smc = report["controllers"]["smc"]
        lines += [
            "",
            f"smc nominal boundary-layer error phi/lambda = {bound:.3g} deg; {outside} of {smc['completed']} "
            f"completed trials end outside it.  Meaning: {NOMINAL_BOUND_MEANING}.",
        ]
    unusable = [
        f"{kind}: {s['not_positive_definite']} of {s['trials']} identified models were not positive "
        "definite at the task's start; those tasks were not run (not met)"
        for kind, s in report["controllers"].items()
        if s.get("not_positive_definite")
    ]
    if unusable:
        lines += ["", *unusable]
    warnings = bound_warnings(report)
    if warnings:
        lines += ["", *(f"**Warning:** {w}" for w in warnings)]
    return "\n".join(lines) + "\n"


def _error_key(report: dict) -> tuple[str, str]:
    """The final error a report shows: the passive error [deg] (kind pd) or the ee's [m]."""
    return ("ee_final_error_m", "m") if report.get("kind") == "plan" else ("final_error_deg", "deg")


#: Characters per line of the conditions in the figure's title (6.4 in at 7 pt).
_TITLE_WIDTH = 120


def error_plot(report: dict) -> Figure:
    """The figure of ``robust.png``: box plot of the final errors per controller (passive
    [deg] or ee [m]), log scale, with the target tolerance and the SMC's phi/lambda; its
    suptitle states the study's conditions (:func:`study_conditions`, wrapped)."""
    conditions = "\n".join(
        wrapped for line in study_conditions(report) for wrapped in textwrap.wrap(line, _TITLE_WIDTH)
    )
    fig = Figure(figsize=(6.4, 5.4), dpi=100, layout="constrained")
    fig.suptitle(conditions, fontsize=7, ha="left", x=0.01)
    ax = fig.add_subplot()
    kinds = list(report["controllers"])
    key, _ = _error_key(report)
    data = [[max(t[key], 1e-15) for t in report["trial_results"] if t["controller"] == k] for k in kinds]
    ax.boxplot(data, tick_labels=kinds, whis=(0, 100))
    if key == "final_error_deg":
        ax.axhline(report["settle_band_deg"], color="black", linestyle=":", label="settle band (target)")
        bound = nominal_bound_deg(report.get("smc_design"))
        if bound is not None and "smc" in kinds:
            ax.axhline(bound, color="tab:red", linestyle="--", linewidth=0.8,
                       label="smc phi/lambda (nominal plant, not a guarantee)")  # fmt: skip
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
    ax.set_title(f"{report['scenario']}: {report['trials']} perturbed plants (success {rates})", fontsize=9)
    ax.legend(loc="best", fontsize=7)
    return fig


def error_figure(report: dict) -> bytes:
    """PNG bytes of :func:`error_plot`."""
    buffer = io.BytesIO()
    error_plot(report).savefig(buffer, format="png")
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


__all__ = [
    "bound_warnings",
    "controller_summary",
    "error_figure",
    "error_plot",
    "markdown_table",
    "study_conditions",
    "study_report",
    "trials_outside_bound",
    "write_report",
]
