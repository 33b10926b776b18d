"""Joint-mode events of a scenario: the ``[[events]]`` tables, ``locked`` and ``[recovery]``.

TOML schema::

    locked = [j, ...]             joints whose brake holds them at the start (mode locked;
                                  optional); the other ``passive`` joints are free at the start

    [[events]]                    a timed event
    t_s = 12.0                    [s], in [0, duration_s]
    joint = 3                     1-based
    becomes = "free"              "active" | "free" | "locked"

    [[events]]                    a condition event: fires when the joint's angle comes
    becomes = "locked"            within within_deg of angle_deg (from either side)
    when = {joint = 4, angle_deg = -30.0, within_deg = 0.05}

    [recovery]                    (optional) what the run does after an event
    replan = true                 re-plan the rest of the task from the moving state (default)
    ee_target_m = [x, y, z]       [m] the ee target after the events (default: [plan]'s)
    knots, max_iterations         the re-plan's optimal-control settings

    [detect]                      (optional) the recovery starts when the momentum observer
                                  detects the failure (:mod:`~fsjf.scenarios.events.detect_spec`)

Events are plain dicts here (``{"joint", "becomes", "t_s"}`` or ``{"joint", "becomes",
"when": {"joint", "angle_deg", "within_deg"}}``); :func:`mode_events` turns them into
:class:`~fsjf.sim.joint_modes.ModeEvent` objects and :func:`check_events` runs
:class:`~fsjf.sim.joint_modes.ModeSchedule`'s checks (joint range, modes, one event per
joint and instant, a change of mode at every event, an active joint at every instant),
raising :class:`~fsjf.errors.ScenarioError` naming the source.

Events given on the command line (``--event T:J:MODE``) or to
:func:`~fsjf.scenarios.runner.run_scenario` (``events=``) EXTEND the scenario's: each is
added, except that a timed event of the same joint at the same time replaces the
scenario's (:func:`merge_events`).  Such an event remembers how the caller wrote it
(:class:`CallerEvent`), so that an error about it names ``--event '99:3:free'`` or
``events[0]``, not a key of the scenario file.
"""

from __future__ import annotations

import math
import re
from collections.abc import Iterable, Mapping
from typing import Any

from fsjf.errors import FsjfError, InvalidArgumentError, ScenarioError
from fsjf.scenarios.events.detect_spec import parse_detect
from fsjf.sim.joint_modes import JOINT_MODES, AngleReached, ModeEvent, ModeSchedule

EVENT_KEYS = ("t_s", "joint", "becomes", "when")
WHEN_KEYS = ("joint", "angle_deg", "within_deg")
RECOVERY_KEYS = ("replan", "ee_target_m", "knots", "max_iterations")


#: What ``--event`` takes, for its error messages.
CLI_EVENT_FORM = (
    "T:J:MODE, e.g. 12:3:free (at T [s] joint J becomes MODE, one of " + ", ".join(JOINT_MODES) + ")"
)


class CallerEvent(dict):
    """An event dict given to the run by its caller (``--event`` or ``events=``), not read
    from the scenario file.  Equal to the plain dict; ``name`` and ``value`` are how the
    caller wrote it (``"--event"`` and ``"99:3:free"``, or ``"events[0]"`` and the item),
    for error messages."""

    __slots__ = ("name", "value")

    def __init__(self, fields: Mapping, name: str, value: Any):
        super().__init__(fields)
        self.name, self.value = name, value

    def __reduce__(self):
        return (CallerEvent, (dict(self), self.name, self.value))

    @property
    def label(self) -> str:
        """``--event '99:3:free'`` or ``events[0]``."""
        return f"--event {self.value!r}" if self.name == "--event" else self.name


def _joint(source: str, key: str, value: Any) -> int:
    if isinstance(value, bool) or not isinstance(value, int) or value < 1:
        raise ScenarioError.for_key(source, key, f"expected a joint number >= 1, got {value!r}")
    return value


