"""Scenario ``[[events]]``, ``locked`` and ``[recovery]``: parsing, the schedule's checks as
ScenarioError, merging CLI / API events, ``--event T:J:MODE``."""

from __future__ import annotations

import math

import pytest

from fsjf.errors import InvalidArgumentError, ScenarioError
from fsjf.scenarios import load_scenario, scenario_from_dict
from fsjf.scenarios.events.event_spec import (
    check_events,
    event_as_dict,
    merge_events,
    mode_events,
    parse_cli_event,
)
from fsjf.sim.joint_modes import AngleReached, ModeEvent


def _pd(**extra) -> dict:
    data = {
        "name": "x",
        "kind": "pd",
        "duration_s": 10.0,
        "passive": [1],
        "q0_deg": [0.0] * 7,
        "pd": {"passive_target_deg": [-30.0], "kp": 0.1, "kd": 0.5},
    }
    data.update(extra)
    return data


def test_shipped_event_scenarios_parse():
    fail = load_scenario("fail-during-track")
    assert fail.events == ({"joint": 3, "becomes": "free", "t_s": 12.0},)
    assert fail.passive == (1,) and fail.base_mass_kg is None  # track-ee's joint 1, the Table 2 base
    lock = load_scenario("release-regulate-lock")
    assert lock.locked == (4,) and lock.passive == (4,)
    assert lock.events[0] == {"joint": 4, "becomes": "free", "t_s": 0.0}
    assert lock.events[1]["when"] == {"joint": 4, "angle_deg": -30.0, "within_deg": 0.05}
    assert lock.recovery["ee_target_m"] == (7.5, 4.0, 6.0)
    # the condition event is the band of ModeEvent.when_angle_reaches
    event = mode_events(lock.events)[1]
    assert isinstance(event.condition, AngleReached) and event.becomes == "locked"
    assert event.condition.target_rad == pytest.approx(math.radians(-30.0), abs=0)
    assert event.condition.tolerance_rad == pytest.approx(math.radians(0.05), abs=0)


@pytest.mark.parametrize(
    ("events", "locked", "needle"),
    [
        (
            [{"t_s": -1.0, "joint": 2, "becomes": "free"}],
            [],
            "events[0].t_s': -1.0 s is outside the run [0, 10]",
        ),
        ([{"t_s": 10.5, "joint": 2, "becomes": "free"}], [], "10.5 s is outside the run"),
        ([{"t_s": 1.0, "joint": 9, "becomes": "free"}], [], "events[0].joint=9"),
        ([{"t_s": 1.0, "joint": 0, "becomes": "free"}], [], "expected a joint number >= 1, got 0"),
        ([{"t_s": 1.0, "joint": 2, "becomes": "broken"}], [], "'broken' is not one of active, free, locked"),
        (
            [{"t_s": 1.0, "joint": 2, "becomes": "free"}, {"t_s": 1.0, "joint": 2, "becomes": "locked"}],
            [],
            "one event per joint and instant",
        ),
        ([{"t_s": 1.0, "joint": k, "becomes": "free"} for k in range(2, 8)], [], "no active joint"),
        ([{"t_s": 1.0, "joint": 1, "becomes": "free"}], [], "already 'free'"),
        ([{"t_s": 1.0, "joint": 2, "becomes": "free", "speed": 3}], [], "events[0].speed': unknown"),
        ([{"joint": 2, "becomes": "free"}], [], "exactly one of t_s"),
        (
            [{"joint": 2, "becomes": "locked", "when": {"joint": 2, "angle_deg": 0.0, "within_deg": 0.0}}],
            [],
            "within_deg': expected a tolerance > 0",
        ),
        ([{"joint": 2, "becomes": "locked", "when": {"joint": 2}}], [], "events[0].when'"),
        ([{"t_s": math.nan, "joint": 2, "becomes": "free"}], [], "expected a finite number"),
        ([], [2, 3, 4, 5, 6, 7], "no active joint"),
    ],
)
def test_bad_events_name_the_key(events, locked, needle):
    extra = {"events": events} | ({"locked": locked} if locked else {})
    with pytest.raises(ScenarioError) as info:
        scenario_from_dict(_pd(**extra), "bad.toml")
    assert "scenario bad.toml" in str(info.value) and needle in str(info.value), str(info.value)


def test_recovery_table_is_checked():
    with pytest.raises(ScenarioError, match="recovery.replan"):
        scenario_from_dict(_pd(recovery={"replan": "yes"}), "r.toml")
    with pytest.raises(ScenarioError, match="recovery.ee_target_m"):
        scenario_from_dict(_pd(recovery={"ee_target_m": [1.0, 2.0]}), "r.toml")
    with pytest.raises(ScenarioError, match="recovery.knot': unknown"):
        scenario_from_dict(_pd(recovery={"knot": 3}), "r.toml")


