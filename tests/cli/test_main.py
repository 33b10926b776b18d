"""The ``fsjf`` entry point: exit statuses and one-line errors without tracebacks."""

from __future__ import annotations

import json

import pytest
from fresh_cli import run_fresh

from fsjf.cli import get_argument_parser, main


def test_parser_lists_commands():
    text = get_argument_parser().format_help()
    for command in ("urdf", "info"):
        assert command in text


BAD_INPUTS = [
    (["info", "--base-mass", "-1"], "--base-mass=-1.0"),
    (["info", "--q-deg", "1,2,3,4,5,6"], "7 comma-separated values (got 6)"),
    (["info", "--robot", "/does/not/exist.urdf"], "no such file"),
    (["info", "--base-inertia", "1,1,-1"], "not positive definite"),
    (["info", "--base-inertia", "1,1,5"], "triangle inequality"),
    (["info", "--q-deg", "1,2,x,4,5,6,7"], "comma-separated numbers"),
]


@pytest.fixture(scope="module")
def bad_input_runs():
    """``python -m fsjf *argv`` of every ``BAD_INPUTS`` case, all in one fresh interpreter."""
    return run_fresh([argv for argv, _ in BAD_INPUTS])


@pytest.mark.parametrize(("argv", "needle"), BAD_INPUTS)
def test_bad_input_one_line_exit_2(bad_input_runs, argv, needle):
    proc = bad_input_runs[BAD_INPUTS.index((argv, needle))]
    assert proc.returncode == 2
    assert proc.stdout == ""
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1, proc.stderr
    assert needle in lines[0]
    assert "Traceback" not in proc.stderr


def test_main_returns_2_in_process(capsys):
    assert main(["info", "--base-mass", "0"]) == 2
    assert "finite mass > 0 kg" in capsys.readouterr().err


def test_info_json_ee_position(capsys):
    assert main(["info", "--json", "--q-deg", "-50,-170,150,-60,130,170,0"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["nq"] == 14 and data["nv"] == 13
    assert data["total_mass_kg"] == pytest.approx(1e6 + 352.5)
    assert data["ee"]["position_m"] == pytest.approx([6.833, 4.426, 5.157], abs=1e-3)
    assert [j["dh"]["d_m"] for j in data["joints"]] == [1.1, 0.5, 0.5, 0.5, 0.5, 0.5, 1.1]


def test_info_text_with_base_override(capsys):
    assert main(["info", "--base-mass", "100", "--base-inertia", "100,100,100"]) == 0
    out = capsys.readouterr().out
    assert "m_0 = 100 kg" in out and "total M = 452.5000 kg" in out
    assert out.count("joint") >= 7
