"""Parsing of shared CLI options."""

from __future__ import annotations

import argparse

import numpy as np
import pytest

from fsjf.cli.options import base_pose, parse_floats, parse_joints, partition_from_args
from fsjf.errors import InvalidArgumentError, JointNumberError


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