def test_extra_events_extend_and_replace_at_the_same_joint_and_time():
    mine = ({"joint": 3, "becomes": "free", "t_s": 12.0}, {"joint": 5, "becomes": "free", "t_s": 20.0})
    merged = merge_events(
        mine, [{"t_s": 12.0, "joint": 3, "becomes": "locked"}, ModeEvent(2, "free", t_s=30.0)], "s"
    )
    assert merged == (
        {"joint": 5, "becomes": "free", "t_s": 20.0},
        {"joint": 3, "becomes": "locked", "t_s": 12.0},
        {"joint": 2, "becomes": "free", "t_s": 30.0},
    )
    band = ModeEvent.when_angle_reaches(4, -30.0, 0.05)
    back = mode_events([event_as_dict(band)])[0]
    assert (
        back.condition == band.condition and back.becomes == band.becomes and back.direction == band.direction
    )
    with pytest.raises(InvalidArgumentError, match="timed events or ModeEvent.when_angle_reaches"):
        event_as_dict(ModeEvent(2, "free", condition=lambda t, q, v: t - 1.0))


def test_cli_event_text():
    assert parse_cli_event("12:3:free") == {"t_s": 12.0, "joint": 3, "becomes": "free"}
    assert parse_cli_event("0.5:7:locked") == {"t_s": 0.5, "joint": 7, "becomes": "locked"}
    for bad in ("12:3", "12:3:broken", "x:3:free", "12:3.5:free", "nan:3:free", "12:3:free:1"):
        with pytest.raises(InvalidArgumentError, match="--event"):
            parse_cli_event(bad)


def _cli_events_checked(*texts, duration_s=40.0):
    """The pd-regulate schedule with ``--event`` texts merged in, as fsjf run builds it."""
    scenario = load_scenario("pd-regulate")
    events = merge_events(scenario.events, [parse_cli_event(t) for t in texts], scenario.source)
    return check_events(events, scenario.passive, scenario.locked, 7, duration_s, scenario.source)


@pytest.mark.parametrize(
    ("texts", "bad", "needle"),
    [
        (["99:3:free"], "99:3:free", "with T in [0, 40] s and J in 1..7; 99 s is outside the run [0, 40] s"),
        (["12:9:free"], "12:9:free", "joint 9 is not in 1..7"),
        (["12:0:free"], "12:0:free", "J='0' is not a whole joint number >= 1"),
        (["12:3:broken"], "12:3:broken", "MODE='broken' is not a mode"),
        (["-1:3:free"], "-1:3:free", "T='-1' is not a time >= 0 s"),
        (["12-3-free"], "12-3-free", "T:J:MODE, e.g. 12:3:free"),
        (["12:3:free:1"], "12:3:free:1", "got 4 field(s)"),
        (["5:3:free", "5:3:locked"], "5:3:locked", "one event per joint and instant: --event '5:3:free'"),
        (["12:1:locked", "13:1:locked"], "13:1:locked", "after --event '12:1:locked'"),
    ],
)
def test_a_cli_event_error_names_the_option(texts, bad, needle):
    """Not "scenario pd-regulate.toml: key 'events[0].t_s'": the option, the text, what is allowed."""
    with pytest.raises(InvalidArgumentError) as info:
        _cli_events_checked(*texts)
    message = str(info.value)
    assert message.startswith(f"--event={bad!r} is not allowed: expected "), message
    assert needle in message and "events[" not in message and "scenario" not in message, message


def test_an_impossible_set_of_cli_events_names_them():
    with pytest.raises(ScenarioError) as info:
        _cli_events_checked(*(f"{k}:{k}:free" for k in range(2, 8)))
    assert "with --event '2:2:free', --event '3:3:free'" in str(info.value)
    assert "no active joint from t = 7 s on" in str(info.value)


def test_an_api_event_error_names_the_argument():
    scenario = load_scenario("pd-regulate")
    with pytest.raises(
        InvalidArgumentError, match=r"^events\[1\]=\{'t_s': 1.0, 'joint': 0.*joint: expected a joint"
    ):
        merge_events(
            scenario.events, [ModeEvent(2, "free", t_s=1.0), {"t_s": 1.0, "joint": 0, "becomes": "free"}], "s"
        )
    events = merge_events(scenario.events, [ModeEvent(2, "free", t_s=50.0)], scenario.source)
    with pytest.raises(
        InvalidArgumentError, match=r"^events\[0\]=ModeEvent.*50 s is outside the run \[0, 40\] s"
    ):
        check_events(events, scenario.passive, (), 7, 40.0, scenario.source)


def test_a_good_cli_event_passes_and_equals_its_plain_dict():
    schedule = _cli_events_checked("12:3:free", "20:3:locked")
    assert [(e.joint, e.becomes, e.t_s) for e in schedule.events] == [(3, "free", 12.0), (3, "locked", 20.0)]
