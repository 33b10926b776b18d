"""``fsjf fdi``: bad settings are one line with exit 2 and nothing written; a small study runs."""

from __future__ import annotations

import json

import pytest
from fresh_cli import run_fresh

from fsjf.cli import main
from fsjf.fileio import MANIFEST


def test_bad_settings_are_one_line_exit_2_and_nothing_written(tmp_path):
    out = tmp_path / "never"
    cases = {
        "--trials": ["--trials", "0"],
        "--noise-deg-s": ["--noise-deg-s", "-1"],
        "--mass-uncertainty": ["--mass-uncertainty", "1"],
        "--gain": ["--gain", "0"],
        "--recover": ["--recover", "-1"],
        "--smoothing": ["--smoothing", "-1"],
        "--factor": ["--factor", "0.5"],
        "nope": ["--scenario", "nope"],
    }
    results = run_fresh([["fdi", *argv, "--out", str(out)] for argv in cases.values()])
    for needle, proc in zip(cases, results, strict=True):
        lines = proc.stderr.strip().splitlines()
        assert proc.returncode == 2 and len(lines) == 1 and needle in lines[0], (needle, proc.stderr)
    assert not out.exists()


@pytest.mark.slow  # the nominal 12 s run and two trials: ~25 s
def test_a_small_study_writes_its_files(tmp_path, capsys):
    out = tmp_path / "fdi"
    assert main(["fdi", "--trials", "1", "--jobs", "1", "--out", str(out), "--json", "--quiet"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert summary["faulty_trials"] == summary["fault_free_trials"] == 1 and "trials" not in summary
    assert sorted(p.name for p in out.iterdir()) == sorted(["fdi.json", "fdi.md", "fdi.png", MANIFEST])
    assert len(json.loads((out / "fdi.json").read_text())["trials"]) == 2


@pytest.mark.slow  # the nominal 12 s run and two trials: ~25 s
def test_a_recovery_that_fails_is_a_record_and_the_study_is_kept(tmp_path, capsys, monkeypatch):
    """A recovery trial that raises (its run stopped, say) becomes a failed record, counted
    as not met; the detection trials are written either way."""
    from fsjf.errors import FsjfError
    from fsjf.scenarios.studies import fdi_recovery

    def stopped(task):
        raise FsjfError("detect: the run before detection stopped at t = 3 s")

    monkeypatch.setattr(fdi_recovery, "recovery_trial", stopped)
    out = tmp_path / "fdi"
    argv = ["fdi", "--trials", "1", "--recover", "1", "--jobs", "1", "--out", str(out), "--json", "--quiet"]
    assert main(argv) == 0
    summary = json.loads(capsys.readouterr().out)
    success = summary["recovered_task_success"]
    assert success["trials"] == 1 and success["failed"] == [0]
    assert success["detected recovery"] == {"task_met": 0, "ee_target_met": 0}
    stored = json.loads((out / "fdi.json").read_text())
    assert len(stored["trials"]) == 2 and "run before detection stopped" in stored["recoveries"][0]["error"]
    assert "trials that failed: [0]" in (out / "fdi.md").read_text()
