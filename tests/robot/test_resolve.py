"""One convention for "which robot": Robot, name, URDF path or RobotSpec."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from conftest import LIGHT_BASE, PAPER_Q_DEG

from fsjf.coupling.terms import mass_matrix
from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import load_robot
from fsjf.robot.resolve import as_robot, as_robot_spec
from fsjf.robot.robot_spec import RobotSpec, cached_robot
from fsjf.robot.state import make_configuration


def _m(robot):
    return mass_matrix(
        robot, make_configuration(robot, np.radians([PAPER_Q_DEG[k - 1] for k in robot.joint_numbers]))
    )


def test_a_robot_is_returned_as_it_is(ssrms_light):
    assert as_robot(ssrms_light) is ssrms_light


def test_every_form_gives_the_same_robot(ssrms_light):
    spec = RobotSpec.create(**LIGHT_BASE)
    for form in (as_robot(None, **LIGHT_BASE), as_robot("ssrms", base="paper-light"), as_robot(spec)):
        assert np.array_equal(_m(form), _m(ssrms_light))
    path = as_robot(ssrms_light.source, base="paper-light")
    assert np.array_equal(_m(path), _m(ssrms_light))


def test_spec_of_a_robot_rebuilds_it():
    robot = load_robot(base="paper-light", locked={4: 0.3})
    spec = as_robot_spec(robot)
    rebuilt = cached_robot(spec)
    assert rebuilt.locked == {4: 0.3} and np.array_equal(_m(rebuilt), _m(robot))


def test_overrides_on_a_robot_replace_its_choices(ssrms_light):
    heavier = as_robot(ssrms_light, base_mass_kg=1e3, base_inertia_kg_m2=[1e3] * 3, locked={7: 0.0})
    assert heavier.base_mass_kg == 1e3 and heavier.nq == ssrms_light.nq - 1
    assert ssrms_light.base_mass_kg == 100.0  # the original is untouched


@pytest.mark.parametrize("bad", [3, 2.5, ["ssrms"], {"robot": "ssrms"}])
def test_other_types_are_refused_by_name(bad):
    with pytest.raises(InvalidArgumentError, match="robot=.*a Robot, a RobotSpec, a robot name"):
        as_robot(bad)


def test_unknown_override_is_refused():
    with pytest.raises(InvalidArgumentError, match="base_mas_kg"):
        as_robot("ssrms", base_mas_kg=100.0)


def test_load_robot_old_keyword_warns():
    with pytest.warns(DeprecationWarning, match="urdf"):
        robot = load_robot(urdf="ssrms")
    assert robot.name == "ssrms"
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        load_robot(robot="ssrms")
