"""Joint-mode schedules: what they accept, and a clear error for every bad schedule."""

from __future__ import annotations

import numpy as np
import pytest

from fsjf.errors import FsjfError, InvalidArgumentError, JointNumberError, PartitionError
from fsjf.sim.joint_modes import JOINT_MODES, AngleReached, ModeEvent, ModeSchedule

SPAN = (0.0, 20.0)


def schedule(initial=None, events=(), **kw):
    return ModeSchedule(initial, events, n_joints=kw.pop("n_joints", 7), t_span=kw.pop("t_span", SPAN), **kw)


def test_release_regulate_lock_schedule():
    """Joint 4's brake releases at t = 0; it locks within 0.05 deg of -30 deg."""
    lock = ModeEvent.when_angle_reaches(4, -30.0, 0.05)
    s = schedule({4: "locked"}, [ModeEvent(4, "free", t_s=0.0), lock])
    assert s.initial_modes == {
        1: "active",
        2: "active",
        3: "active",
        4: "locked",
        5: "active",
        6: "active",
        7: "active",
    }
    assert s.timed_events == (0,) and s.condition_events == (1,)
    assert lock.condition == AngleReached(4, np.radians(-30.0), np.radians(0.05))
    assert lock.becomes == "locked" and "0.05 deg of -30 deg" in lock.label
    # the band's two edges: entering from above fires at target + tol, from below at target - tol
    (down, up) = s.triggers(1, lambda k: 6 + k)
    q = np.zeros(14)
    q[10] = np.radians(-30.0 + 0.05)
    assert down.direction == -1 and down.function(0.0, q, None) == pytest.approx(0.0, abs=1e-15)
    q[10] = np.radians(-30.0 - 0.05)
    assert up.direction == 1 and up.function(0.0, q, None) == pytest.approx(0.0, abs=1e-15)
    q[10] = np.radians(-30.04)
    assert s.met_when_armed(1, lambda k: 6 + k, 0.0, q, None)
    q[10] = np.radians(-31.0)
    assert not s.met_when_armed(1, lambda k: 6 + k, 0.0, q, None)


def test_timed_events_are_ordered_by_time_then_joint():
    events = [ModeEvent(5, "free", t_s=3.0), ModeEvent(2, "locked", t_s=3.0), ModeEvent(3, "free", t_s=1.0)]
    assert schedule({}, events).timed_events == (2, 1, 0)
    assert set(JOINT_MODES) == {"active", "free", "locked"}


@pytest.mark.parametrize(
    ("kwargs", "error", "words"),
    [
        (
            {"events": [ModeEvent(3, "free", t_s=-1.0)]},
            InvalidArgumentError,
            ["events[0].t_s=-1.0", "[0, 20]"],
        ),
        ({"events": [ModeEvent(3, "free", t_s=25.0)]}, InvalidArgumentError, ["events[0].t_s=25.0", "span"]),
        ({"events": [ModeEvent(8, "free", t_s=1.0)]}, JointNumberError, ["events[0].joint=8", "1..7"]),
        ({"events": [ModeEvent(0, "free", t_s=1.0)]}, JointNumberError, ["events[0].joint=0"]),
        ({"initial": {9: "free"}}, JointNumberError, ["initial_modes key=9"]),
        ({"initial": {3: "broken"}}, InvalidArgumentError, ["initial_modes[3]='broken'", "'free'"]),
        (
            {"events": [ModeEvent(3, "free", t_s=2.0), ModeEvent(3, "locked", t_s=2.0)]},
            InvalidArgumentError,
            ["one event per joint and instant", "events[0]"],
        ),
        (
            {"initial": {3: "locked"}, "events": [ModeEvent(3, "locked", t_s=2.0)]},
            InvalidArgumentError,
            ["events[0]", "already 'locked'"],
        ),
        (
            {"events": [ModeEvent(3, "free", t_s=1.0), ModeEvent(3, "free", t_s=2.0)]},
            InvalidArgumentError,
            ["events[1]", "already 'free'", "events[0]"],
        ),
        ({"initial": {k: "free" for k in range(1, 8)}}, PartitionError, ["no active joint"]),
        (
            {"initial": {k: "free" for k in range(1, 7)}, "events": [ModeEvent(7, "locked", t_s=5.0)]},
            PartitionError,
            ["no active joint from t = 5 s"],
        ),
        (
            # joint 7 is the last active one; a condition could lock it at any time
            {
                "initial": {k: "free" for k in range(1, 7)},
                "events": [ModeEvent.when_angle_reaches(7, 10.0, 0.1)],
            },
            PartitionError,
            ["no active joint"],
        ),
        (
            # the condition can fire before the timed lock: a lock of a locked joint
            {
                "initial": {4: "free"},
                "events": [ModeEvent.when_angle_reaches(4, -30, 0.05), ModeEvent(4, "locked", t_s=5.0)],
            },
            InvalidArgumentError,
            ["events[1]", "already 'locked'", "events[0]"],
        ),
        (
            {"events": [ModeEvent(2, "free", t_s=1.0)], "joint_numbers": (1, 3, 4, 5, 6, 7)},
            JointNumberError,
            ["locked out"],
        ),
    ],
)
def test_bad_schedules_raise_clear_errors(kwargs, error, words):
    kwargs = dict(kwargs)
    with pytest.raises(error) as info:
        schedule(kwargs.pop("initial", None), kwargs.pop("events", ()), **kwargs)
    assert isinstance(info.value, FsjfError)
    message = str(info.value)
    assert "\n" not in message
    for word in words:
        assert word in message, message


def test_conditions_that_cannot_clash_are_accepted():
    # the release at t = 0 comes before the condition can fire: never a lock of a locked joint
    schedule({4: "locked"}, [ModeEvent(4, "free", t_s=0.0), ModeEvent.when_angle_reaches(4, -30, 0.05)])
    # two joints failing at different times leave joints active
    schedule({1: "free"}, [ModeEvent(3, "free", t_s=12.0), ModeEvent(5, "locked", t_s=13.0)])


def test_bad_events_raise_clear_errors():
    with pytest.raises(InvalidArgumentError, match="exactly one of t_s"):
        ModeEvent(3, "free")
    with pytest.raises(InvalidArgumentError, match="exactly one of t_s"):
        ModeEvent(3, "free", t_s=1.0, condition=lambda t, q, v: t)
    with pytest.raises(InvalidArgumentError, match="becomes='jammed'"):
        ModeEvent(3, "jammed", t_s=1.0)
    with pytest.raises(InvalidArgumentError, match="direction"):
        ModeEvent(3, "free", condition=lambda t, q, v: t, direction=2)
    with pytest.raises(InvalidArgumentError, match="callable"):
        ModeEvent(3, "free", condition=1.0)
    with pytest.raises(JointNumberError):
        ModeEvent("3", "free", t_s=1.0)
    with pytest.raises(InvalidArgumentError, match="tolerance_deg"):
        ModeEvent.when_angle_reaches(4, -30.0, 0.0)
    with pytest.raises(InvalidArgumentError, match="t_s"):
        ModeEvent(3, "free", t_s=float("nan"))
    with pytest.raises(InvalidArgumentError, match="ModeEvent"):
        schedule({}, ["3:free"])
    with pytest.raises(InvalidArgumentError, match="at most 4"):
        schedule(
            {},
            [
                ModeEvent(3, m, condition=lambda t, q, v: t)
                for m in ("free", "locked", "free", "active", "free")
            ],
        )
