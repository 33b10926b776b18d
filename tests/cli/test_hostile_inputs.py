"""Hostile and broken inputs through the CLI: a specific FsjfError, exit status 2, one line,
no traceback, and no partial output file (issue 7's table)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

from fsjf.cli import main
from fsjf.scenarios.spec import scenario_dir

GOOD_LINK = '<link name="{n}"><inertial><mass value="{m}"/><inertia ixx="1" iyy="1" izz="1" ixy="0" ixz="0" iyz="0"/></inertial></link>'

MASSLESS_LINK = '<link name="l1"><inertial><mass value="0"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>'
#: A moving joint whose link has no <inertial>, or mass 0: the same refusal (M singular).
MOVES_NOTHING = "joint 'j1' (revolute) moves no inertia about its axis: link 'l1'"


def _robot(mass="1.0", limit='lower="-3" upper="3" effort="1" velocity="1"'):
    return (
        '<robot name="t">'
        + GOOD_LINK.format(n="base", m="10")
        + GOOD_LINK.format(n="l1", m=mass)
        + '<joint name="j1" type="revolute"><parent link="base"/><child link="l1"/><axis xyz="0 0 1"/>'
        f"<limit {limit}/></joint></robot>"
    )


LAUGHS = (
    '<?xml version="1.0"?><!DOCTYPE l [<!ENTITY a "aaaaaaaaaa">'
    + "".join(f'<!ENTITY a{k} "{("&a" + (str(k - 1) if k > 1 else "") + ";") * 10}">' for k in range(1, 10))
    + ']><robot name="&a9;"><link name="b"/></robot>'
)


#: A refusal must not hang (an entity bomb expanded would): the run fails past this [s].
#: Generous, because CI machines are shared; speed itself is not asserted in tests.
REFUSAL_TIMEOUT_S = 120


def _cli(*argv, cwd=None):
    return subprocess.run(
        [sys.executable, "-m", "fsjf", *argv],
        capture_output=True,
        text=True,
        check=False,
        cwd=cwd,
        timeout=REFUSAL_TIMEOUT_S,
    )


def _assert_refused(proc, needle):
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and needle in lines[0], proc.stderr


@pytest.mark.parametrize(
    ("content", "needle"),
    [
        ("<robot name='x'><link name='a'></robot>", "malformed XML"),
        (LAUGHS, "DTD or entity declarations are not allowed"),
        (
            '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]><robot name="&x;"/>',
            "DTD or entity declarations are not allowed",
        ),
        (_robot(mass="-2"), "link 'l1' mass=-2.0"),
        (_robot(mass="0"), "link 'l1' mass=0.0"),  # mass 0 with inertia 1: no body
        (_robot().replace(GOOD_LINK.format(n="l1", m="1.0"), '<link name="l1"/>'), MOVES_NOTHING),
        (_robot().replace(GOOD_LINK.format(n="l1", m="1.0"), MASSLESS_LINK), MOVES_NOTHING),
        (_robot(limit='lower="0.2" upper="-0.2" effort="1" velocity="1"'), "joint 'j1' position limits"),
        (_robot(limit='lower="-1" upper="1" effort="-5" velocity="1"'), "joint 'j1' effort limit=-5.0"),
        (_robot(limit='lower="-1" upper="1" effort="5" velocity="-1"'), "joint 'j1' velocity limit=-1.0"),
    ],
)
def test_hostile_urdfs(tmp_path, content, needle):
    path = tmp_path / "robot.urdf"
    path.write_text(content)
    for command in (["info"], ["indices", "--passive", "1"]):
        proc = _cli(*command, "--robot", str(path), "--ee-frame", "l1")
        _assert_refused(proc, needle)
        assert "root:" not in proc.stderr


@pytest.mark.parametrize(
    ("argv", "needle"),
    [
        (["info", "--base-mass", "0"], "finite mass > 0 kg"),
        (["info", "--base-inertia", "1,2,10"], "triangle inequality"),
        (["info", "--base-inertia", "1,0,0,0,1,0,0,0,-1"], "not positive definite"),
        (["info", "--q-deg", "nan,0,0,0,0,0,0"], "finite numbers"),
        (["indices", "--q-deg", "0,0,inf,0,0,0,0"], "finite numbers"),
        (["indices", "--passive", "1,2,3,4,5,6,7"], "no active joint"),
        (["indices", "--passive", "1", "--active", ""], "the active set is empty"),
    ],
)
def test_bad_values(argv, needle):
    _assert_refused(_cli(*argv), needle)


def test_reversed_time_span_in_a_scenario(tmp_path):
    bad = tmp_path / "reversed.toml"
    bad.write_text(
        scenario_dir()
        .joinpath("pd-regulate.toml")
        .read_text()
        .replace("duration_s = 40.0", "duration_s = -40.0")
    )
    out = tmp_path / "out"
    _assert_refused(_cli("run", str(bad), "--out", str(out)), "'duration_s': expected a number > 0")
    assert not out.exists()


@pytest.mark.parametrize(
    ("old", "new", "needle"),
    [
        ("duration_s = 40.0", 'duration_s = "40"', "key 'duration_s': expected a number, got '40'"),
        ('section = "5.2.2"', "section = 5.2", "key 'section': expected a string, got 5.2"),
    ],
)
def test_a_wrong_type_in_a_scenario_is_said_in_words(tmp_path, old, new, needle):
    bad = tmp_path / "typed.toml"
    bad.write_text(scenario_dir().joinpath("pd-regulate.toml").read_text().replace(old, new))
    out = tmp_path / "out"
    proc = _cli("run", str(bad), "--out", str(out))
    _assert_refused(proc, needle)
    assert "<class" not in proc.stderr and not out.exists()


@pytest.mark.parametrize(
    ("event", "needle"),
    [
        ("99:3:free", "--event='99:3:free' is not allowed: expected T:J:MODE"),
        ("12:9:free", "joint 9 is not in 1..7"),
        ("12:0:free", "J='0' is not a whole joint number >= 1"),
        ("12:3:stuck", "MODE='stuck' is not a mode"),
    ],
)
def test_a_bad_cli_event_names_the_option(tmp_path, event, needle):
    out = tmp_path / "out"
    proc = _cli("run", "pd-regulate", "--event", event, "--out", str(out))
    _assert_refused(proc, needle)
    assert "scenario" not in proc.stderr and not out.exists()


def test_interrupted_run_leaves_no_partial_file(tmp_path, monkeypatch, capsys):
    """Ctrl-C while summary.json is being written: exit 130, the old summary intact, no temp file."""
    out = tmp_path / "run"
    out.mkdir()
    (out / "summary.json").write_text('{"old": true}\n')
    real_replace = os.replace

    def interrupt_on_summary(src, dst):
        if str(dst).endswith("summary.json"):
            raise KeyboardInterrupt
        return real_replace(src, dst)

    monkeypatch.setattr(os, "replace", interrupt_on_summary)
    assert main(["run", "pd-regulate", "--out", str(out)]) == 130
    assert (out / "summary.json").read_text() == '{"old": true}\n'
    assert not [p for p in out.iterdir() if p.name.startswith(".")]  # no temporary files left
    assert "interrupted" in capsys.readouterr().err
