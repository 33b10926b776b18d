"""The generated URDF: deterministic, up to date, and kinematically equal to the DH table."""

from __future__ import annotations

import math
import shutil
import subprocess
import sys
import xml.etree.ElementTree as ET

import numpy as np
import pinocchio as pin
import pytest
import yourdfpy
from conftest import ssrms_urdf_with_limits
from fsjf.robots import ssrms_table_path, ssrms_urdf_path

from fsjf.cli import main
from fsjf.robot.dh import load_dh_table
from fsjf.robot.limits import UNBOUNDED_SENTINEL
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration
from fsjf.robot.urdf_writer import dh_to_urdf, segment_rotation, yourdfpy_to_text


def _dh_product(table_rows, q):
    """Independent modified-DH forward kinematics: 4x4 of frame n in frame 0."""

    def rx(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])

    def rz(a):
        c, s = math.cos(a), math.sin(a)
        return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])

    def tx(d):
        t = np.eye(4)
        t[0, 3] = d
        return t

    def tz(d):
        t = np.eye(4)
        t[2, 3] = d
        return t

    out = np.eye(4)
    for (alpha_deg, a, theta_deg, d), qi in zip(table_rows, q, strict=True):
        out = out @ rx(math.radians(alpha_deg)) @ tx(a) @ rz(math.radians(theta_deg) + qi) @ tz(d)
    return out


# Table 1 of the paper, typed in again here (not read from robots/ssrms.toml).
TABLE_1 = [
    (0, 0, 180, 1.1),
    (-90, 0, -90, 0.5),
    (-90, 0, 0, 0.5),
    (0, 5, 0, 0.5),
    (0, 5, 0, 0.5),
    (90, 0, 90, 0.5),
    (90, 0, 180, 1.1),
]


def test_forward_kinematics_equals_dh_product(ssrms, rng):
    for _ in range(50):
        theta = rng.uniform(-np.pi, np.pi, 7)
        q = make_configuration(ssrms, theta)
        pin.framesForwardKinematics(ssrms.model, ssrms.data, q)
        got = ssrms.data.oMf[ssrms.ee_frame_id].homogeneous
        np.testing.assert_allclose(got, _dh_product(TABLE_1, theta), rtol=0, atol=1e-12)
        # every intermediate DH frame i is the URDF's link i frame
        for i in range(1, 8):
            fid = ssrms.model.getFrameId(f"link{i}")
            np.testing.assert_allclose(
                ssrms.data.oMf[fid].homogeneous,
                _dh_product(TABLE_1[:i], theta[:i]),
                rtol=0,
                atol=1e-12,
            )


def test_paper_configuration_ee_position(ssrms):
    q = make_configuration(ssrms, np.radians([-50, -170, 150, -60, 130, 170, 0]))
    pin.framesForwardKinematics(ssrms.model, ssrms.data, q)
    np.testing.assert_allclose(ssrms.data.oMf[ssrms.ee_frame_id].translation, [6.83, 4.43, 5.16], atol=0.01)


def test_generation_is_deterministic_and_committed_file_is_current():
    table = load_dh_table(ssrms_table_path())
    first, second = dh_to_urdf(table), dh_to_urdf(table)
    assert first == second
    assert ssrms_urdf_path().read_text(encoding="utf-8") == first


def test_urdf_content_primitives_inertials_ee():
    root = ET.fromstring(ssrms_urdf_path().read_text(encoding="utf-8"))
    assert root.find(".//mesh") is None
    links = {link.get("name"): link for link in root.findall("link")}
    assert set(links) == {"base", "ee"} | {f"link{i}" for i in range(1, 8)}
    for i in range(1, 8):
        assert links[f"link{i}"].find("inertial/mass") is not None
        assert links[f"link{i}"].find("visual/geometry/cylinder") is not None
    assert links["base"].find("visual/geometry/box") is not None
    joints = {j.get("name"): j for j in root.findall("joint")}
    for i in range(1, 8):
        axis = [float(x) for x in joints[f"joint{i}"].find("axis").get("xyz").split()]
        assert axis == [0.0, 0.0, 1.0]
        limit = joints[f"joint{i}"].find("limit")
        assert float(limit.get("lower")) == -math.pi and float(limit.get("upper")) == math.pi
        assert float(limit.get("effort")) == UNBOUNDED_SENTINEL == float(limit.get("velocity"))
    assert joints["ee_joint"].get("type") == "fixed"
    assert joints["ee_joint"].find("parent").get("link") == "link7"


