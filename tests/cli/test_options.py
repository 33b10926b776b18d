"""Parsing of shared CLI options."""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pytest

from fsjf.cli.options import (
    arm_values_display,
    arm_values_from_args,
    base_pose,
    parse_floats,
    parse_joints,
    partition_from_args,
)
from fsjf.errors import InvalidArgumentError, JointNumberError
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration
from fsjf.robot.summary import ee_pose_world


def test_parse_floats_and_joints():
    assert parse_floats("--x", "1, 2,3", 3) == [1.0, 2.0, 3.0]
    with pytest.raises(InvalidArgumentError, match="3 or 9"):
        parse_floats("--x", "1,2", (3, 9))
    with pytest.raises(InvalidArgumentError, match="finite"):
        parse_floats("--x", "nan,1,2", 3)
    assert parse_joints("--p", "4,1") == [4, 1]
    with pytest.raises(InvalidArgumentError, match="joint numbers"):
        parse_joints("--p", "one")


def test_base_pose_degrees_to_radians():
    pos, rpy = base_pose(argparse.Namespace(base_pose="1,2,3,90,0,-45"))
    np.testing.assert_allclose(pos, [1, 2, 3])
    np.testing.assert_allclose(rpy, [np.pi / 2, 0, -np.pi / 4])


def test_partition_from_args():
    ns = argparse.Namespace(passive="1", active=None, lock="4,7")
    p = partition_from_args(ns, 7)
    assert p.active == (2, 3, 5, 6)
    with pytest.raises(JointNumberError):
        partition_from_args(argparse.Namespace(passive="8", active=None, lock=None), 7)


def test_cli_base_rules_speak_in_flags(capsys):
    """The CLI keeps its flag names; one half of the base is refused, the preset is the pair."""
    import json as _json

    from fsjf.cli.main import main as _main

    assert _main(["info", "--base-mass", "100"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert (
        len(err) == 1 and "--base-mass=100.0 needs --base-inertia" in err[0] and "base_mass_kg" not in err[0]
    )
    assert _main(["info", "--json", "--base", "paper-light"]) == 0
    preset = _json.loads(capsys.readouterr().out)
    assert _main(["info", "--json", "--base-mass", "100", "--base-inertia", "100,100,100"]) == 0
    assert _json.loads(capsys.readouterr().out) == preset
    assert _main(["info", "--base", "paper-lite"]) == 2
    assert "--base='paper-lite'" in capsys.readouterr().err


# -- joint values with units (--q) and --q-deg on an arm with a prismatic joint ----------------
ARM4 = Path(__file__).parents[1] / "data" / "arm4_prismatic.urdf"  # joint 3 prismatic


def _state_args(**given):
    return argparse.Namespace(**({"q": None, "q_deg": None, "base_pose": None} | given))


def test_q_with_units_gives_si_values_per_joint():
    robot = load_robot(str(ARM4))
    values = arm_values_from_args(_state_args(q="0deg,10 deg,100mm,0.5rad"), robot)
    np.testing.assert_allclose(values, [0.0, np.radians(10.0), 0.1, 0.5], rtol=0, atol=1e-15)
    shown = arm_values_display(robot, values)
    assert [(r["value"], r["unit"]) for r in shown[1:3]] == [(pytest.approx(10.0), "deg"), (0.1, "m")]


@pytest.mark.parametrize(
    ("given", "needle"),
    [
        ({"q_deg": "0,0,10,0"}, "joint 3 is prismatic"),
        ({"q": "0deg,0deg,10deg,0deg"}, "joint 3"),  # an angle for the prismatic joint
        ({"q": "0.1m,0deg,0.1m,0deg"}, "joint 1"),  # a length for a revolute joint
        ({"q": "0deg,0deg,0.1m"}, "4 values"),
    ],
)
def test_bad_joint_values_are_refused_naming_the_joint(given, needle):
    with pytest.raises(InvalidArgumentError, match=needle):
        arm_values_from_args(_state_args(**given), load_robot(str(ARM4)))


def test_info_shows_a_prismatic_joint_in_metres_at_its_value(capsys):
    import json

    from fsjf.cli import main

    assert main(["info", "--robot", str(ARM4), "--q", "0deg,20deg,0.2m,-30deg", "--json"]) == 0
    summary = json.loads(capsys.readouterr().out)
    assert [(j["q"], j["q_unit"]) for j in summary["joints"]] == [
        (0.0, "deg"), (pytest.approx(20.0), "deg"), (0.2, "m"), (pytest.approx(-30.0), "deg"),
    ]  # fmt: skip
    robot = load_robot(str(ARM4))  # the other route: the configuration built by hand
    q = make_configuration(robot, [0.0, np.radians(20.0), 0.2, np.radians(-30.0)])
    np.testing.assert_allclose(summary["ee"]["position_m"], ee_pose_world(robot, q).translation, atol=1e-12)
    assert main(["info", "--robot", str(ARM4), "--q-deg", "0,20,11.46,-30"]) == 2
    assert "joint 3 is prismatic" in capsys.readouterr().err
