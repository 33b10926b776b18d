"""Simulation results: dense output, and ``.npz`` files that round-trip and refuse bad input."""

from __future__ import annotations

import json

import numpy as np
import pytest
from conftest import PAPER_Q_DEG, sinusoid_torque

from fsjf.coupling.partition import Partition
from fsjf.errors import FsjfError, InvalidArgumentError, ResultFileError
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration
from fsjf.sim.monitors import monitor
from fsjf.sim.results import RESULT_KEYS, NoDenseOutputError, load_result, save_result
from fsjf.sim.simulate import simulate_torque


@pytest.fixture(scope="module")
def robot(ssrms_light):
    return ssrms_light


def _from_rest(robot, t_span, **kwargs):
    """Joint 1 free-swinging from rest at the paper's configuration, sinusoidal torques on 2..7."""
    partition = Partition.for_robot(robot, [1])
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    return simulate_torque(robot, partition, q0, np.zeros(robot.nv), t_span, sinusoid_torque, **kwargs)


# -- dense output -------------------------------------------------------------------------
def test_state_at_outside_span(robot):
    res = _from_rest(robot, (0.0, 0.5))
    with pytest.raises(InvalidArgumentError):
        res.state_at(0.6)


# -- files --------------------------------------------------------------------------------
@pytest.fixture(scope="module")
def short_run(robot):
    return _from_rest(robot, (0.0, 2.0), t_eval=np.linspace(0, 2, 9), scenario="unit-test")


def test_save_load_round_trip(robot, short_run, tmp_path):
    path = save_result(tmp_path / "run.npz", short_run)
    with np.load(path, allow_pickle=False) as npz:
        assert sorted(npz.files) == sorted([*RESULT_KEYS, "tau_cmd"])
        meta = json.loads(str(npz["metadata"]))
    assert meta["passive"] == [1] and meta["active"] == [2, 3, 4, 5, 6, 7] and meta["scenario"] == "unit-test"
    assert meta["base_mass_kg"] == 100.0 and meta["mode"] == "torque"
    back = load_result(path, robot)
    for key in ("t", "q", "v", "tau", "tau_cmd"):
        assert np.array_equal(getattr(back, key), getattr(short_run, key)), key
    assert np.array_equal(back.tau_cmd, back.tau)  # torque mode: every command is applied
    assert back.status == short_run.status and back.message == short_run.message
    assert back.metadata == short_run.metadata and back.wall_s == short_run.wall_s
    with pytest.raises(NoDenseOutputError):
        back.state_at(1.0)
    mon = monitor(robot, back)
    assert np.allclose(mon["momentum"], monitor(robot, short_run)["momentum"])


def test_load_missing_and_corrupt_files(short_run, tmp_path):
    with pytest.raises(ResultFileError, match="no such file"):
        load_result(tmp_path / "nope.npz")
    junk = tmp_path / "junk.npz"
    junk.write_bytes(b"this is not a zip archive" * 10)
    with pytest.raises(ResultFileError):
        load_result(junk)
    good = save_result(tmp_path / "good.npz", short_run).read_bytes()
    truncated = tmp_path / "truncated.npz"
    truncated.write_bytes(good[: len(good) // 2])
    with pytest.raises(ResultFileError):
        load_result(truncated)


def test_load_missing_key_and_pickled_metadata(short_run, tmp_path):
    arrays = {"t": short_run.t, "q": short_run.q, "v": short_run.v, "tau": short_run.tau, "status": 0}
    np.savez(tmp_path / "missing.npz", **arrays)
    with pytest.raises(ResultFileError, match="message"):
        load_result(tmp_path / "missing.npz")
    np.savez(tmp_path / "pickled.npz", **arrays, message="ok", metadata=np.array([{"a": 1}], dtype=object))
    with pytest.raises(ResultFileError):
        load_result(tmp_path / "pickled.npz")


def test_load_rejects_wrong_robot(short_run, tmp_path):
    path = save_result(tmp_path / "run.npz", short_run)
    locked = load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100.0] * 3, locked={7: 0.0})
    with pytest.raises(ResultFileError, match="nq"):
        load_result(path, locked)


def test_errors_are_fsjf_errors():
    assert issubclass(NoDenseOutputError, FsjfError)


def test_load_result_refuses_a_robot_whose_urdf_changed_since_the_run(tmp_path):
    """The run's URDF is edited afterwards (a link 1 kg heavier): loading the result with the
    robot of the edited file is refused in one line naming both digests, unless forced; a
    file written the old way (no digest) loads as before."""
    import hashlib
    import shutil

    urdf = tmp_path / "arm.urdf"
    shutil.copy(load_robot().source, urdf)
    robot = load_robot(urdf, base_mass_kg=100.0, base_inertia_kg_m2=[100.0] * 3)
    path = save_result(tmp_path / "run.npz", _from_rest(robot, (0.0, 0.2)))
    assert load_result(path, robot).metadata["urdf_sha256"] == hashlib.sha256(urdf.read_bytes()).hexdigest()
    text = urdf.read_text()
    old_digest = hashlib.sha256(text.encode()).hexdigest()
    first_mass = text.index('<mass value="') + len('<mass value="')
    end = text.index('"', first_mass)
    urdf.write_text(text[:first_mass] + str(float(text[first_mass:end]) + 1.0) + text[end:])
    new_digest = hashlib.sha256(urdf.read_bytes()).hexdigest()
    edited = load_robot(urdf, base_mass_kg=100.0, base_inertia_kg_m2=[100.0] * 3)
    with pytest.raises(ResultFileError, match="changed since the run") as info:
        load_result(path, edited)
    message = str(info.value)
    assert new_digest[:12] in message and old_digest[:12] in message and "force=True" in message
    assert "\n" not in message
    assert load_result(path, edited, force=True).q.shape[1] == edited.nq
    assert load_result(path).q.shape[1] == robot.nq  # no robot: nothing to compare
    with np.load(path, allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in npz.files}
    meta = json.loads(str(arrays["metadata"]))
    del meta["urdf_sha256"], meta["urdf_text"]
    arrays["metadata"] = np.array(json.dumps(meta))
    np.savez(tmp_path / "old.npz", **arrays)
    assert load_result(tmp_path / "old.npz", edited).q.shape[1] == edited.nq


def test_a_file_without_commanded_torques_still_loads(robot, short_run, tmp_path):
    """Files written before fsjf recorded ``tau_cmd`` load with ``tau_cmd`` None; a
    ``tau_cmd`` of the wrong shape or with NaN is refused, naming it."""
    path = save_result(tmp_path / "run.npz", short_run)
    with np.load(path, allow_pickle=False) as npz:
        arrays = {k: npz[k] for k in RESULT_KEYS}
    np.savez(tmp_path / "old.npz", **arrays)
    old = load_result(tmp_path / "old.npz", robot)
    assert old.tau_cmd is None and np.array_equal(old.tau, short_run.tau)
    assert (
        save_result(tmp_path / "old-again.npz", old)
        and load_result(tmp_path / "old-again.npz").tau_cmd is None
    )
    bad = short_run.tau.copy()
    bad[2, 7] = np.nan
    for name, value in (("nan", bad), ("short", short_run.tau[:-1])):
        np.savez(tmp_path / f"{name}.npz", **arrays, tau_cmd=value)
        with pytest.raises(ResultFileError, match="tau_cmd"):
            load_result(tmp_path / f"{name}.npz")
