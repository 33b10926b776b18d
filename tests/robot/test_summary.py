"""The model summary agrees with the model it describes."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import PAPER_Q_DEG

from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration
from fsjf.robot.summary import ee_pose_world, model_summary


def test_summary_masses_and_locked(ssrms):
    robot = load_robot(locked={4: np.radians(-60.0), 7: 0.0})
    q = make_configuration(robot, np.radians(PAPER_Q_DEG[[0, 1, 2, 4, 5]]))
    s = model_summary(robot, q, np.radians(PAPER_Q_DEG))
    assert [j["q"] for j in s["joints"]] == pytest.approx(PAPER_Q_DEG) and s["joints"][3]["q_unit"] == "deg"
    assert s["nv"] == 11 and s["locked"] == {"4": pytest.approx(-60.0), "7": 0.0}
    assert sum(s["link_masses_kg"]) + s["base"]["mass_kg"] == pytest.approx(s["total_mass_kg"])
    # locking at the configuration's own angles leaves the ee where it was
    full_q = make_configuration(ssrms, np.radians(PAPER_Q_DEG))
    np.testing.assert_allclose(s["ee"]["position_m"], ee_pose_world(ssrms, full_q).translation, atol=1e-12)


#: The panda's position limits [rad], typed in from example-robot-data's panda.urdf.
PANDA_LIMITS_RAD = [
    (-2.8973, 2.8973),
    (-1.7628, 1.7628),
    (-2.8973, 2.8973),
    (-3.0718, -0.0698),
    (-2.8973, 2.8973),
    (-0.0175, 3.7525),
    (-2.8973, 2.8973),
]


def test_info_json_lists_the_panda_urdf_limits(capsys):
    import json

    from fsjf.cli import main

    assert main(["info", "--robot", "panda", "--json"]) == 0
    joints = json.loads(capsys.readouterr().out)["joints"]
    got = [(j["limits"]["lower_deg"], j["limits"]["upper_deg"]) for j in joints]
    np.testing.assert_allclose(got, np.degrees(PANDA_LIMITS_RAD), rtol=1e-15, atol=0)
    assert [j["limits"]["effort_Nm"] for j in joints] == [87, 87, 87, 87, 12, 12, 12]
    np.testing.assert_allclose(
        [j["limits"]["velocity_rad_s"] for j in joints], [2.175] * 4 + [2.61] * 3, rtol=1e-15
    )


def test_ssrms_summary_limits_are_the_papers_range(ssrms):
    """Section 5.2.1: [-180, 180] deg; the table gives no velocity or effort limits."""
    s = model_summary(ssrms, make_configuration(ssrms, np.zeros(7)), np.zeros(7))
    for j in s["joints"]:
        assert j["limits"]["lower_deg"] == -180.0 and j["limits"]["upper_deg"] == 180.0
        assert j["limits"]["velocity_deg_s"] is None and j["limits"]["effort_Nm"] is None
    locked = load_robot(locked={2: 0.0})
    s = model_summary(locked, make_configuration(locked, np.zeros(6)), np.zeros(7))
    assert s["joints"][1]["limits"] is None
