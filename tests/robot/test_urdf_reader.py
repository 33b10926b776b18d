"""Hostile and broken URDFs are refused before any parser expands or reads anything."""

from __future__ import annotations

import math
import re
import time

import numpy as np
import pinocchio as pin
import pytest

from fsjf.errors import InvalidInertiaError, InvalidMassError, JointNumberError, RobotFileError
from fsjf.robot.limits import UNBOUNDED_SENTINEL
from fsjf.robot.model import load_robot
from fsjf.robot.urdf_reader import read_urdf

LINK = '<link name="{name}"><inertial><mass value="{mass}"/><inertia ixx="{i}" iyy="{i}" izz="{i}" ixy="0" ixz="0" iyz="0"/></inertial></link>'


LIMIT = '<limit lower="-3" upper="3" effort="1" velocity="1"/>'


def _chain(*, mass="1.0", inertia="0.1", joint_type="revolute", extra="", limit=LIMIT):
    return (
        '<robot name="t">'
        + LINK.format(name="base", mass="10", i="1")
        + LINK.format(name="l1", mass=mass, i=inertia)
        + f'<joint name="j1" type="{joint_type}"><parent link="base"/><child link="l1"/>'
        '<axis xyz="0 0 1"/>' + limit + "</joint>" + extra + "</robot>"
    )


def _write(tmp_path, text, name="r.urdf"):
    path = tmp_path / name
    path.write_text(text)
    return path


BILLION_LAUGHS = (
    '<?xml version="1.0"?><!DOCTYPE lolz [<!ENTITY lol "lol">'
    + "".join(
        f'<!ENTITY lol{k} "{("&lol" + (str(k - 1) if k > 1 else "") + ";") * 10}">' for k in range(1, 10)
    )
    + ']><robot name="&lol9;"><link name="base"/></robot>'
)
XXE = '<?xml version="1.0"?><!DOCTYPE r [<!ENTITY x SYSTEM "file:///etc/passwd">]><robot name="&x;"><link name="a"/></robot>'


@pytest.mark.parametrize("text", [BILLION_LAUGHS, XXE])
def test_entity_attacks_are_refused_fast(tmp_path, text):
    path = _write(tmp_path, text)
    start = time.perf_counter()
    with pytest.raises(RobotFileError, match="DTD or entity declarations are not allowed") as info:
        load_robot(path)
    assert time.perf_counter() - start < 2.0
    assert "root:" not in str(info.value)  # nothing of /etc/passwd leaked into the message


@pytest.mark.parametrize(
    ("kwargs", "error", "needle"),
    [
        ({"mass": "-1"}, InvalidMassError, "link 'l1' mass=-1.0"),
        ({"mass": "0"}, InvalidMassError, "link 'l1' mass=0.0"),
        ({"mass": "nan"}, InvalidMassError, "link 'l1'"),
        ({"inertia": "-0.1"}, InvalidInertiaError, "not positive definite"),
    ],
)
def test_non_physical_links(tmp_path, kwargs, error, needle):
    with pytest.raises(error, match=needle):
        load_robot(_write(tmp_path, _chain(**kwargs)), ee_frame="l1")


def test_malformed_and_missing(tmp_path):
    with pytest.raises(RobotFileError, match="malformed XML"):
        read_urdf(_write(tmp_path, "<robot><link name='a'></robot>"))
    with pytest.raises(RobotFileError, match="not <robot>"):
        read_urdf(_write(tmp_path, "<sdf/>"))
    with pytest.raises(RobotFileError, match="no such file"):
        read_urdf(tmp_path / "none.urdf")
    with pytest.raises(RobotFileError, match="not a URDF path nor a known robot name"):
        load_robot("no_such_robot")


def test_massless_welded_frame_is_fine(tmp_path):
    extra = (
        '<link name="tool"><inertial><mass value="0"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/>'
        '</inertial></link><joint name="jt" type="fixed"><parent link="l1"/><child link="tool"/></joint>'
    )
    robot = load_robot(_write(tmp_path, _chain(extra=extra)), ee_frame="tool")
    assert robot.nv == 7 and robot.ee_frame == "tool"


def test_continuous_joint_becomes_one_angle(tmp_path):
    robot = load_robot(_write(tmp_path, _chain(joint_type="continuous")), ee_frame="l1")
    assert robot.nq == 8 and robot.nv == 7
    assert any("continuous" in note for note in robot.notes)


