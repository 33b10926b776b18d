"""Joint-mode schedules: joints that switch between active, free-swinging and locked mid-run.

Each chain joint in the model has a mode (:data:`JOINT_MODES`):

- ``active``: the controller's torque acts on it;
- ``free``: free-swinging, tau = 0 (an actuator failure);
- ``locked``: rigid at its current angle (a brake); its rate and acceleration are zero.

A :class:`ModeEvent` changes one joint's mode at a time ``t_s`` [s] or when a condition
``g(t, q, v) -> float`` (Pinocchio's layout, unit quaternion) crosses zero.  A
:class:`ModeSchedule` holds the modes at the start of the run and the events, and checks
them when it is built: times inside the run's span, joint numbers of joints in the model,
known modes, at most one timed event per joint and instant, and every mode sequence the
events can produce (a condition event may fire at any instant after the timed events of
the run's first instant, or never) changes the joint's mode at each event and leaves at
least one joint active at every instant.  :func:`fsjf.sim.events.simulate_with_events`
runs a schedule.
"""

from __future__ import annotations

import itertools
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fsjf.errors import InvalidArgumentError, JointNumberError, PartitionError
from fsjf.validation import as_finite_array

#: The modes of a chain joint.
JOINT_MODES = ("active", "free", "locked")
#: Most condition events one joint may have (the schedule checks every order they can fire in).
MAX_CONDITIONS_PER_JOINT = 4

#: ``g(t [s], q (nq,), v (nv,)) -> float``: a condition event fires where it crosses zero.
Condition = Callable[[float, np.ndarray, np.ndarray], float]


def _check_mode(name: str, mode: Any) -> str:
    if not isinstance(mode, str) or mode not in JOINT_MODES:
        raise InvalidArgumentError(name, mode, " or ".join(repr(m) for m in JOINT_MODES))
    return mode


@dataclass(frozen=True)
class AngleReached:
    """Condition of :meth:`ModeEvent.when_angle_reaches`: joint ``joint``'s angle within
    ``tolerance_rad`` of ``target_rad``.  It fires where the angle enters the band
    ``[target - tol, target + tol]`` from either side (two smooth zero crossings, so a step
    that carries the angle across the whole band still fires it, at the band's edge), or at
    once if the angle is already inside when the event is armed."""

    joint: int
    target_rad: float
    tolerance_rad: float


