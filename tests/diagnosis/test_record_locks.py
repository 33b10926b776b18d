"""A lock in a recorded run: the fault-free twin carries the brake's impulse (fsjf.diagnosis.record).

A brake stops a moving joint by an impulse J, ``M (v+ - v-) = e_k J``.  The twin, the same
motion with the commands equal to the applied torques, must hold it too; otherwise its
residual on the locked row jumps by about K_O J and that row's level hides the lock.
"""

from __future__ import annotations

import numpy as np
import pytest
from conftest import LIGHT_BASE
from test_record import RATE, _record

from fsjf.diagnosis.observer import momentum_residual
from fsjf.diagnosis.record import brake_impulses, diagnose_record, twin_torques
from fsjf.diagnosis.telemetry import sample_telemetry
from fsjf.robot.model import load_robot
from fsjf.sim.joint_modes import ModeEvent

GAIN = 5.0  # RecordSettings' default observer gain [1/s]


@pytest.fixture(scope="module")
def robot():
    return load_robot("ssrms", **LIGHT_BASE)


@pytest.fixture(scope="module", params=[1.0, 1.005], ids=["on-a-sample", "between-samples"])
def locked(robot, request):
    return request.param, _record(robot, [ModeEvent(4, "locked", t_s=request.param)])


def _twin_residual(robot, record, impulses):
    applied = record.tau.copy()
    applied[:, :6] = 0.0
    tel = sample_telemetry(record.t, record.q, record.v, applied, rate_hz=RATE)
    held = twin_torques(record.t, applied, record.v, tel.t, impulses)
    return momentum_residual(robot, tel.t, tel.q, tel.v, held, GAIN).r


@pytest.mark.slow  # two 3 s held-control runs with a lock: ~5 s; make test-slow (and .ci/run) runs it
def test_the_brake_impulse_is_the_velocity_jump_and_the_twin_holds_it(robot, locked):
    t_lock, record = locked
    ((t_s, impulse),) = brake_impulses(robot, record)
    assert t_s == pytest.approx(t_lock) and np.flatnonzero(impulse).tolist() == [robot.v_index(4)]
    row = robot.v_index(4)
    with_impulse = np.abs(_twin_residual(robot, record, [(t_s, impulse)])[:, row]).max()
    without = np.abs(_twin_residual(robot, record, [])[:, row]).max()
    # without it, the twin's residual on joint 4 takes the impulse's kick K_O J (decaying within
    # a sample: at least half of it is seen); with it, what is left is the held-torque model's error
    assert without >= 0.5 * GAIN * abs(impulse[row])
    assert with_impulse <= 0.02 * without


@pytest.mark.slow  # the same records (module fixture)
def test_a_lock_in_a_saved_record_is_found_as_a_lock(robot, locked):
    t_lock, record = locked
    report = diagnose_record(robot, record)
    (fault,) = report.faults
    assert fault.joint == 4 and fault.kind == "locked"
    assert t_lock < fault.detected_s <= t_lock + 0.1
    levels = report.thresholds.levels
    # joint 4's level is set by the observer's error like every other row's, not by the impulse
    assert levels[robot.v_index(4)] <= 2.0 * np.delete(levels, robot.v_index(4)).max()