@pytest.mark.parametrize(
    "rotation",
    [
        pin.rpy.rpyToMatrix(r, p, y)
        for r, p, y in [
            (0.3, 1.2, -2.0),
            (0.1, np.pi / 2, 0.4),
            (-0.7, -np.pi / 2, 1.1),
            (np.pi, 0, np.pi),
        ]
    ],
)
def test_written_rpy_round_trip(rotation):
    """yourdfpy writes an <origin>'s rpy from the 4x4 matrix; the URDF convention
    R = Rz(yaw) Ry(pitch) Rx(roll) gives the matrix back (gimbal lock included)."""
    pose = np.eye(4)
    pose[:3, :3] = rotation
    model = yourdfpy.Robot(
        name="r",
        links=[yourdfpy.Link(name="a"), yourdfpy.Link(name="b")],
        joints=[yourdfpy.Joint(name="j", type="fixed", parent="a", child="b", origin=pose)],
    )
    origin = ET.fromstring(yourdfpy_to_text(model).encode()).find("joint/origin")
    rpy = [float(x) for x in origin.get("rpy").split()]
    np.testing.assert_allclose(pin.rpy.rpyToMatrix(np.array(rpy)), rotation, atol=1e-12)


@pytest.mark.parametrize("direction", [(0, 0, 1), (0, 0, -1), (1, 0, 0), (0.3, -0.4, 0.5)])
def test_segment_rotation_takes_z_onto_direction(direction):
    d = np.asarray(direction, float) / np.linalg.norm(direction)
    rot = segment_rotation(d)
    np.testing.assert_allclose(rot @ [0.0, 0.0, 1.0], d, atol=1e-12)
    np.testing.assert_allclose(rot.T @ rot, np.eye(3), atol=1e-12)
    assert np.linalg.det(rot) == pytest.approx(1.0)


def test_table_limits_reach_the_robot(tmp_path):
    """Limits given in the DH table go through the URDF into Robot.limits; absent ones are
    the paper's [-180, 180] deg range and unbounded velocity and effort."""
    extra = "position_limit_deg = [-10.0, 20.0]\nvelocity_limit_deg_s = 5.0\neffort_limit_Nm = 300.0"
    urdf = ssrms_urdf_with_limits(tmp_path, 2, extra)
    limits = load_robot(urdf).limits
    np.testing.assert_allclose(limits.position_range_rad(2), np.radians([-10.0, 20.0]), rtol=1e-15)
    assert limits.velocity_rad_s[1] == pytest.approx(math.radians(5.0), rel=1e-15)
    assert limits.effort_Nm[1] == 300.0
    for k in (1, 3, 4, 5, 6, 7):
        assert limits.position_range_rad(k) == (-math.pi, math.pi)
    assert (
        np.isinf(np.delete(limits.velocity_rad_s, 1)).all() and np.isinf(np.delete(limits.effort_Nm, 1)).all()
    )


def test_urdf_check_cli_passes_on_main(capsys):
    assert main(["urdf", "--check"]) == 0


def test_urdf_check_fails_after_table_edit(tmp_path):
    table = tmp_path / "ssrms.toml"
    urdf = tmp_path / "ssrms.urdf"
    shutil.copy(ssrms_table_path(), table)
    assert main(["urdf", "--table", str(table), "--out", str(urdf)]) == 0
    assert main(["urdf", "--table", str(table), "--out", str(urdf), "--check"]) == 0
    text = table.read_text().replace("mass_kg = 70.0", "mass_kg = 71.0", 1)
    table.write_text(text)
    assert main(["urdf", "--table", str(table), "--out", str(urdf), "--check"]) == 1
    # the console entry point gives the same status
    proc = subprocess.run(
        [
            sys.executable,
            "-m",
            "fsjf",
            "urdf",
            "--table",
            str(table),
            "--out",
            str(urdf),
            "--check",
        ],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 1 and "stale" in proc.stderr


def test_generated_urdf_of_edited_table_loads(tmp_path):
    table = tmp_path / "t.toml"
    shutil.copy(ssrms_table_path(), table)
    table.write_text(table.read_text().replace("mass_kg = 70.0", "mass_kg = 71.0"))
    urdf = tmp_path / "t.urdf"
    main(["urdf", "--table", str(table), "--out", str(urdf)])
    robot = load_robot(urdf)
    assert robot.total_mass_kg() == pytest.approx(1e6 + 42.5 * 5 + 71.0 * 2)
