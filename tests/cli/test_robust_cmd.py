"""`fsjf robust`: bad input exits 2 with one line; a short study writes its files."""

from __future__ import annotations

import json

import pytest

from fsjf.cli.main import main
from fsjf.fileio import MANIFEST
from fsjf.scenarios.spec import scenario_dir
from fsjf.scenarios.studies.robust_report import markdown_table, write_report

SHORT = (
    scenario_dir().joinpath("pd-regulate.toml").read_text().replace("duration_s = 40.0", "duration_s = 1.0")
)


@pytest.fixture
def short_scenario(tmp_path):
    path = tmp_path / "short-pd.toml"
    path.write_text(SHORT)
    return path


@pytest.mark.parametrize(
    ("option", "value"),
    [
        ("--mass-uncertainty", "-0.1"),
        ("--mass-uncertainty", "1"),
        ("--trials", "0"),
        ("--payload-kg", "-1"),
        ("--controller", "pd,lqr"),
        ("--controller", "task-pd,task-lqr"),
        ("--disturbance-Nm", "nan"),
    ],
)
def test_bad_input_one_line_exit_2(short_scenario, tmp_path, capsys, option, value):
    code = main(["robust", str(short_scenario), option, value, "--out", str(tmp_path / "o"), "--quiet"])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and option in err[0] and value.split(",")[-1] in err[0]
    assert not (tmp_path / "o").exists()


def test_plan_scenario_refused(tmp_path, capsys):
    assert main(["robust", "track-ee", "--trials", "1", "--out", str(tmp_path / "o")]) == 2
    assert "kind" in capsys.readouterr().err


def test_task_controller_on_a_pd_scenario_refused(short_scenario, tmp_path, capsys):
    code = main(["robust", str(short_scenario), "--controller", "task-pd", "--out", str(tmp_path / "o")])
    err = capsys.readouterr().err.strip().splitlines()
    assert code == 2 and len(err) == 1 and "task-pd" in err[0] and "kind" in err[0]
    assert not (tmp_path / "o").exists()


def test_short_study_reports_and_warns(short_scenario, tmp_path, capsys):
    """1 s is too short to settle: the study completes (exit 0), writes its files and warns
    once per controller below 100 %."""
    out = tmp_path / "o"
    argv = [
        "robust",
        str(short_scenario),
        "--trials",
        "2",
        "--mass-uncertainty",
        "0.2",
        "--payload-kg",
        "20",
        "--disturbance-Nm",
        "0.5",
        "--base-mass",
        "100",
        "--base-inertia",
        "100,100,100",
        "--jobs",
        "1",
        "--out",
        str(out),
        "--json",
        "--quiet",
    ]
    assert main(argv) == 0
    captured = capsys.readouterr()
    payload = json.loads(captured.out)
    assert set(payload["controllers"]) == {"pd", "smc"}
    assert payload["controllers"]["pd"]["success_rate"] == 0.0
    warnings = [line for line in captured.err.splitlines() if "warning" in line]
    assert len(warnings) == 2 and "0 of 2 trials" in warnings[0]
    assert {p.name for p in out.iterdir()} == {"robust.json", "robust.md", "robust.png", MANIFEST}
    saved = json.loads((out / "robust.json").read_text())
    (out / "notes.md").write_text("mine")  # a re-write keeps the user's file, replaces fsjf's
    (out / "robust.md").write_text("stale")
    write_report(saved, out)
    assert (out / "notes.md").read_text() == "mine"
    assert (out / "robust.md").read_text() == markdown_table(saved)
    assert len(saved["trial_results"]) == 4 and saved["uncertainty"]["payload_kg"] == 20.0
    assert saved["base"] == {
        "base_mass_kg": 100.0,
        "base_inertia_kg_m2": [[100.0, 0, 0], [0, 100.0, 0], [0, 0, 100.0]],
    }