def test_no_single_chain(tmp_path):
    extra = LINK.format(name="l2", mass="1", i="0.1") + (
        '<joint name="j2" type="revolute"><parent link="base"/><child link="l2"/>'
        '<axis xyz="0 0 1"/><limit lower="-3" upper="3" effort="1" velocity="1"/></joint>'
    )
    path = _write(tmp_path, _chain(extra=extra))
    with pytest.raises(RobotFileError, match="no single chain"):
        load_robot(path)
    robot = load_robot(path, ee_frame="l2")  # naming the end-effector picks the chain
    assert robot.joint_names == ("j2",) and any("j1" in note for note in robot.notes)


@pytest.mark.parametrize(
    ("limit", "needle"),
    [
        (
            '<limit lower="0.2" upper="-0.2" effort="1" velocity="1"/>',
            "joint 'j1' position limits=(0.2, -0.2)",
        ),
        ('<limit lower="-1" upper="1" effort="-5" velocity="1"/>', "joint 'j1' effort limit=-5.0"),
        ('<limit lower="-1" upper="1" effort="5" velocity="-1"/>', "joint 'j1' velocity limit=-1.0"),
        ('<limit lower="nan" upper="1" effort="5" velocity="1"/>', "joint 'j1'"),
        ('<limit lower="-1" upper="1" effort="5"/>', "joint 'j1': <limit> has no velocity"),
        ('<limit lower="-1" effort="5" velocity="1"/>', "joint 'j1': <limit> needs both lower and upper"),
        ("", "joint 'j1' (revolute) has no <limit>"),
        ('<limit lower="-1" upper="one" effort="5" velocity="1"/>', "not a valid URDF"),
    ],
)
def test_bad_limits_name_the_joint(tmp_path, limit, needle):
    with pytest.raises(RobotFileError, match=re.escape(needle)):
        load_robot(_write(tmp_path, _chain(limit=limit)), ee_frame="l1")


def test_limits_reach_the_robot(tmp_path):
    robot = load_robot(
        _write(tmp_path, _chain(limit='<limit lower="-0.5" upper="1.5" effort="7" velocity="2"/>')),
        ee_frame="l1",
    )
    lim = robot.limits
    assert lim.joint_numbers == (1,) and lim.joint_names == ("j1",)
    assert (lim.lower_rad[0], lim.upper_rad[0], lim.velocity_rad_s[0], lim.effort_Nm[0]) == (
        -0.5,
        1.5,
        2.0,
        7.0,
    )
    # the sentinel reads back as unbounded; a continuous joint's position is unbounded
    sentinel = (
        f'<limit lower="-1" upper="1" effort="{UNBOUNDED_SENTINEL!r}" velocity="{UNBOUNDED_SENTINEL!r}"/>'
    )
    lim = load_robot(_write(tmp_path, _chain(limit=sentinel)), ee_frame="l1").limits
    assert np.isinf(lim.effort_Nm[0]) and np.isinf(lim.velocity_rad_s[0])
    lim = load_robot(_write(tmp_path, _chain(joint_type="continuous", limit="")), ee_frame="l1").limits
    assert lim.joint_types == ("continuous",)
    assert lim.lower_rad[0] == -math.inf and lim.upper_rad[0] == math.inf and np.isinf(lim.effort_Nm[0])


def test_malformed_xml_is_not_recovered(tmp_path):
    """yourdfpy's own loader re-parses broken XML in recovery mode; ours refuses it."""
    text = _chain().replace("</robot>", "<link name='x'></robot>")
    with pytest.raises(RobotFileError, match="malformed XML"):
        read_urdf(_write(tmp_path, text))


def test_locked_joint_has_no_limits(ssrms):
    robot = load_robot(locked={3: 0.2})
    assert robot.limits.joint_numbers == (1, 2, 4, 5, 6, 7)
    with pytest.raises(JointNumberError):
        robot.limits.index(3)
    assert ssrms.limits.position_range_rad(3) == (-math.pi, math.pi)


def test_an_inertia_that_breaks_the_triangle_inequality_is_refused(tmp_path):
    """No rigid body has principal moments with I1 + I2 < I3 (here 0.8854 + 0.0531 < 3.0)."""
    from fsjf.robots import ssrms_urdf_path

    from fsjf.errors import InvalidInertiaError
    from fsjf.robot.model import load_robot

    text = ssrms_urdf_path().read_text()
    good = 'ixx="0.8854" ixy="0.0" ixz="0.0" iyy="0.0531" iyz="0.0" izz="0.8854"'
    assert good in text
    path = tmp_path / "bad.urdf"
    path.write_text(text.replace(good, good.replace('izz="0.8854"', 'izz="3.0"'), 1))
    with pytest.raises(InvalidInertiaError, match="triangle"):
        load_robot(path)


