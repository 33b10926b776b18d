"""Hostile and broken inputs through the CLI: a specific FsjfError, exit status 2, one line,
no traceback, and no partial output file (issue 7's table).

Every command line runs in a fresh interpreter, as ``python -m fsjf`` would: all of this
module's in one (:func:`fresh_cli.run_fresh`, one start-up instead of one per command line).
"""

from __future__ import annotations

import os

import pytest
from fresh_cli import run_fresh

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


#: A refusal must not hang (an entity bomb expanded would): the run fails past this [s] for
#: each command line.  Generous, because CI machines are shared; speed is not asserted in tests.
REFUSAL_TIMEOUT_S = 120


def _assert_refused(proc, needle):
    assert proc.returncode == 2, (proc.returncode, proc.stderr)
    assert "Traceback" not in proc.stderr
    lines = [line for line in proc.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and needle in lines[0], proc.stderr


HOSTILE_URDFS = [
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
]
#: Each hostile URDF is refused by both commands.
URDF_COMMANDS = (["info"], ["indices", "--passive", "1"])

BAD_VALUES = [
    (["info", "--base-mass", "0"], "finite mass > 0 kg"),
    (["info", "--base-inertia", "1,2,10"], "triangle inequality"),
    (["info", "--base-inertia", "1,0,0,0,1,0,0,0,-1"], "not positive definite"),
    (["info", "--q-deg", "nan,0,0,0,0,0,0"], "finite numbers"),
    (["indices", "--q-deg", "0,0,inf,0,0,0,0"], "finite numbers"),
    (["indices", "--passive", "1,2,3,4,5,6,7"], "no active joint"),
    (["indices", "--passive", "1", "--active", ""], "the active set is empty"),
]
WRONG_TYPES = [
    ("duration_s = 40.0", 'duration_s = "40"', "key 'duration_s': expected a number, got '40'"),
    ('section = "5.2.2"', "section = 5.2", "key 'section': expected a string, got 5.2"),
]
BAD_EVENTS = [
    ("99:3:free", "--event='99:3:free' is not allowed: expected T:J:MODE"),
    ("12:9:free", "joint 9 is not in 1..7"),
    ("12:0:free", "J='0' is not a whole joint number >= 1"),
    ("12:3:stuck", "MODE='stuck' is not a mode"),
]


def _pd_regulate_edited(old: str, new: str) -> str:
    text = scenario_dir().joinpath("pd-regulate.toml").read_text()
    assert old in text
    return text.replace(old, new)


@pytest.fixture(scope="module")
def refused(tmp_path_factory):
    """``(procs, folders)``: every command line of this module, run once in one fresh
    interpreter (``procs[key]`` as ``subprocess.run`` gives it), and the folder of each case
    (``folders[key]``, where its inputs and its ``out`` folder are)."""
    lines, folders = {}, {}

    def case(key, make_argv):
        folders[key] = folder = tmp_path_factory.mktemp("case")
        lines[key] = make_argv(folder)

    for k, (content, _) in enumerate(HOSTILE_URDFS):
        for command in URDF_COMMANDS:

            def argv(folder, content=content, command=command):
                path = folder / "robot.urdf"
                path.write_text(content)
                return [*command, "--robot", str(path), "--ee-frame", "l1"]

            case(("urdf", k, command[0]), argv)
    for k, (argv, _) in enumerate(BAD_VALUES):
        case(("value", k), lambda folder, argv=argv: argv)

    def reversed_span(folder):
        (folder / "reversed.toml").write_text(_pd_regulate_edited("duration_s = 40.0", "duration_s = -40.0"))
        return ["run", str(folder / "reversed.toml"), "--out", str(folder / "out")]

    case(("span",), reversed_span)
    for k, (old, new, _) in enumerate(WRONG_TYPES):

        def typed(folder, old=old, new=new):
            (folder / "typed.toml").write_text(_pd_regulate_edited(old, new))
            return ["run", str(folder / "typed.toml"), "--out", str(folder / "out")]

        case(("type", k), typed)
    for k, (event, _) in enumerate(BAD_EVENTS):
        case(("event", k), lambda f, e=event: ["run", "pd-regulate", "--event", e, "--out", str(f / "out")])
    procs = run_fresh(list(lines.values()), timeout=REFUSAL_TIMEOUT_S * len(lines))
    return dict(zip(lines, procs, strict=True)), folders


@pytest.mark.parametrize(("content", "needle"), HOSTILE_URDFS)
def test_hostile_urdfs(refused, content, needle):
    procs, _ = refused
    k = HOSTILE_URDFS.index((content, needle))
    for command in URDF_COMMANDS:
        proc = procs["urdf", k, command[0]]
        _assert_refused(proc, needle)
        assert "root:" not in proc.stderr


@pytest.mark.parametrize(("argv", "needle"), BAD_VALUES)
def test_bad_values(refused, argv, needle):
    procs, _ = refused
    _assert_refused(procs["value", BAD_VALUES.index((argv, needle))], needle)


def test_reversed_time_span_in_a_scenario(refused):
    procs, folders = refused
    _assert_refused(procs["span",], "'duration_s': expected a number > 0")
    assert not (folders["span",] / "out").exists()


@pytest.mark.parametrize(("old", "new", "needle"), WRONG_TYPES)
def test_a_wrong_type_in_a_scenario_is_said_in_words(refused, old, new, needle):
    procs, folders = refused
    key = ("type", WRONG_TYPES.index((old, new, needle)))
    _assert_refused(procs[key], needle)
    assert "<class" not in procs[key].stderr and not (folders[key] / "out").exists()


@pytest.mark.parametrize(("event", "needle"), BAD_EVENTS)
def test_a_bad_cli_event_names_the_option(refused, event, needle):
    procs, folders = refused
    key = ("event", BAD_EVENTS.index((event, needle)))
    _assert_refused(procs[key], needle)
    assert "scenario" not in procs[key].stderr and not (folders[key] / "out").exists()


@pytest.mark.slow  # a CLI run interrupted: ~6 s; make test-slow (and .ci/run) runs it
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