@dataclass(frozen=True)
class ModeEvent:
    """Joint ``joint`` (1-based) becomes ``becomes`` at ``t_s`` [s] or on ``condition``.

    Give exactly one of ``t_s`` and ``condition``.  ``condition`` is a callable
    ``g(t, q, v) -> float`` (Pinocchio's layout, unit quaternion) or an
    :class:`AngleReached`; the event fires at the first zero crossing of ``g`` in
    ``direction`` (``-1``: from positive to negative, ``+1``: the reverse, ``0``: either),
    each event at most once.  With ``direction`` -1 (+1) an event whose ``g`` is already
    <= 0 (>= 0) when it is armed (at the start, after the events of the first instant)
    fires at once.  ``label`` describes the event in the record.

    Attributes:
        joint: the joint number (1-based) whose mode changes.
        becomes: its new mode, one of :data:`JOINT_MODES`.
        t_s: the event time [s], or ``None`` for a condition event.
        condition: ``g(t [s], q (nq,), v (nv,)) -> float`` or an :class:`AngleReached`, or ``None``.
        direction: the zero crossing that fires it (-1, 0, +1).
        label: its description in the record.
    """

    joint: int
    becomes: str
    t_s: float | None = None
    condition: Condition | AngleReached | None = None
    direction: int = 0
    label: str = ""

    def __post_init__(self):
        if isinstance(self.joint, bool) or not isinstance(self.joint, (int, np.integer)):
            raise JointNumberError("ModeEvent.joint", self.joint, 0, "a joint number (an int, 1-based)")
        object.__setattr__(self, "joint", int(self.joint))
        _check_mode(f"ModeEvent(joint {self.joint}).becomes", self.becomes)
        if (self.t_s is None) == (self.condition is None):
            raise InvalidArgumentError(
                f"ModeEvent(joint {self.joint})",
                {"t_s": self.t_s, "condition": self.condition},
                "exactly one of t_s (a time [s]) and condition (a callable g(t, q, v))",
            )
        if self.t_s is not None:
            object.__setattr__(
                self, "t_s", float(as_finite_array(f"ModeEvent(joint {self.joint}).t_s", self.t_s, ()))
            )
        elif not isinstance(self.condition, AngleReached) and not callable(self.condition):
            raise InvalidArgumentError(
                f"ModeEvent(joint {self.joint}).condition", self.condition, "a callable g(t, q, v) -> float"
            )
        if self.direction not in (-1, 0, 1):
            raise InvalidArgumentError(
                f"ModeEvent(joint {self.joint}).direction", self.direction, "-1, 0 or 1"
            )

    @classmethod
    def when_angle_reaches(
        cls, joint: int, target_deg: float, tolerance_deg: float, becomes: str = "locked"
    ) -> ModeEvent:
        """The event "joint ``joint`` comes within ``tolerance_deg`` of ``target_deg``:
        it becomes ``becomes``" (see :class:`AngleReached`)."""
        target = float(as_finite_array("target_deg", target_deg, ()))
        tol = float(as_finite_array("tolerance_deg", tolerance_deg, ()))
        if not tol > 0.0:
            raise InvalidArgumentError("tolerance_deg", tolerance_deg, "a tolerance > 0 deg")
        band = AngleReached(int(joint), float(np.radians(target)), float(np.radians(tol)))
        label = f"joint {joint} within {tol:g} deg of {target:g} deg"
        return cls(joint, becomes, condition=band, direction=-1, label=label)

    @property
    def timed(self) -> bool:
        return self.t_s is not None

    def describe(self, index: int) -> str:
        when = f"t_s={self.t_s:g}" if self.timed else f"on {self.label or 'a condition'}"
        return f"events[{index}] (joint {self.joint} -> {self.becomes!r}, {when})"


@dataclass(frozen=True)
class Trigger:
    """One zero crossing that fires a condition event: ``function(t, q, v)`` crossing zero
    in ``direction`` (solve_ivp's convention)."""

    function: Condition
    direction: int


