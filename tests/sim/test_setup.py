"""Checks of the simulators' arguments, one by one, and the metadata a run records.

The simulators' own tests (tests/test_simulate.py) check that simulate_torque and
simulate_motion refuse bad input; these check each piece directly.
"""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import PAPER_Q_DEG

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError, NonFiniteError, PartitionError, ShapeError, TimeSpanError
from fsjf.robot.state import make_configuration
from fsjf.sim.setup import (
    METHODS,
    SimulationSetup,
    check_callable,
    check_options,
    check_span,
    check_t_eval,
    check_vector,
)


def test_check_vector_accepts_a_flat_sequence_and_names_bad_values():
    assert np.array_equal(check_vector("x", [1.0, 2.0], 2), [1.0, 2.0])
    assert check_vector("x", 3.0, 1).shape == (1,)
    with pytest.raises(ShapeError, match="x"):
        check_vector("x", np.zeros((2, 2)), 4)
    with pytest.raises(NonFiniteError) as info:
        check_vector("x", [0.0, np.inf, np.nan], 3)
    assert info.value.indices == [1, 2]
    with pytest.raises(InvalidArgumentError, match="3 real numbers"):
        check_vector("x", ["a", "b", "c"], 3)


def test_span_options_and_output_times():
    assert check_span([0.0, 2.5]) == (0.0, 2.5)
    with pytest.raises(TimeSpanError):
        check_span((2.0, 2.0))
    options = check_options(1e-9, 1e-8, "RK45", np.inf)
    assert options == {"rtol": 1e-9, "atol": 1e-8, "max_step": np.inf}
    with pytest.raises(InvalidArgumentError, match="DOP853"):
        check_options(1e-9, 1e-9, "Euler", np.inf)
    assert "DOP853" in METHODS
    with pytest.raises(InvalidArgumentError, match="max_step"):
        check_options(1e-9, 1e-9, "RK45", np.nan)
    assert check_t_eval(None, 0.0, 1.0) is None
    assert np.array_equal(check_t_eval([0.0, 0.5, 1.0], 0.0, 1.0), [0.0, 0.5, 1.0])
    with pytest.raises(InvalidArgumentError, match="t_eval"):
        check_t_eval([0.5, 1.5], 0.0, 1.0)
    with pytest.raises(InvalidArgumentError, match="t_eval"):
        check_t_eval([], 0.0, 1.0)


def test_check_callable():
    check_callable("f", print, "a callable")
    with pytest.raises(InvalidArgumentError, match="f"):
        check_callable("f", 3.0, "a callable")


def test_setup_normalizes_the_state_and_records_strict_json_metadata(ssrms_light):
    robot = ssrms_light
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG), [1.0, 0.0, 0.0], [0.1, 0.2, 0.3])
    scaled = q0.copy()
    scaled[3:7] *= 2.0
    part = Partition.for_robot(robot, [1, 4])
    v0 = np.zeros(robot.nv)
    setup = SimulationSetup.check(
        robot, part, scaled, v0, (0.0, 1.0), 1e-9, 1e-9, "DOP853", None, np.inf, "demo"
    )
    assert np.allclose(setup.q0, q0, rtol=0.0, atol=1e-15)
    assert setup.v0 is not v0 and np.array_equal(setup.v0, v0)  # a copy
    meta = setup.metadata("torque")
    assert meta["passive"] == [1, 4] and meta["active"] == [2, 3, 5, 6, 7] and meta["locked"] == []
    assert meta["mode"] == "torque" and meta["scenario"] == "demo" and meta["method"] == "DOP853"
    assert meta["max_step"] is None  # inf is not strict JSON
    assert json.loads(json.dumps(meta, allow_nan=False)) == meta


def test_setup_refuses_a_partition_of_another_model(light_locked, ssrms_light):
    robot = ssrms_light
    part = Partition.for_robot(light_locked, [1])
    q0, v0 = make_configuration(robot, np.zeros(7)), np.zeros(robot.nv)
    with pytest.raises(PartitionError):
        SimulationSetup.check(robot, part, q0, v0, (0.0, 1.0), 1e-9, 1e-9, "DOP853", None, np.inf, None)


@pytest.mark.parametrize("name", ["ssrms", "ur5"])
def test_metadata_records_the_urdf_so_that_a_result_travels(tmp_path, monkeypatch, name):
    """The absolute path (also for a URDF given by a relative path), the digest the global
    report carries (robot_identity) and the text, byte for byte."""
    import hashlib
    import shutil
    from pathlib import Path

    from fsjf.robot.model import load_robot
    from fsjf.robot.summary import robot_identity
    from fsjf.sim.setup import metadata

    shipped = load_robot(name)
    shutil.copy(shipped.source, tmp_path / "arm.urdf")
    monkeypatch.chdir(tmp_path)
    for robot in (shipped, load_robot("arm.urdf", ee_frame=shipped.ee_frame)):
        meta = metadata(
            robot, Partition.for_robot(robot, [2]), "torque", None, check_options(1e-9, 1e-9, "RK45", 1.0)
        )
        raw = Path(robot.source).read_bytes()
        assert Path(meta["robot"]).is_absolute() and Path(meta["robot"]).read_bytes() == raw
        assert meta["urdf_sha256"] == hashlib.sha256(raw).hexdigest() == robot_identity(robot)["urdf_sha256"]
        assert meta["urdf_text"].encode("utf-8") == raw and len(raw) < 30_000
    assert Path(meta["robot"]).samefile(tmp_path / "arm.urdf")
