"""``fsjf run``'s verdict: one warning per missed target, exit 0 only when every target is met."""

from __future__ import annotations

from fsjf.cli.run_verdict import report_verdict
from fsjf.scenarios.targets import apply_verdict, target_entry


def _summary(entries, completed=True) -> dict:
    return apply_verdict({"completed": completed, "message": "stopped", "warnings": []}, entries, completed)


def test_a_met_task_exits_0_and_warns_nothing(capsys):
    met = [target_entry("a", 0.0, 0.05, 0.05, 0.1, "deg"), target_entry("b", 0.0, 0.0, 0.0, 0.01, "m")]
    assert report_verdict(_summary(met)) == 0
    assert capsys.readouterr().err == ""


def test_every_missed_target_warns_on_stderr_and_exits_1(capsys):
    entries = [
        target_entry("first", 0.0, 0.5, 0.5, 0.1, "deg"),
        target_entry("met", 0.0, 0.05, 0.05, 0.1, "deg"),
        target_entry("second", 0.0, 0.03, 0.03, 0.01, "m"),
    ]
    assert report_verdict(_summary(entries)) == 1
    warnings = capsys.readouterr().err.strip().splitlines()
    assert len(warnings) == 2
    assert "target first missed" in warnings[0] and "target second missed" in warnings[1]


def test_a_truncated_run_exits_1_even_with_its_targets_met(capsys):
    met = [target_entry("a", 0.0, 0.05, 0.05, 0.1, "deg")]
    assert report_verdict(_summary(met, completed=False)) == 1
    assert "stopped" in capsys.readouterr().err
