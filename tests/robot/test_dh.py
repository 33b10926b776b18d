"""DH tables: the shipped one is Tables 1-2 exactly; bad tables are refused by name."""

from __future__ import annotations

import math

import numpy as np
import pytest
from fsjf.robots import ssrms_table_path

from fsjf.errors import InvalidInertiaError, InvalidMassError, RobotFileError
from fsjf.robot.dh import dh_fixed_transform, dh_robot_from_dict, load_dh_table

TABLE_2_MASSES = [42.5, 42.5, 70, 70, 42.5, 42.5, 42.5]


def test_shipped_table_is_the_paper():
    robot = load_dh_table(ssrms_table_path())
    assert robot.n_joints == 7
    assert [r.mass_kg for r in robot.rows] == TABLE_2_MASSES
    assert [round(math.degrees(r.theta_offset_rad)) for r in robot.rows] == [
        180,
        -90,
        0,
        0,
        0,
        90,
        180,
    ]
    assert [r.d_m for r in robot.rows] == [1.1, 0.5, 0.5, 0.5, 0.5, 0.5, 1.1]
    np.testing.assert_array_equal(robot.rows[2].inertia_kg_m2, np.diag([0.0875, 145.8333, 145.8333]))
    np.testing.assert_array_equal(robot.rows[6].centroid_m, [0, 0, 0.55])
    assert robot.base_mass_kg == 1e6


def test_fixed_transform_is_rotx_transx_rotz_transz():
    row = load_dh_table(ssrms_table_path()).rows[1]  # alpha=-90, theta=-90, d=0.5
    t = dh_fixed_transform(row)
    np.testing.assert_allclose(t[:3, 3], [0.0, 0.5, 0.0], atol=1e-15)  # -sin(-90) * 0.5 along y
    np.testing.assert_allclose(t[:3, 2], [0.0, 1.0, 0.0], atol=1e-15)  # z_2 = y_1


def _table(**override):
    data = {
        "name": "t",
        "base": {"mass_kg": 10.0, "inertia_diag_kg_m2": [1, 1, 1]},
        "joint": [
            {
                "number": 1,
                "alpha_prev_deg": 0,
                "a_prev_m": 0,
                "theta_offset_deg": 0,
                "d_m": 1,
                "mass_kg": 1.0,
                "inertia_diag_kg_m2": [1, 1, 1],
                "centroid_m": [0, 0, 0.5],
            }
        ],
    }
    data["joint"][0].update(override)
    return data


def test_bad_tables_are_refused():
    with pytest.raises(InvalidMassError, match="mass_kg"):
        dh_robot_from_dict(_table(mass_kg=-1.0))
    with pytest.raises(InvalidInertiaError, match="positive definite"):
        dh_robot_from_dict(_table(inertia_diag_kg_m2=[1, 0, 1]))
    with pytest.raises(InvalidInertiaError, match="triangle"):
        dh_robot_from_dict(_table(inertia_diag_kg_m2=[1, 1, 5]))
    data = _table()
    del data["joint"][0]["d_m"]
    with pytest.raises(RobotFileError, match="d_m"):
        dh_robot_from_dict(data)


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(RobotFileError, match="no such file"):
        load_dh_table(tmp_path / "nope.toml")
    bad = tmp_path / "bad.toml"
    bad.write_text("name = [unclosed")
    with pytest.raises(RobotFileError):
        load_dh_table(bad)
