"""fsjf.scenarios.studies.atlas_report: the map's rows are the CLI's cell texts, in the report's order."""

from fsjf.scenarios.studies.atlas_report import cell_text, map_rows, markdown_table


def _record(scenario, failure_set, status, ratio, **extra):
    return {
        "scenario": scenario,
        "failure_set": list(failure_set),
        "status": status,
        "planner": "ocp",
        "worst_ratio": ratio,
        "reason_kinds": [],
        "reason": "why" if status != "met" else None,
        "error": None,
        **extra,
    }


def _report(cells, scenarios, failure_sets):
    counts = {s: sum(c["status"] == s for c in cells) for s in ("met", "missed", "infeasible", "failed")}
    return {
        "robot": "ssrms",
        "planner": "auto",
        "scenarios": scenarios,
        "failure_sets": failure_sets,
        "counts": counts,
        "cells": cells,
    }


def test_map_rows_follow_the_report_axes_and_leave_a_gap_blank():
    met = _record("b-scenario", (1,), "met", 0.5)
    missed = _record("a-scenario", (2,), "missed", 40.0, limits_met=False)
    # the cells come in an order that is neither the scenarios' nor the failure sets'
    report = _report([met, missed], ["a-scenario", "b-scenario"], [[1], [2]])
    rows = map_rows(report)
    assert rows == [["a-scenario", "", cell_text(missed)], ["b-scenario", cell_text(met), ""]]
    assert rows[0][2] == "✗ 40 ocp +limits" and rows[1][1] == "✓ 0.5 ocp"


def test_markdown_table_prints_the_map_rows():
    cells = [_record("s", (1,), "met", 0.25), _record("s", (2,), "missed", 3.0)]
    md = markdown_table(_report(cells, ["s"], [[1], [2]]))
    assert "| s | ✓ 0.25 ocp | ✗ 3 ocp |" in md.splitlines()