MASSLESS = {
    "no <inertial>": '<link name="{name}"/>',
    "mass 0": '<link name="{name}"><inertial><mass value="0"/><inertia ixx="0" iyy="0" izz="0" ixy="0" ixz="0" iyz="0"/></inertial></link>',
}


def _two_joints(first_child: str, second: str = "", joint_type: str = "revolute") -> str:
    """base -j1 (z axis)-> ``first_child`` link l1 [-j2 (z axis, 1 m off j1's axis)-> l2 (2 kg)]."""
    text = '<robot name="t">' + LINK.format(name="base", mass="10", i="1") + first_child.format(name="l1")
    text += (
        f'<joint name="j1" type="{joint_type}"><parent link="base"/><child link="l1"/>'
        f'<origin xyz="0 0 0.5"/><axis xyz="0 0 1"/>{LIMIT}</joint>'
    )
    if second:
        text += LINK.format(name="l2", mass="2", i="0.1") + (
            f'<joint name="j2" type="{second}"><parent link="l1"/><child link="l2"/>'
            f'<origin xyz="1 0 0"/><axis xyz="0 0 1"/>{LIMIT}</joint>'
        )
    return text + "</robot>"


@pytest.mark.parametrize("massless", sorted(MASSLESS))
@pytest.mark.parametrize(
    ("joint_type", "what"),
    [("revolute", "inertia about its axis"), ("continuous", "inertia about its axis"), ("prismatic", "mass")],
)
def test_a_moving_joint_that_moves_nothing_is_refused(tmp_path, massless, joint_type, what):
    """No <inertial> and an explicit zero mass are the same massless link, and give the same
    one-line refusal naming the joint and the link: M's row of j1 would be zero."""
    path = _write(tmp_path, _two_joints(MASSLESS[massless], joint_type=joint_type))
    needle = (
        f"joint 'j1' ({joint_type}) moves no {what}: link 'l1' and every link outboard of it are massless"
    )
    with pytest.raises(RobotFileError, match=re.escape(needle)) as info:
        load_robot(path, ee_frame="l1")
    assert "\n" not in str(info.value)


@pytest.mark.parametrize("massless", sorted(MASSLESS))
def test_a_massless_link_that_carries_mass_is_fine(tmp_path, massless):
    """j1's child is massless but carries l2 (2 kg, I_zz 0.1 kg m^2) 1 m off its axis:
    M[j1, j1] = 0.1 + 2 * 1^2 = 2.1 kg m^2 (parallel axes); through prismatic j2, 2 kg."""
    robot = load_robot(_write(tmp_path, _two_joints(MASSLESS[massless], "revolute")), ee_frame="l2")
    m = pin.crba(robot.model, robot.data, pin.neutral(robot.model))
    assert m[6, 6] == pytest.approx(2.1, rel=1e-12) and m[7, 7] == pytest.approx(0.1, rel=1e-12)
    assert np.linalg.eigvalsh(m).min() > 0.0
    slider = load_robot(
        _write(tmp_path, _two_joints(MASSLESS[massless], "revolute", "prismatic")), ee_frame="l2"
    )
    m = pin.crba(slider.model, slider.data, pin.neutral(slider.model))
    assert m[6, 6] == pytest.approx(2.0, rel=1e-12)


def test_a_massless_link_on_a_joint_the_arm_locks_is_fine(tmp_path):
    """A massless finger off the chain to the ee is locked at zero: it does not move."""
    extra = '<link name="finger"/><joint name="jf" type="prismatic"><parent link="l1"/><child link="finger"/>'
    extra += f'<axis xyz="1 0 0"/>{LIMIT}</joint>'
    robot = load_robot(_write(tmp_path, _chain(extra=extra)), ee_frame="l1")
    assert robot.joint_names == ("j1",) and any("jf" in note for note in robot.notes)


def test_every_known_robot_still_loads():
    """SSRMS and the example-robot-data arms: every arm joint moves some inertia."""
    from fsjf import known_robots

    for name in known_robots():
        robot = load_robot(name)
        m = pin.crba(robot.model, robot.data, pin.neutral(robot.model))
        assert np.diag(m)[6:].min() > 0.0, name
