"""The joint-limit monitor: how close a simulated run came to each joint's limits.

For every joint in the model (``robot.joint_numbers``; locked joints are rigid and have no
limits) over the samples of a :class:`~fsjf.sim.results.SimulationResult`:

- the largest excursion beyond the lower and beyond the upper position limit [rad] (0 when
  the joint stayed inside);
- the largest use of the velocity limit, ``max |qdot| / velocity limit`` (0 where unbounded);
- for the active joints, the largest use of the effort limit, ``max |tau| / effort limit``
  of the recorded torque (0 where unbounded).  Passive joints carry no torque under the
  zero-torque physics (in motion mode their row is the solver residual), so their effort is
  not judged: their fraction is 0.

The samples are what is judged: a limit crossed and left between two samples is missed, so
sample densely (``t_eval``) where that matters.

Wiring into a scenario run (each violation is a missed task target)::

    limits = run.robot.limits.tightened(effort_Nm=scenario_effort_Nm)   # [limits] of the file
    report = monitor_limits(run.robot, run.physics, run.partition, limits=limits)
    summary["limits"] = report.to_dict()                                # JSON-ready
    for v in report.violations():   # LimitViolation(joint, kind, value, limit, time_s)
        ...  # target "joint {v.joint} {v.kind}": wanted within v.limit, reached v.value, met False
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError, ShapeError
from fsjf.robot.limits import JointLimits
from fsjf.robot.model import Robot
from fsjf.sim.results import SimulationResult

#: Kinds of limit in a :class:`LimitViolation`.
KINDS = ("position_lower", "position_upper", "velocity", "effort")


@dataclass(frozen=True)
class LimitViolation:
    """One limit broken in a run.

    Attributes:
        joint: joint number (1-based).
        kind: one of :data:`KINDS`.
        value: the worst value reached: q [rad] for ``position_*``, |qdot| [rad/s] for
            ``velocity``, |tau| [N m] for ``effort``.
        limit: the limit it broke, same unit.
        time_s: the sample time of the worst value [s].
    """

    joint: int
    kind: str
    value: float
    limit: float
    time_s: float

    def to_dict(self) -> dict:
        out = {
            "joint": self.joint,
            "kind": self.kind,
            "value": self.value,
            "limit": self.limit,
            "time_s": self.time_s,
        }
        if self.kind.startswith("position"):
            out.update(value_deg=math.degrees(self.value), limit_deg=math.degrees(self.limit))
        return out


@dataclass(frozen=True, eq=False)
class LimitReport:
    """Limit use of one run (see the module docstring), one entry per model joint.

    Attributes:
        limits: the limits judged against (``robot.limits`` or tightened ones).
        active: joint numbers whose effort was judged.
        times_s: (N,) sample times [s].
        q_min_rad, q_max_rad: (n_model,) smallest and largest angle reached [rad].
        below_lower_rad, above_upper_rad: (n_model,) largest excursion beyond the lower /
            upper limit [rad], >= 0.
        velocity_fraction: (n_model,) ``max |qdot| / velocity limit``.
        effort_fraction: (n_model,) ``max |tau| / effort limit``, active joints; 0 elsewhere.
        peak_rate_rad_s, peak_torque_Nm: (n_model,) max |qdot| [rad/s] and max |tau| [N m]
            (the torque of active joints only; 0 elsewhere).
    """

    limits: JointLimits
    active: tuple[int, ...]
    times_s: np.ndarray
    q_min_rad: np.ndarray
    q_max_rad: np.ndarray
    below_lower_rad: np.ndarray
    above_upper_rad: np.ndarray
    velocity_fraction: np.ndarray
    effort_fraction: np.ndarray
    peak_rate_rad_s: np.ndarray
    peak_torque_Nm: np.ndarray
    _argmax: dict

    @property
    def joint_numbers(self) -> tuple[int, ...]:
        return self.limits.joint_numbers

    @property
    def excursion_rad(self) -> np.ndarray:
        """(n_model,) largest excursion beyond either position limit [rad]."""
        return np.maximum(self.below_lower_rad, self.above_upper_rad)

    @property
    def excursion_deg(self) -> np.ndarray:
        """(n_model,) the same [deg]."""
        return np.degrees(self.excursion_rad)

    def worst_time_s(self, kind: str, k: int) -> float:
        """Sample time [s] of the worst value of ``kind`` (:data:`KINDS`) at model joint index ``k``."""
        return float(self.times_s[self._argmax[kind][k]])

    def violations(self, *, position_tolerance_rad: float = 0.0, fraction_tolerance: float = 0.0):
        """The limits broken, as a tuple of :class:`LimitViolation` (joint order, then
        :data:`KINDS` order): a position excursion > ``position_tolerance_rad``, a velocity
        or effort fraction > ``1 + fraction_tolerance``."""
        if not (position_tolerance_rad >= 0.0 and fraction_tolerance >= 0.0):
            raise InvalidArgumentError(
                "tolerances", (position_tolerance_rad, fraction_tolerance), "two numbers >= 0"
            )
        lim, out = self.limits, []
        for k, joint in enumerate(self.joint_numbers):
            checks = (
                (
                    "position_lower",
                    self.below_lower_rad[k] > position_tolerance_rad,
                    self.q_min_rad[k],
                    lim.lower_rad[k],
                ),
                (
                    "position_upper",
                    self.above_upper_rad[k] > position_tolerance_rad,
                    self.q_max_rad[k],
                    lim.upper_rad[k],
                ),
                (
                    "velocity",
                    self.velocity_fraction[k] > 1.0 + fraction_tolerance,
                    self.peak_rate_rad_s[k],
                    lim.velocity_rad_s[k],
                ),
                (
                    "effort",
                    self.effort_fraction[k] > 1.0 + fraction_tolerance,
                    self.peak_torque_Nm[k],
                    lim.effort_Nm[k],
                ),
            )
            for kind, broken, value, limit in checks:
                if broken:
                    out.append(
                        LimitViolation(joint, kind, float(value), float(limit), self.worst_time_s(kind, k))
                    )
        return tuple(out)

    def to_dict(self, **tolerances) -> dict:
        """JSON-ready: per joint the range reached and the excursions [deg], the velocity and
        effort fractions; ``violations`` (:meth:`violations` with ``tolerances``)."""
        joints = []
        for k, joint in enumerate(self.joint_numbers):
            joints.append(
                {
                    "joint": joint,
                    "q_min_deg": math.degrees(self.q_min_rad[k]),
                    "q_max_deg": math.degrees(self.q_max_rad[k]),
                    "below_lower_deg": math.degrees(self.below_lower_rad[k]),
                    "above_upper_deg": math.degrees(self.above_upper_rad[k]),
                    "velocity_fraction": _json_number(self.velocity_fraction[k]),
                    "effort_fraction": _json_number(self.effort_fraction[k])
                    if joint in self.active
                    else None,
                }
            )
        return {"joints": joints, "violations": [v.to_dict() for v in self.violations(**tolerances)]}


def _json_number(x: float) -> float | str:
    return float(x) if math.isfinite(x) else "inf"  # a used zero limit: strict JSON has no inf


def _fraction(value: np.ndarray, limit: np.ndarray) -> np.ndarray:
    """value / limit, 0 for an unbounded limit; a zero limit is inf once used, else 0."""
    out = np.zeros_like(value)
    positive = limit > 0.0
    out[positive] = value[positive] / limit[positive]
    out[~positive & (value > 0.0)] = math.inf
    return out


def monitor_limits(
    robot: Robot,
    result: SimulationResult,
    partition: Partition | None = None,
    *,
    limits: JointLimits | None = None,
) -> LimitReport:
    """Limit use of a run: position excursions, velocity and effort fractions per joint.

    Args:
        robot: the robot simulated (``result.q`` is (N, robot.nq)).
        result: the run; its samples are judged.
        partition: which joints are active (their effort is judged); default the
            ``active`` joint numbers in ``result.metadata``.
        limits: the limits to judge against (default ``robot.limits``), e.g. a scenario's
            tighter ones from :meth:`JointLimits.tightened`; its joints must be the model's.

    Returns:
        A :class:`LimitReport`; ``report.violations()`` lists what was broken as
        (joint, kind, value, limit, time).

    Raises:
        ShapeError: ``result`` does not fit ``robot``.
        InvalidArgumentError: ``limits`` for other joints, or no active joints known.
    """
    limits = robot.limits if limits is None else limits
    if limits.joint_numbers != tuple(robot.joint_numbers):
        raise InvalidArgumentError(
            "limits", limits.joint_numbers, f"limits for joints {list(robot.joint_numbers)}"
        )
    q, v, tau = (np.asarray(x, float) for x in (result.q, result.v, result.tau))
    n_samples = q.shape[0] if q.ndim == 2 else -1
    if (
        q.shape != (n_samples, robot.nq)
        or v.shape != (n_samples, robot.nv)
        or tau.shape != v.shape
        or n_samples < 1
    ):
        raise ShapeError(
            "result.q/v/tau", q.shape, f"(N >= 1, {robot.nq}), (N, {robot.nv}) and (N, {robot.nv})"
        )
    if partition is not None:
        active = tuple(partition.active)
    elif "active" in result.metadata:
        active = tuple(int(k) for k in result.metadata["active"])
    else:
        raise InvalidArgumentError(
            "partition", None, "a Partition, or a result whose metadata lists 'active'"
        )
    angles = q[:, [robot.q_index(k) for k in robot.joint_numbers]]
    rates = np.abs(v[:, [robot.v_index(k) for k in robot.joint_numbers]])
    torques = np.abs(tau[:, [robot.v_index(k) for k in robot.joint_numbers]])
    torques[:, [k not in active for k in robot.joint_numbers]] = 0.0
    below = np.maximum(limits.lower_rad - angles, 0.0)
    above = np.maximum(angles - limits.upper_rad, 0.0)
    argmax = {
        "position_lower": np.argmin(angles, axis=0),
        "position_upper": np.argmax(angles, axis=0),
        "velocity": np.argmax(rates, axis=0),
        "effort": np.argmax(torques, axis=0),
    }
    peak_rate, peak_torque = rates.max(axis=0), torques.max(axis=0)
    return LimitReport(
        limits=limits,
        active=active,
        times_s=np.asarray(result.t, float),
        q_min_rad=angles.min(axis=0),
        q_max_rad=angles.max(axis=0),
        below_lower_rad=below.max(axis=0),
        above_upper_rad=above.max(axis=0),
        velocity_fraction=_fraction(peak_rate, limits.velocity_rad_s),
        effort_fraction=_fraction(peak_torque, limits.effort_Nm),
        peak_rate_rad_s=peak_rate,
        peak_torque_Nm=peak_torque,
        _argmax=argmax,
    )


__all__ = ["KINDS", "LimitReport", "LimitViolation", "monitor_limits"]
