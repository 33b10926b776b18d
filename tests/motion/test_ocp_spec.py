"""OcpTask / OcpWeights validation: every bad field is refused by name."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsjf.errors import InvalidArgumentError
from fsjf.motion.ocp_spec import OcpTask, OcpWeights


def _task(**kw):
    base = {"duration_s": 20.0, "knots": 40, "passive_targets_rad": {1: math.radians(-30.0)}}
    base.update(kw)
    return OcpTask(**base)


@pytest.mark.parametrize(
    "kw, field",
    [
        ({"knots": 0}, "knots"),
        ({"knots": -3}, "knots"),
        ({"knots": 2.5}, "knots"),
        ({"knots": None, "knot_interval_s": 0.0}, "knot_interval_s"),
        ({"knots": None, "knot_interval_s": -0.1}, "knot_interval_s"),
        ({"knots": None, "knot_interval_s": 25.0}, "knot_interval_s"),
        ({"knots": None, "knot_interval_s": 0.3}, "knot_interval_s"),  # does not divide 20 s
        ({"ee_target_m": [4.0, float("nan"), 3.0]}, "ee_target_m"),
        ({"passive_targets_rad": {1: float("nan")}}, "passive_targets_rad"),
        ({"integrator": "midpoint"}, "integrator"),
        ({"tau_max_Nm": 0.0}, "tau_max_Nm"),
        ({"velocity_bound_rad_s": -1.0}, "velocity_bound_rad_s"),
        ({"max_iterations": 0}, "max_iterations"),
        ({"duration_s": 0.0}, "duration_s"),
        ({"ee_path": lambda t: [0.0, float("nan"), 0.0]}, "ee_path"),
        ({"ee_target_rotation": 2.0 * np.eye(3)}, "ee_target_rotation"),
        ({"ee_target_rotation": -np.eye(3)}, "ee_target_rotation"),  # det -1: a reflection
        ({"ee_rotation_path": lambda t: np.zeros((3, 3))}, "ee_rotation_path"),
        ({"ee_rotation_path": np.eye(3)}, "ee_rotation_path"),
    ],
)
def test_task_validation_names_the_field(kw, field):
    with pytest.raises(InvalidArgumentError, match=field.replace(".", r"\.")):
        _task(**kw)


def test_negative_weight_is_refused():
    with pytest.raises(InvalidArgumentError, match=r"weights\.control"):
        OcpWeights(control=-1.0)


def test_knot_interval_sets_the_knots():
    task = _task(knots=None, knot_interval_s=0.5)
    assert task.knots == 40 and task.knot_interval_s == 0.5
    np.testing.assert_allclose(task.times, np.arange(41) * 0.5)
