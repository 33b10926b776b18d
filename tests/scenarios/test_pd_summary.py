"""summary["pd"]: the physics against the closed form of e'' + K_D e' + K_P e = 0, per joint unit."""

from __future__ import annotations

from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pytest

from fsjf.coupling.partition import Partition
from fsjf.motion.passive_pd import pd_error_closed_form
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration
from fsjf.scenarios.pd_summary import pd_summary

ARM4 = Path(__file__).parents[1] / "data" / "arm4_prismatic.urdf"  # joint 3 prismatic
TABLE = {"kp": 1.0, "kd": 2.0, "settle_band_deg": 0.1, "settle_band_m": 0.001}


def _physics(robot, joint, q0, target, offset=0.0):
    """A record whose passive joint follows the closed form (plus ``offset`` from t = 5 s)."""
    t = np.linspace(0.0, 12.0, 361)
    error = pd_error_closed_form(t, target - q0[robot.q_index(joint)], 0.0, TABLE["kp"], TABLE["kd"])
    q = np.repeat(q0[None, :], len(t), axis=0)
    q[:, robot.q_index(joint)] = target - error + np.where(t >= 5.0, offset, 0.0)
    return SimpleNamespace(t=t, q=q)


def test_a_prismatic_joint_on_the_closed_form_is_reported_in_metres():
    robot = load_robot(str(ARM4))
    q0 = make_configuration(robot, np.zeros(4))
    summary = pd_summary(
        robot, Partition.for_robot(robot, [3]), _physics(robot, 3, q0, 0.1), q0, np.array([0.1]), TABLE
    )
    [deviation] = summary["closed_form_max_deviation"]
    assert deviation["unit"] == "m" and deviation["max"] < 1e-12
    assert summary["settle_band"] == [{"joint": 3, "unit": "m", "band": 0.001}]
    assert summary["settling_time_s"] == summary["closed_form_settling_time_s"]
    # e(t) = e0 (1 + t) exp(-t) (critical damping): the first time |e| stays below 1 mm
    t = np.linspace(0.0, 12.0, 361)
    e = 0.1 * (1 + t) * np.exp(-t)
    assert summary["settling_time_s"][0] == pytest.approx(t[np.argmax(e < 0.001)], abs=1e-9)


def test_a_revolute_joint_off_the_closed_form_shows_its_deviation_in_degrees():
    robot = load_robot()
    q0 = make_configuration(robot, np.radians([-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0]))
    target = np.radians(-30.0)
    physics = _physics(robot, 1, q0, target, offset=np.radians(0.5))
    summary = pd_summary(robot, Partition.for_robot(robot, [1]), physics, q0, np.array([target]), TABLE)
    [deviation] = summary["closed_form_max_deviation"]
    assert deviation["unit"] == "deg" and deviation["max"] == pytest.approx(0.5, abs=1e-9)
    assert summary["settling_time_s"] == [None]  # 0.5 deg off for good: never inside 0.1 deg
