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
    s = model_summary(robot, q, PAPER_Q_DEG)
    assert s["nv"] == 11 and s["locked"] == {"4": pytest.approx(-60.0), "7": 0.0}
    assert sum(s["link_masses_kg"]) + s["base"]["mass_kg"] == pytest.approx(s["total_mass_kg"])
    # locking at the configuration's own angles leaves the ee where it was
    full_q = make_configuration(ssrms, np.radians(PAPER_Q_DEG))
    np.testing.assert_allclose(s["ee"]["position_m"], ee_pose_world(ssrms, full_q).translation, atol=1e-12)
