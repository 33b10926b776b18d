"""Each joint's units at the edges, and values typed with their unit."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from fsjf.errors import InvalidArgumentError, JointNumberError
from fsjf.robot.joint_units import (
    format_joint_value,
    joint_units,
    joint_values_si,
    parse_joint_value,
    units_of_type,
)
from fsjf.robot.model import load_robot

ARM4 = Path(__file__).parents[1] / "data" / "arm4_prismatic.urdf"


@pytest.fixture(scope="module")
def arm4():
    return load_robot(ARM4)


def test_types_come_from_the_urdf_and_set_the_units(arm4, ssrms):
    assert arm4.joint_types == ("revolute", "revolute", "prismatic", "revolute")
    assert ssrms.joint_types == ("revolute",) * 7
    slider, hinge = joint_units(arm4, 3), joint_units(arm4, 2)
    assert (slider.position, slider.rate, slider.effort, slider.prismatic) == ("m", "m/s", "N", True)
    assert (hinge.position, hinge.rate, hinge.effort, hinge.prismatic) == ("deg", "deg/s", "N m", False)
    assert slider.to_display(0.25) == 0.25 and slider.from_display(0.25) == 0.25
    assert hinge.to_display(math.pi) == pytest.approx(180.0) and hinge.from_display(90.0) == pytest.approx(
        math.pi / 2
    )
    assert units_of_type(1, "continuous").position == "deg"
    with pytest.raises(JointNumberError):
        joint_units(arm4, 5)
    with pytest.raises(InvalidArgumentError, match="revolute, continuous or prismatic"):
        units_of_type(1, "planar")


@pytest.mark.parametrize(
    ("text", "value", "unit"),
    [
        ("-30 deg", -30.0, "deg"),
        ("-30deg", -30.0, "deg"),
        ("0.5rad", math.degrees(0.5), "deg"),
        ("0.1 m", 0.1, "m"),
        ("100 mm", 0.1, "m"),
        ("1e-1M", 0.1, "m"),
        (("0.2", "m"), 0.2, "m"),
        ((3, "deg"), 3.0, "deg"),
    ],
)
def test_typed_values_are_read_in_display_units(text, value, unit):
    got, got_unit = parse_joint_value("--target", text)
    assert got == pytest.approx(value, rel=1e-15) and got_unit == unit


@pytest.mark.parametrize("text", ["10", "deg", "10 furlongs", "nan deg", "inf m", "", ("x", "m"), "1 2 m"])
def test_values_without_a_known_unit_are_refused_by_name(text):
    with pytest.raises(InvalidArgumentError, match="--target=.*with its unit"):
        parse_joint_value("--target", text)


def test_units_must_fit_their_joints(arm4):
    assert joint_values_si(arm4, [2, 3], [90.0, 0.1], ["deg", "m"], "target") == pytest.approx(
        [math.pi / 2, 0.1]
    )
    with pytest.raises(
        InvalidArgumentError, match=r"target of joint 3='10 deg'.*displacement in m \(joint 3 is prismatic"
    ):
        joint_values_si(arm4, [3], [10.0], ["deg"], "target")
    with pytest.raises(InvalidArgumentError, match=r"target of joint 2='0.1 m'.*angle in deg"):
        joint_values_si(arm4, [2], [0.1], ["m"], "target")
    with pytest.raises(InvalidArgumentError, match="2 values"):
        joint_values_si(arm4, [2, 3], [1.0], ["deg"], "target")


def test_values_are_shown_in_their_unit(arm4):
    assert format_joint_value(joint_units(arm4, 3), 0.1) == "0.1000 m"
    assert format_joint_value(joint_units(arm4, 1), -math.pi / 6) == "-30.0000 deg"
    assert format_joint_value(joint_units(arm4, 1), None) == "n/a"
