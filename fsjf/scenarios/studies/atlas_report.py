"""The report of a failure atlas (:mod:`fsjf.scenarios.studies.atlas`): ``atlas.json``, ``atlas.md``
(scenarios as rows, failure sets as columns) and ``atlas.png`` (the heat map of
:mod:`fsjf.scenarios.figures.atlas_map`), written atomically as one directory."""

from __future__ import annotations

import json
from pathlib import Path

from fsjf.fileio import write_output_files
from fsjf.scenarios.figures.atlas_map import atlas_figure, cell_label, cell_note
from fsjf.scenarios.outputs import ATLAS_OUTPUT
from fsjf.scenarios.studies.atlas import REASONS, STATUSES

#: Markdown symbol of each status.
SYMBOLS = {"met": "✓", "missed": "✗", "infeasible": "∅", "failed": "!"}
STATUS_MEANING = {
    "met": "every target met under the zero-torque physics",
    "missed": "ran and missed a target (reason says which, and why where known)",
    "infeasible": "impossible for any planner, decided before running (reason says why)",
    "failed": "the cell raised or its worker died (error holds the message)",
}


def set_label(failure_set) -> str:
    """``"1,4"``: a failure set's joints, comma-separated."""
    return ",".join(map(str, failure_set))


def atlas_report(
    records: list[dict], *, robot: str, planner: str, max_wall_s, total_wall_s: float, cache_dir=None
) -> dict:
    """The content of ``atlas.json``: settings, counts per status, the grid's axes, every cell, and
    ``cache`` (:func:`cache_counts`; ``None`` without a cache, ``cache_dir``)."""
    scenarios = list(dict.fromkeys(r["scenario"] for r in records))
    sets = list(dict.fromkeys(tuple(r["failure_set"]) for r in records))
    slowest = max((r for r in records if r["wall_s"] is not None), key=lambda r: r["wall_s"], default=None)
    return {
        "robot": robot,
        "planner": planner,
        "max_wall_s_per_cell": max_wall_s,
        "scenarios": scenarios,
        "failure_sets": [list(s) for s in sets],
        "counts": {s: sum(r["status"] == s for r in records) for s in STATUSES},
        "status_meaning": STATUS_MEANING,
        "reason_kinds": REASONS,
        "ratio_meaning": "worst_ratio: the largest error / tolerance over the cell's targets under the physics",
        "total_wall_s": total_wall_s,
        "slowest_cell": None
        if slowest is None
        else {
            "scenario": slowest["scenario"],
            "failure_set": slowest["failure_set"],
            "wall_s": slowest["wall_s"],
        },
        "cache": None if cache_dir is None else cache_counts(records, cache_dir),
        "cells": records,
    }


def cache_counts(records: list[dict], cache_dir) -> dict:
    """``{"dir", "reused", "ran"}``: the cache directory, the cells taken from it (``cached``)
    and the cells that ran."""
    reused = sum(bool(r.get("cached")) for r in records)
    return {"dir": str(cache_dir), "reused": reused, "ran": len(records) - reused}


def cell_text(record: dict) -> str:
    """``✓ 0.02 ocp``: symbol, :func:`~fsjf.scenarios.figures.atlas_map.cell_label`, then
    :func:`~fsjf.scenarios.figures.atlas_map.cell_note` (planner used, ``+limits``, the
    smallest feasible tube)."""
    return " ".join(x for x in (SYMBOLS[record["status"]], cell_label(record), cell_note(record)) if x)


def map_rows(report: dict) -> list[list[str]]:
    """The map of an atlas report: a row per scenario, ``[name, cell text per failure set]``
    (:func:`cell_text`; ``""`` where the grid has no cell), in the report's order."""
    cells = {(r["scenario"], tuple(r["failure_set"])): r for r in report["cells"]}
    sets = [tuple(s) for s in report["failure_sets"]]
    return [
        [name] + [cell_text(cells[(name, s)]) if (name, s) in cells else "" for s in sets]
        for name in report["scenarios"]
    ]


def markdown_table(report: dict) -> str:
    """Scenarios as rows x failure sets as columns, a legend, then every cell not met with its reason."""
    c = report["counts"]
    sets = [tuple(s) for s in report["failure_sets"]]
    lines = [
        f"fsjf atlas: robot {report['robot']}, planner {report['planner']}; {len(report['cells'])} cells: "
        + ", ".join(f"{c[s]} {s}" for s in STATUSES),
        "",
        "| scenario \\ passive joints | " + " | ".join(set_label(s) for s in sets) + " |",
        "|---|" + "---|" * len(sets),
    ]
    lines += ["| " + " | ".join(row) + " |" for row in map_rows(report)]
    lines += [
        "",
        "✓ met, ✗ missed (no_plan: the planner has no plan), ∅ infeasible (rows: fewer active joints than "
        "task rows; reach: target outside the reachable workspace), ! failed; the number is the worst error / "
        "tolerance under the physics of the task's targets (-: one not judged; +limits: a joint limit crossed "
        'too), then the planner used; "feasible at X cm": the constrained OCP met every hard constraint only '
        "with the ee path tube widened to X cm (no tube feasible: not even at 10 x the tolerance; nearly "
        "feasible: CSQP's last iterate, within 5 % of the task's own bounds and inside the robot's limits, ran, "
        "and no tube was searched).",
    ]
    notes = [r for r in report["cells"] if r["status"] != "met"]
    if notes:
        lines += ["", "Cells not met:", ""]
    for r in notes:
        why = r["error"] if r["status"] == "failed" else r["reason"]
        lines.append(f"- {r['scenario']}, joints {set_label(r['failure_set'])} ({r['status']}): {why}")
    return "\n".join(lines) + "\n"


def write_report(report: dict, out_dir: str | Path) -> list[Path]:
    """``atlas.md``, ``atlas.png`` and ``atlas.json`` in ``out_dir`` (all or nothing; files there that
    fsjf did not write are kept: :func:`fsjf.fileio.output_directory`)."""
    files = {
        "atlas.md": markdown_table(report),
        "atlas.png": atlas_figure(report),
        "atlas.json": json.dumps(report, indent=2, allow_nan=False) + "\n",
    }
    return write_output_files(out_dir, files, ATLAS_OUTPUT)


__all__ = [
    "SYMBOLS", "atlas_report", "cache_counts", "cell_text", "markdown_table", "set_label", "write_report",
]  # fmt: skip