@dataclass(frozen=True, init=False)
class ModeSchedule:
    """Modes at the start and the events of one run, checked at construction.

    Args:
        initial_modes: ``{joint number: mode}``; joints left out are ``active``.
        events: the :class:`ModeEvent` list (any order; timed events are applied in time
            order, several at one instant in joint order).
        n_joints: the arm's number of joints n (numbers 1..n).
        t_span: ``(t0, t1)`` [s] of the run; every ``t_s`` must lie in it.
        joint_numbers: the joints in the model (default 1..n; joints locked out of the
            model by ``load_robot(locked=...)`` have no mode).

    Raises:
        JointNumberError: a joint out of range or not in the model.
        InvalidArgumentError: an unknown mode, a time outside the span, two timed events of
            one joint at one instant, more than :data:`MAX_CONDITIONS_PER_JOINT` condition
            events of one joint, or an event that can find its joint already in the mode
            it sets (e.g. a lock of a locked joint), naming the events.
        PartitionError: no active joint at the start, or an event sequence the schedule can
            produce that leaves no joint active.

    Attributes:
        initial_modes: ``{joint number: mode}`` of every model joint at the start.
        events: the :class:`ModeEvent` tuple, as given.
        n_joints: the arm's number of joints n.
        t_span: ``(t0, t1)`` [s].
        joint_numbers: the joints in the model.
    """

    initial_modes: Mapping[int, str]
    events: tuple[ModeEvent, ...]
    n_joints: int
    t_span: tuple[float, float]
    joint_numbers: tuple[int, ...] = ()
    _order: tuple[int, ...] = field(default=(), repr=False)

    def __init__(
        self,
        initial_modes: Mapping[int, str] | None,
        events: Sequence[ModeEvent] = (),
        *,
        n_joints: int,
        t_span: Any,
        joint_numbers: Sequence[int] | None = None,
    ):
        numbers = tuple(range(1, int(n_joints) + 1)) if joint_numbers is None else tuple(joint_numbers)
        span = as_finite_array("t_span", t_span, (2,))
        t0, t1 = float(span[0]), float(span[1])
        if not t1 > t0:
            raise InvalidArgumentError("t_span", (t0, t1), "(t0, t1) with t1 > t0 [s]")
        modes = {k: "active" for k in numbers}
        if initial_modes is not None and not isinstance(initial_modes, Mapping):
            raise InvalidArgumentError("initial_modes", initial_modes, "a mapping {joint number: mode}")
        for joint, mode in (initial_modes or {}).items():
            _check_joint("initial_modes key", joint, numbers, int(n_joints))
            modes[int(joint)] = _check_mode(f"initial_modes[{joint}]", mode)
        if "active" not in modes.values():
            raise PartitionError(f"initial_modes {modes} leave no active joint: at least one must be active")
        events = tuple(events)
        for i, event in enumerate(events):
            if not isinstance(event, ModeEvent):
                raise InvalidArgumentError(f"events[{i}]", event, "a ModeEvent")
            _check_joint(f"events[{i}].joint", event.joint, numbers, int(n_joints))
            if event.timed and not t0 <= event.t_s <= t1:
                raise InvalidArgumentError(
                    f"events[{i}].t_s", event.t_s, f"a time in the run's span [{t0:g}, {t1:g}] s"
                )
            if isinstance(event.condition, AngleReached) and event.condition.joint not in numbers:
                _check_joint(f"events[{i}].condition joint", event.condition.joint, numbers, int(n_joints))
        timed = [i for i in range(len(events)) if events[i].timed]
        order = tuple(sorted(timed, key=lambda i: (events[i].t_s, events[i].joint, i)))
        for a, b in itertools.pairwise(order):
            if events[a].t_s == events[b].t_s and events[a].joint == events[b].joint:
                raise InvalidArgumentError(
                    f"events[{b}]",
                    events[b].describe(b),
                    f"one event per joint and instant: {events[a].describe(a)} is at the same time",
                )
        object.__setattr__(self, "initial_modes", modes)
        object.__setattr__(self, "events", events)
        object.__setattr__(self, "n_joints", int(n_joints))
        object.__setattr__(self, "t_span", (t0, t1))
        object.__setattr__(self, "joint_numbers", numbers)
        object.__setattr__(self, "_order", order)
        _check_sequences(self)

    @classmethod
    def for_robot(cls, robot, initial_modes=None, events=(), *, t_span) -> ModeSchedule:
        """The schedule for ``robot``'s joints (a :class:`~fsjf.robot.model.Robot`)."""
        return cls(
            initial_modes, events, n_joints=robot.n_joints, t_span=t_span, joint_numbers=robot.joint_numbers
        )

    @property
    def timed_events(self) -> tuple[int, ...]:
        """Indices into ``events`` of the timed events, in the order they are applied."""
        return self._order

    @property
    def condition_events(self) -> tuple[int, ...]:
        """Indices into ``events`` of the condition events."""
        return tuple(i for i, e in enumerate(self.events) if not e.timed)

    def triggers(self, index: int, q_index: Callable[[int], int]) -> tuple[Trigger, ...]:
        """The zero crossings that fire condition event ``index``; ``q_index(joint)`` gives
        a joint's index into q."""
        event = self.events[index]
        cond = event.condition
        if isinstance(cond, AngleReached):
            k, target, tol = q_index(cond.joint), cond.target_rad, cond.tolerance_rad
            return (
                Trigger(lambda t, q, v: q[k] - target - tol, -1),  # enters from above
                Trigger(lambda t, q, v: q[k] - target + tol, 1),  # enters from below
            )
        return (Trigger(cond, event.direction),)

    def met_when_armed(self, index: int, q_index: Callable[[int], int], t, q, v) -> bool:
        """Whether condition event ``index`` fires at once when armed at ``(t, q, v)``."""
        event = self.events[index]
        if isinstance(event.condition, AngleReached):
            c = event.condition
            return abs(q[q_index(c.joint)] - c.target_rad) <= c.tolerance_rad
        g = float(event.condition(t, q.copy(), v.copy()))
        return g == 0.0 or event.direction * g > 0.0


