"""Diagnosing a recorded run: levels from its fault-free twin, the record's own rate."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import LIGHT_BASE

from fsjf.diagnosis.record import RecordSettings, diagnose_record, record_rate_hz
from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration
from fsjf.sim.events import simulate_with_events
from fsjf.sim.joint_modes import ModeEvent, ModeSchedule

T_END, RATE = 3.0, 100.0
AMPLITUDE = {2: 20.0, 3: -30.0, 4: 60.0, 5: -20.0, 6: 10.0, 7: 5.0}


@pytest.fixture(scope="module")
def robot():
    return load_robot("ssrms", **LIGHT_BASE)


def _record(robot, events, believed=True):
    q0 = make_configuration(robot, np.radians([-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0]))
    schedule = ModeSchedule.for_robot(robot, {1: "free"}, events, t_span=(0.0, T_END))

    def law(t, q, v, modes):  # a controller that never notices: commands joints 2..7
        return {k: a * np.cos(1.5 * t + k) for k, a in AMPLITUDE.items()}

    return simulate_with_events(
        robot, q0, np.zeros(robot.nv), (0.0, T_END), schedule, law, believed_active=range(2, 8),
        control_period_s=1.0 / RATE, t_eval=np.arange(int(T_END * RATE) + 1) / RATE, rtol=1e-10, atol=1e-10,
    )  # fmt: skip


@pytest.mark.slow  # two 3 s held-control runs: ~5 s; make test-slow (and .ci/run) runs it
def test_a_free_swinging_failure_is_found_on_its_joint_and_a_healthy_record_has_none(robot):
    failed = diagnose_record(robot, _record(robot, [ModeEvent(3, "free", t_s=1.0)]))
    (fault,) = failed.faults
    assert fault.joint == 3 and fault.kind == "free-swinging"
    assert 1.0 < fault.detected_s <= 1.1  # the loss is ~30 N m against a level below 0.2 N m
    assert abs(fault.fraction_lost - 1.0) < 0.02
    healthy = diagnose_record(robot, _record(robot, []))
    assert not healthy.faults and not healthy.base_alarms


def test_the_record_rate_and_bad_records(robot):
    record = _record(robot, [])
    assert record_rate_hz(record.t) == pytest.approx(RATE, rel=1e-9)
    with pytest.raises(InvalidArgumentError, match="rate_hz"):
        record_rate_hz(np.array([0.0, 0.1, 0.3]))
    with pytest.raises(InvalidArgumentError, match="rate_hz"):  # 30 Hz times are not among 100 Hz samples
        diagnose_record(robot, record, RecordSettings(rate_hz=30.0))
    record.tau_cmd = None
    with pytest.raises(InvalidArgumentError, match="tau_cmd"):
        diagnose_record(robot, record)
