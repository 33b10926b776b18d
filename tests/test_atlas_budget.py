"""scripts/atlas_budget.py: which cells it runs again and with what, the count its page states,
and bad input (one line, exit 2)."""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path
from types import SimpleNamespace

import pytest

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "scripts"))

import atlas_budget  # noqa: E402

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
    "planner": "auto",
    "max_wall_s_per_cell": 60.0,
    "counts": {"met": 2, "missed": 3, "infeasible": 1, "failed": 0},
    "cells": [
        _cell("a", 1, "met"),
        _cell("a", 2, "missed", planner="exact", kinds=["exact"]),
        _cell("a", 3, "missed", kinds=["coarse_knots"]),
        _cell("a", 4, "infeasible", planner=None, kinds=["reach"]),
        _cell("a", 7, "missed", planner="exact", kinds=["spin", "singular_task"]),
        _cell("b", 1, "met"),
    ],
}


def test_reruns_the_missed_cells_not_proved_out_of_reach():
    todo, proved = atlas_budget.cells_to_rerun(REPORT)
    assert [(r["scenario"], r["failure_set"]) for r in todo] == [("a", [2]), ("a", [3])]
    assert [r["failure_set"] for r in proved] == [[7]]


def test_an_exact_plan_is_run_again_by_ocp():
    assert atlas_budget.rerun_planner(REPORT["cells"][1], "auto") == "ocp"
    assert atlas_budget.rerun_planner(REPORT["cells"][2], "auto") == "auto"


def test_the_worker_raises_the_rescue_cap_before_the_cell_runs(monkeypatch):
    monkeypatch.setattr(two_stage, "RESCUE_ITERATIONS", two_stage.RESCUE_ITERATIONS)  # restored after
    monkeypatch.setattr(atlas_module, "run_cell", lambda cell: {"cap": two_stage.RESCUE_ITERATIONS, "cell": cell})
    assert atlas_budget._run_with_caps(1234, "the cell") == {"cap": 1234, "cell": "the cell"}


def test_the_page_counts_what_the_budget_buys():
    args = SimpleNamespace(report=REPORT, max_wall_s=600.0, soft_iterations=1000, rescue_iterations=3000, jobs=2)
    todo, _ = atlas_budget.cells_to_rerun(REPORT)
    rows = [
        {"atlas": todo[0], "large": {**todo[0], "status": "met", "worst_ratio": 0.5, "reason": None}},
        {"atlas": todo[1], "large": {**todo[1], "worst_ratio": 25.0}},
    ]
    text = "\n".join(atlas_budget.markdown(args, rows))
    # 2 met of 6 - 1 infeasible = 5 feasible; one more met: 3 of 5; the spin cell was not run
    assert "Met with the larger budget: 1 of the 2 cells run again." in text
    assert "The atlas met 2 of its 5 feasible cells; 1 missed cell(s) are proved" in text
    assert "the larger budget takes the atlas to 3 of 5." in text
    assert "| a | 3 | missed | 2 | ocp | missed | `ee_path_deviation` | 25 | - | yes |" in text


def _run(*args):
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
    return subprocess.run(
        [sys.executable, str(ROOT / "scripts" / "atlas_budget.py"), *args],
        cwd=ROOT,
        env=env,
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
    assert f"--atlas: {bad} is not an atlas.json of fsjf atlas" in done.stderr
    assert bad.read_text() == '{"cells_missing": true}'  # read, never written
