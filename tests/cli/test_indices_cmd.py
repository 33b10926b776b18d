"""``fsjf indices`` and ``fsjf reproduce``: JSON schema, n/a handling, exit statuses."""

from __future__ import annotations

import json

import pytest
from fresh_cli import run_fresh

from fsjf.cli import main
from fsjf.coupling.indices import INDEX_NAMES

LIGHT = ["--base-mass", "100", "--base-inertia", "100,100,100"]


def test_json_schema(capsys):
    assert main(["indices", "--passive", "1", *LIGHT, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["passive"] == [1] and data["active"] == [2, 3, 4, 5, 6, 7] and data["locked"] == []
    assert set(data["indices"]) == {"paper", "exact"}
    for form in ("paper", "exact"):
        assert list(data["indices"][form]) == list(INDEX_NAMES)
    assert data["indices"]["paper"]["w_pA"] == pytest.approx(0.1475, rel=0.03)


def test_exact_null_and_table_na(capsys):
    assert main(["indices", "--passive", "1,4", *LIGHT, "--json", "--form", "exact"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert list(data["indices"]) == ["exact"]
    assert data["indices"]["exact"]["w_pA"] is None
    assert data["indices"]["exact"]["eta_ptau"] is not None
    assert main(["indices", "--passive", "1,4", *LIGHT]) == 0
    out = capsys.readouterr().out
    assert "n/a" in out and "do not conserve" in out


def test_locked_joints(capsys):
    assert main(["indices", "--lock", "4,7", *LIGHT, "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["locked"] == [4, 7] and data["active"] == [2, 3, 5, 6]
    assert data["indices"]["paper"]["w_pA"] == pytest.approx(0.1338, rel=0.04)


BAD_INPUTS = [
    (["--passive", "8"], "--passive=8"),
    (["--passive", "1", "--active", "1,2,3,4,5,6,7"], "both active and passive"),
    (["--q-deg", "1,2,3,4,5,6"], "7 comma-separated values"),
    (["--active", "2,3,4", "--lock", "4,7"], "both active and locked"),
    (["--form", "approx"], "invalid choice"),
]


@pytest.fixture(scope="module")
def bad_input_runs():
    """``python -m fsjf indices *argv`` of every ``BAD_INPUTS`` case, in one fresh interpreter."""
    return run_fresh([["indices", *argv] for argv, _ in BAD_INPUTS])


@pytest.mark.parametrize(("argv", "needle"), BAD_INPUTS)
def test_bad_input(bad_input_runs, argv, needle):
    proc = bad_input_runs[BAD_INPUTS.index((argv, needle))]
    assert proc.returncode == 2
    assert needle in proc.stderr and "Traceback" not in proc.stderr


def test_reproduce_cli(capsys):
    assert main(["reproduce", "table3"]) == 0
    out = capsys.readouterr().out
    assert "w_pA" in out and "match" in out and "differs" in out
    assert main(["reproduce", "table4", "--json"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert [r["name"] for r in data["rows"]] == list(INDEX_NAMES)