def _check_joint(name: str, joint: Any, numbers: tuple[int, ...], n_joints: int) -> None:
    if isinstance(joint, bool) or not isinstance(joint, (int, np.integer)) or not 1 <= joint <= n_joints:
        raise JointNumberError(name, joint, n_joints)
    if int(joint) not in numbers:
        raise JointNumberError(
            name, joint, n_joints, f"a joint in the model (one of {list(numbers)}; the others are locked out)"
        )


def _joint_histories(schedule: ModeSchedule, joint: int):
    """Every order the events of ``joint`` can be applied in: lists of event indices (timed
    events in time order, any subset of its condition events interleaved anywhere after
    the timed events of the run's first instant)."""
    timed = [i for i in schedule.timed_events if schedule.events[i].joint == joint]
    conds = [i for i in schedule.condition_events if schedule.events[i].joint == joint]
    if len(conds) > MAX_CONDITIONS_PER_JOINT:
        raise InvalidArgumentError(
            f"events of joint {joint}",
            f"<{len(conds)} condition events>",
            f"at most {MAX_CONDITIONS_PER_JOINT}",
        )
    # timed events of the first instant always come first
    head = [i for i in timed if schedule.events[i].t_s == schedule.t_span[0]]
    tail = timed[len(head) :]
    for r in range(len(conds) + 1):
        for chosen in itertools.permutations(conds, r):
            n = len(tail) + r
            for slots in itertools.combinations(range(n), r):
                seq, ci, ti = [], 0, 0
                for pos in range(n):
                    if pos in slots:
                        seq.append(chosen[ci])
                        ci += 1
                    else:
                        seq.append(tail[ti])
                        ti += 1
                yield head + seq


def _check_sequences(schedule: ModeSchedule) -> None:
    """Every history changes its joint's mode at each event; at every instant some joint can be active."""
    events = schedule.events
    # possible[joint][m]: modes the joint can be in after m of its timed events
    possible: dict[int, dict[int, set[str]]] = {}
    for joint in schedule.joint_numbers:
        possible[joint] = {}
        for history in _joint_histories(schedule, joint):
            mode, m, fired = schedule.initial_modes[joint], 0, []
            possible[joint].setdefault(0, set()).add(mode)
            for i in history:
                if events[i].becomes == mode:
                    before = " then ".join(events[k].describe(k) for k in fired) or "the initial modes"
                    raise InvalidArgumentError(
                        f"events[{i}]",
                        events[i].describe(i),
                        f"a change of mode, but joint {joint} is already {mode!r} by then (after {before})"
                        + (
                            "; condition events may fire at any time"
                            if any(not events[k].timed for k in fired)
                            else ""
                        ),
                    )
                mode = events[i].becomes
                fired.append(i)
                m += events[i].timed
                possible[joint].setdefault(m, set()).add(mode)
    instants = sorted({events[i].t_s for i in schedule.timed_events})
    intervals = ([schedule.t_span[0]] if not instants or instants[0] > schedule.t_span[0] else []) + instants
    for start in intervals:
        options = {}
        for joint in schedule.joint_numbers:
            m = sum(1 for i in schedule.timed_events if events[i].joint == joint and events[i].t_s <= start)
            options[joint] = possible[joint].get(m, set())
        if all(opts - {"active"} for opts in options.values()):
            raise PartitionError(
                f"the mode events can leave no active joint from t = {start:g} s on (possible modes "
                f"{ {k: sorted(v) for k, v in options.items()} }): at least one joint must stay active"
            )


__all__ = ["JOINT_MODES", "MAX_CONDITIONS_PER_JOINT", "AngleReached", "ModeEvent", "ModeSchedule", "Trigger"]
