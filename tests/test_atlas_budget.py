"""scripts/atlas_budget.py: which cells it runs again and with what, the count its page states,
and bad input (one line, exit 2)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

import atlas_budget  # noqa: E402
from results_common import child_env  # noqa: E402

import fsjf.motion.ocp_two_stage as two_stage  # noqa: E402
import fsjf.scenarios.studies.atlas as atlas_module  # noqa: E402


def _cell(scenario, joint, status, planner="ocp", kinds=(), ratio=2.0):
    return {
        "scenario": scenario,
        "failure_set": [joint],
        "status": status,
        "planner": planner,
        "worst_ratio": ratio,
        "worst_target": "ee_path_deviation",
        "reason_kinds": list(kinds),
        "reason": "why",
        "wall_s": 1.0,
    }


REPORT = {
    "robot": "ssrms",
    "planner": "auto",
    "max_wall_s_per_cell": 60.0,
    "counts": {"met": 2, "missed": 3, "infeasible": 1, "failed": 1},
    "cells": [
        _cell("track-ee", 1, "met"),
        _cell("track-ee", 2, "missed", planner="exact", kinds=["exact"]),
        _cell("track-ee", 3, "missed", kinds=["coarse_knots"]),
        _cell("track-ee", 4, "infeasible", planner=None, kinds=["reach"]),
        _cell("track-ee", 5, "failed", planner=None),
        _cell("track-ee", 7, "missed", planner="exact", kinds=["spin", "singular_task"]),
        _cell("regulate-passive", 1, "met"),
    ],
}


def test_reruns_every_cell_neither_met_nor_infeasible():
    todo = atlas_budget.cells_to_rerun(REPORT)
    assert [r["failure_set"] for r in todo] == [[2], [3], [5], [7]]  # the spin cell too: a bound, not a proof


def test_an_exact_plan_or_none_is_run_again_by_ocp():
    cells = REPORT["cells"]
    assert atlas_budget.rerun_planner(cells[1], "auto") == "ocp"  # auto ran the exact plan
    assert atlas_budget.rerun_planner(cells[4], "auto") == "ocp"  # a failed cell: no planner recorded
    assert atlas_budget.rerun_planner(cells[2], "auto") == "auto"
    assert atlas_budget.rerun_planner(cells[1], "exact") == "exact"  # the atlas's own choice of planner


def test_the_worker_raises_the_rescue_cap_before_the_cell_runs(monkeypatch):
    monkeypatch.setattr(two_stage, "RESCUE_ITERATIONS", two_stage.RESCUE_ITERATIONS)  # restored after
    monkeypatch.setattr(
        atlas_module, "run_cell", lambda cell: {"cap": two_stage.RESCUE_ITERATIONS, "cell": cell}
    )
    assert atlas_budget._run_with_caps(1234, "the cell") == {"cap": 1234, "cell": "the cell"}


def _args():
    return SimpleNamespace(
        report=REPORT, max_wall_s=600.0, soft_iterations=1000, rescue_iterations=3000, jobs=2
    )


def test_the_page_counts_what_the_budget_buys():
    todo = atlas_budget.cells_to_rerun(REPORT)
    rows = [
        {"atlas": todo[0], "large": {**todo[0], "status": "met", "planner": "ocp", "worst_ratio": 0.5}},
        {"atlas": todo[1], "large": {**todo[1], "worst_ratio": 25.0}},
        {
            "atlas": todo[2],
            "large": {**todo[2], "status": "failed", "wall_s": None, "error": "ProcessDied: x"},
        },
        {"atlas": todo[3], "large": {**todo[3], "planner": "ocp", "worst_ratio": 470.0}},
    ]
    lines = atlas_budget.markdown(_args(), rows)
    text = "\n".join(lines)
    # 2 met of 7 - 1 infeasible = 6 feasible; one more met, by ocp where auto ran the exact plan
    assert (
        "**Met with the larger budget: 1 of the 4 cells run again (1 of them by a planner other than the "
        "atlas's); 1 failed.** The atlas (auto) met 2 of its 6 feasible cells; with the larger budget, 3 of 6."
    ) in lines
    assert (
        "| track-ee | 3 | missed | 2 | ocp | missed | ocp | `ee_path_deviation` | 25 | - | yes | 1.0 |"
        in lines
    )
    assert "| track-ee | 5 | failed | 2 | - | failed | - | `ee_path_deviation` | 2 | - | - | - |" in lines
    assert "(failed): ProcessDied: x" in text and "joint 2** (met)" not in text


def test_a_rerun_with_nothing_gained_says_so():
    todo = atlas_budget.cells_to_rerun(REPORT)
    rows = [{"atlas": r, "large": dict(r)} for r in todo if r["status"] == "missed"]
    text = "\n".join(atlas_budget.markdown(_args(), rows))
    assert "Met with the larger budget: 0 of the 3 cells run again.**" in text
    assert "with the larger budget, 2 of 6." in text


@pytest.mark.parametrize(
    ("change", "words"),
    [
        ({"robot": "ur5"}, "its robot is 'ur5' (this study runs ssrms's atlas only)"),
        ({"counts": None}, None),
        ({"cells": [{"scenario": "track-ee", "status": "met"}]}, "cell 0 has no failure_set"),
        ({"cells": [_cell("no-such-scenario", 1, "missed")]}, "scenario 'no-such-scenario'"),
    ],
)
def test_report_problems_are_named(change, words):
    report = {**REPORT, **change}
    if change.get("counts", 0) is None:
        del report["counts"]
        words = "no counts"
    assert words in atlas_budget.report_problem(report)
    assert atlas_budget.report_problem(REPORT) is None


def _run(*args):
    return subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "atlas_budget.py"), *args],
        cwd=ROOT,
        env=child_env(),  # this checkout first on PYTHONPATH, as the results pages run it
        capture_output=True,
        text=True,
        timeout=120,
    )


@pytest.mark.parametrize(
    ("flags", "words"),
    [
        (["--max-wall-s", "0"], "--max-wall-s: must be a finite number of seconds > 0, got 0"),
        (["--max-wall-s", "nan"], "--max-wall-s: must be a finite number of seconds > 0, got nan"),
        (["--jobs", "0"], "--jobs: must be a whole number >= 1, got 0"),
        (["--rescue-iterations", "-3"], "--rescue-iterations: must be a whole number >= 1, got -3"),
    ],
)
def test_bad_numbers_are_one_line_and_exit_2(tmp_path, flags, words):
    atlas = tmp_path / "atlas.json"
    atlas.write_text(json.dumps(REPORT))
    done = _run("--atlas", str(atlas), *flags)
    assert done.returncode == 2 and done.stdout == ""
    assert done.stderr.splitlines() == [f"atlas_budget.py: error: {words}"]


def test_a_file_that_is_not_an_atlas_is_one_line_and_exit_2(tmp_path):
    bad = tmp_path / "notes.json"
    bad.write_text('{"cells_missing": true}')
    done = _run("--atlas", str(bad))
    assert done.returncode == 2 and len(done.stderr.splitlines()) == 1
    assert f"--atlas: {bad} is not an atlas.json of fsjf atlas on ssrms: no robot" in done.stderr
    assert bad.read_text() == '{"cells_missing": true}'  # read, never written
    missing = _run("--atlas", str(tmp_path / "absent.json"))
    assert missing.returncode == 2 and len(missing.stderr.splitlines()) == 1
    assert "--atlas: cannot read" in missing.stderr and "absent.json" in missing.stderr