def _number(source: str, key: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
        raise ScenarioError.for_key(source, key, f"expected a finite number, got {value!r}")
    return float(value)


def parse_event(item: Any, source: str, key: str) -> dict:
    """One event table (or API dict) as a normalized dict; ``key`` names it in errors."""
    if isinstance(item, ModeEvent):
        return event_as_dict(item)
    if not isinstance(item, Mapping):
        raise ScenarioError.for_key(
            source, key, f"expected a table with {', '.join(EVENT_KEYS)}, got {item!r}"
        )
    for name in item:
        if name not in EVENT_KEYS:
            raise ScenarioError.for_key(source, f"{key}.{name}", f"unknown; allowed: {', '.join(EVENT_KEYS)}")
    for name in ("joint", "becomes"):
        if name not in item:
            raise ScenarioError.for_key(source, f"{key}.{name}", "missing")
    out = {"joint": _joint(source, f"{key}.joint", item["joint"]), "becomes": item["becomes"]}
    if out["becomes"] not in JOINT_MODES:
        raise ScenarioError.for_key(
            source, f"{key}.becomes", f"{out['becomes']!r} is not one of {', '.join(JOINT_MODES)}"
        )
    if ("t_s" in item) == ("when" in item):
        raise ScenarioError.for_key(
            source, key, "give exactly one of t_s (a time [s]) and when (a condition table)"
        )
    if "t_s" in item:
        out["t_s"] = _number(source, f"{key}.t_s", item["t_s"])
        return out
    when = item["when"]
    if not isinstance(when, Mapping) or set(when) != set(WHEN_KEYS):
        raise ScenarioError.for_key(
            source, f"{key}.when", f"expected {{{', '.join(WHEN_KEYS)}}}, got {when!r}"
        )
    within = _number(source, f"{key}.when.within_deg", when["within_deg"])
    if not within > 0.0:
        raise ScenarioError.for_key(
            source, f"{key}.when.within_deg", f"expected a tolerance > 0 deg, got {within!r}"
        )
    out["when"] = {
        "joint": _joint(source, f"{key}.when.joint", when["joint"]),
        "angle_deg": _number(source, f"{key}.when.angle_deg", when["angle_deg"]),
        "within_deg": within,
    }
    return out


def event_as_dict(event: ModeEvent) -> dict:
    """A :class:`ModeEvent` (timed, or :meth:`ModeEvent.when_angle_reaches`) as an event dict."""
    out = {"joint": event.joint, "becomes": event.becomes}
    if event.timed:
        out["t_s"] = event.t_s
    elif isinstance(event.condition, AngleReached):
        c = event.condition
        out["when"] = {
            "joint": c.joint,
            "angle_deg": math.degrees(c.target_rad),
            "within_deg": math.degrees(c.tolerance_rad),
        }
    else:
        raise InvalidArgumentError(
            "events", event, "timed events or ModeEvent.when_angle_reaches(...) (a scenario stores data)"
        )
    return out


def mode_events(events: Iterable[dict]) -> tuple[ModeEvent, ...]:
    """The :class:`ModeEvent` objects of normalized event dicts."""
    out = []
    for e in events:
        if "t_s" in e:
            out.append(ModeEvent(e["joint"], e["becomes"], t_s=e["t_s"]))
        else:
            w = e["when"]
            cond = AngleReached(w["joint"], math.radians(w["angle_deg"]), math.radians(w["within_deg"]))
            label = f"joint {w['joint']} within {w['within_deg']:g} deg of {w['angle_deg']:g} deg"
            out.append(ModeEvent(e["joint"], e["becomes"], condition=cond, direction=-1, label=label))
    return tuple(out)


def initial_modes(passive: Iterable[int], locked: Iterable[int]) -> dict[int, str]:
    """``{joint: mode}`` at the start: ``passive`` free, ``locked`` locked (others active)."""
    return {**{j: "free" for j in passive}, **{j: "locked" for j in locked}}


def check_events(
    events: tuple[dict, ...], passive, locked, n_joints: int, duration_s: float, source: str
) -> ModeSchedule:
    """The :class:`ModeSchedule` of the events over ``(0, duration_s)``, checked.

    Its errors (and a time outside the run) are :class:`ScenarioError` naming ``source``,
    or, for an event the caller gave (:class:`CallerEvent`), :class:`InvalidArgumentError`
    naming it as the caller wrote it (``--event '99:3:free'``, ``events[0]``).
    """
    callers = [e for e in events if isinstance(e, CallerEvent)]
    for e in callers:
        _check_caller_event(e, n_joints, duration_s)
    for i, e in enumerate(events):
        if "t_s" in e and not 0.0 <= e["t_s"] <= duration_s:
            raise ScenarioError.for_key(
                source, f"events[{i}].t_s", f"{e['t_s']!r} s is outside the run [0, {duration_s:g}] s"
            )
    try:
        return ModeSchedule(
            initial_modes(passive, locked), mode_events(events), n_joints=n_joints, t_span=(0.0, duration_s)
        )
    except FsjfError as exc:
        if not callers:
            raise ScenarioError(f"scenario {source}: events: {exc}") from exc
        index = re.fullmatch(r"events\[(\d+)\]", getattr(exc, "name", "") or "")
        culprit = events[int(index[1])] if index else None
        if isinstance(exc, InvalidArgumentError) and isinstance(culprit, CallerEvent):
            raise InvalidArgumentError(
                culprit.name, culprit.value, _caller_terms(exc.allowed, events)
            ) from None
        given = ", ".join(e.label for e in callers)
        raise ScenarioError(f"scenario {source} with {given}: {_caller_terms(str(exc), events)}") from None


def parse_events(data: dict, source: str) -> tuple[tuple[dict, ...], tuple[int, ...], dict]:
    """``(events, locked, recovery)`` of a scenario table (structure checked; the schedule
    is checked by :func:`check_events` once the number of joints is known); a ``[detect]``
    table becomes ``recovery["detect"]`` (its settings, defaults filled in)."""
    raw = data.get("events", [])
    if not isinstance(raw, list):
        raise ScenarioError.for_key(source, "events", f"expected [[events]] tables, got {raw!r}")
    events = tuple(parse_event(item, source, f"events[{i}]") for i, item in enumerate(raw))
    locked_raw = data.get("locked", [])
    if not isinstance(locked_raw, list):
        raise ScenarioError.for_key(source, "locked", f"expected a list of joint numbers, got {locked_raw!r}")
    locked = tuple(_joint(source, "locked", j) for j in locked_raw)
    rec = data.get("recovery", {})
    if not isinstance(rec, dict):
        raise ScenarioError.for_key(source, "recovery", f"expected a table, got {rec!r}")
    recovery: dict = {}
    for key, value in rec.items():
        if key not in RECOVERY_KEYS:
            raise ScenarioError.for_key(
                source, f"recovery.{key}", f"unknown; allowed: {', '.join(RECOVERY_KEYS)}"
            )
        if key == "replan":
            if not isinstance(value, bool):
                raise ScenarioError.for_key(
                    source, "recovery.replan", f"expected true or false, got {value!r}"
                )
            recovery[key] = value
        elif key == "ee_target_m":
            if not isinstance(value, list) or len(value) != 3:
                raise ScenarioError.for_key(
                    source, "recovery.ee_target_m", f"expected 3 numbers [m], got {value!r}"
                )
            recovery[key] = tuple(_number(source, "recovery.ee_target_m", x) for x in value)
        else:
            if isinstance(value, bool) or not isinstance(value, int) or value < 1:
                raise ScenarioError.for_key(
                    source, f"recovery.{key}", f"expected a whole number >= 1, got {value!r}"
                )
            recovery[key] = value
    detect = parse_detect(data.get("detect"), source)
    if detect is not None:
        recovery["detect"] = detect
    return events, locked, recovery


def merge_events(scenario_events: tuple[dict, ...], extra: Iterable[Any], source: str) -> tuple[dict, ...]:
    """The scenario's events extended by ``extra`` (ModeEvent objects or event dicts); a timed
    extra event of the same joint and time replaces the scenario's."""
    added = [_caller_event(e, source, i) for i, e in enumerate(extra or ())]
    if not added:
        return tuple(scenario_events)
    keys = {(e["joint"], e["t_s"]) for e in added if "t_s" in e}
    kept = [e for e in scenario_events if not ("t_s" in e and (e["joint"], e["t_s"]) in keys)]
    return (*kept, *added)


def _caller_event(item: Any, source: str, index: int) -> CallerEvent:
    """One extra event (``--event``'s :class:`CallerEvent`, an event dict or a ModeEvent)
    normalized; an error names ``events[index]`` (the ``events=`` argument)."""
    if isinstance(item, CallerEvent):
        return CallerEvent(parse_event(dict(item), source, item.name), item.name, item.value)
    name = f"events[{index}]"
    try:
        return CallerEvent(parse_event(item, source, name), name, item)
    except ScenarioError as exc:
        where = exc.key[len(name) + 1 :] or "the event"
        raise InvalidArgumentError(
            name,
            item,
            f"an event {{joint, becomes, t_s}} or {{joint, becomes, when}} ({where}: {exc.reason})",
        ) from None


def _check_caller_event(e: CallerEvent, n_joints: int, duration_s: float) -> None:
    """A time in the run and joint numbers in 1..n_joints, in the caller's terms."""
    problems = []
    if "t_s" in e and not 0.0 <= e["t_s"] <= duration_s:
        problems.append(f"{e['t_s']:g} s is outside the run [0, {duration_s:g}] s")
    joints = [e["joint"]] + ([e["when"]["joint"]] if "when" in e else [])
    problems += [f"joint {j} is not in 1..{n_joints}" for j in joints if not 1 <= j <= n_joints]
    if not problems:
        return
    if e.name == "--event":
        allowed = f"{CLI_EVENT_FORM} with T in [0, {duration_s:g}] s and J in 1..{n_joints}"
    else:
        allowed = f"an event with t_s in [0, {duration_s:g}] s and joint numbers in 1..{n_joints}"
    raise InvalidArgumentError(e.name, e.value, f"{allowed}; {' and '.join(problems)}")


def _caller_terms(text: str, events: tuple[dict, ...]) -> str:
    """``text`` (a :class:`ModeSchedule` message) with each ``events[k]`` (an index into the
    merged events) said as the caller wrote it, or as "a scenario event"."""

    def say(match: re.Match) -> str:
        e = events[int(match[1])]
        return e.label if isinstance(e, CallerEvent) else "a scenario event"

    return re.sub(r"events\[(\d+)\]", say, text)


def parse_cli_event(text: str) -> CallerEvent:
    """``T:J:MODE`` (e.g. ``12:3:free``: at 12 s joint 3 becomes free) as an event dict.

    Raises:
        InvalidArgumentError naming ``--event`` and the text.
    """
    parts = str(text).split(":")
    if len(parts) != 3:
        raise InvalidArgumentError("--event", text, f"{CLI_EVENT_FORM}; got {len(parts)} field(s)")
    try:
        t_s = float(parts[0])
    except ValueError:
        t_s = math.nan
    if not (math.isfinite(t_s) and t_s >= 0.0):
        raise InvalidArgumentError("--event", text, f"{CLI_EVENT_FORM}; T={parts[0]!r} is not a time >= 0 s")
    try:
        joint = int(parts[1])
    except ValueError:
        joint = 0
    if joint < 1:
        raise InvalidArgumentError(
            "--event", text, f"{CLI_EVENT_FORM}; J={parts[1]!r} is not a whole joint number >= 1"
        )
    if parts[2] not in JOINT_MODES:
        raise InvalidArgumentError("--event", text, f"{CLI_EVENT_FORM}; MODE={parts[2]!r} is not a mode")
    return CallerEvent({"t_s": t_s, "joint": joint, "becomes": parts[2]}, "--event", text)


__all__ = [
    "CLI_EVENT_FORM",
    "CallerEvent",
    "check_events",
    "event_as_dict",
    "initial_modes",
    "merge_events",
    "mode_events",
    "parse_cli_event",
    "parse_event",
    "parse_events",
]
