"""Joint limits as task targets: a run that leaves a position range, or exceeds a velocity or
effort limit, misses its task, judged under the zero-torque physics like every target.

The monitor (:func:`fsjf.sim.limit_monitor.monitor_limits`) measures every joint; this
module turns its report into verdict entries (:func:`fsjf.scenarios.targets.target_entry`),
one per kind of limit that some joint has (a finite limit):

- ``joint_position_limits``: every joint with a position range;
- ``joint_velocity_limits``: every joint with a velocity limit, passive ones included (a
  free-swinging joint has the same bearings and sensors as an active one);
- ``joint_effort_limits``: every active joint with an effort limit (passive joints carry no
  torque under the zero-torque physics).

Each entry judges the worst joint by its **limit use** (:data:`LIMIT_USE_MEANING`): 1 is at
the limit, so the entry is met when the use is <= 1 (its ``tolerance``), and its ``ratio``
(error / tolerance, as for every target) is the use itself.  For a position range
``[l, u]`` the use is ``|q - c| / h`` with ``c = (l + u) / 2`` and ``h = (u - l) / 2``: 0 in
the middle, 1 on a limit, 2.006 at -361 deg on a [-180, 180] deg joint.  For a rate or an
effort it is ``max |qdot| / limit`` or ``max |tau| / limit``.  A position range open on one
side has no middle: there the use is 0 inside and ``1 + excursion`` (in rad or m) outside.
The entry also gives, in the joint's own units (deg, deg/s, N m; m, m/s, N for a prismatic
joint): the joint, the worst value (``reached``), the limit it is judged against
(``wanted``), the time, and the kind (``position_lower``, ``position_upper``, ``velocity``,
``effort``).
"""

from __future__ import annotations

import math

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.robot.joint_units import joint_units
from fsjf.robot.model import Robot
from fsjf.scenarios.spec import Scenario
from fsjf.scenarios.targets import target_entry
from fsjf.sim.limit_monitor import LimitReport, monitor_limits
from fsjf.sim.results import SimulationResult

#: What the error of a limit entry is (and so its ratio: its tolerance is 1).
LIMIT_USE_MEANING = (
    "limit use: |q - mid-range| / half-range for a position range, |rate| / limit, |effort| / limit; "
    "1 is at the limit, met when <= 1"
)
#: The unit of a limit entry's error.
LIMIT_USE_UNIT = "fraction of the limit"
#: The names of the limit entries.
LIMIT_ENTRIES = ("joint_position_limits", "joint_velocity_limits", "joint_effort_limits")


def is_limit_entry(entry: dict) -> bool:
    """Whether a verdict entry judges a joint limit (:data:`LIMIT_ENTRIES`), not a task target."""
    return entry.get("name") in LIMIT_ENTRIES


def position_use(report: LimitReport) -> tuple[np.ndarray, np.ndarray]:
    """``(use, side)`` per model joint: the position limit use of the run (module docstring)
    and which limit it is closest to or beyond (``"position_lower"`` / ``"position_upper"``).

    Returns:
        (n_model,) uses (0 for an unbounded joint) and (n_model,) sides.
    """
    lower, upper = report.limits.lower_rad, report.limits.upper_rad
    use = np.zeros(len(lower))
    side = np.array(["position_upper"] * len(lower), dtype=object)
    for k in range(len(lower)):
        low_finite, up_finite = math.isfinite(lower[k]), math.isfinite(upper[k])
        if low_finite and up_finite:
            mid, half = 0.5 * (lower[k] + upper[k]), 0.5 * (upper[k] - lower[k])
            below, above = mid - report.q_min_rad[k], report.q_max_rad[k] - mid
            reach = max(below, above)
            use[k] = reach / half if half > 0.0 else (0.0 if reach <= 0.0 else math.inf)
            side[k] = "position_lower" if below > above else "position_upper"
        elif low_finite or up_finite:
            excursion = report.below_lower_rad[k] if low_finite else report.above_upper_rad[k]
            use[k] = 0.0 if excursion <= 0.0 else 1.0 + excursion
            side[k] = "position_lower" if low_finite else "position_upper"
    return use, side


def _entry(name: str, report: LimitReport, robot: Robot, k: int, use: float, kind: str) -> dict:
    joint = report.joint_numbers[k]
    units = joint_units(robot, joint)
    lim = report.limits
    if kind.startswith("position"):
        value = report.q_min_rad[k] if kind == "position_lower" else report.q_max_rad[k]
        limit = lim.lower_rad[k] if kind == "position_lower" else lim.upper_rad[k]
        value, limit, unit = units.to_display(value), units.to_display(limit), units.position
    elif kind == "velocity":
        value, limit = units.to_display(report.peak_rate_rad_s[k]), units.to_display(lim.velocity_rad_s[k])
        unit = units.rate
    else:
        value, limit, unit = float(report.peak_torque_Nm[k]), float(lim.effort_Nm[k]), units.effort
    t = report.worst_time_s(kind, k)
    return target_entry(
        name, float(limit), float(value), float(use), 1.0, LIMIT_USE_UNIT,
        at_joint=joint, time_s=t, kind=kind, value_unit=unit, meaning=LIMIT_USE_MEANING,
    )  # fmt: skip


def limit_entries(robot: Robot, report: LimitReport, partition: Partition) -> list[dict]:
    """The verdict entries of a limit report (module docstring): position, velocity and
    effort, each where some joint it covers has a finite limit; the worst joint of each."""
    lim = report.limits
    entries = []
    use, side = position_use(report)
    ranged = [
        k for k in range(len(use)) if math.isfinite(lim.lower_rad[k]) or math.isfinite(lim.upper_rad[k])
    ]
    if ranged:
        k = max(ranged, key=lambda i: use[i])
        entries.append(_entry("joint_position_limits", report, robot, k, use[k], side[k]))
    rated = [k for k in range(len(use)) if math.isfinite(lim.velocity_rad_s[k])]
    if rated:
        fractions = np.asarray(report.velocity_fraction, dtype=float)
        k = max(rated, key=lambda i: fractions[i])
        entries.append(_entry("joint_velocity_limits", report, robot, k, fractions[k], "velocity"))
    active = [report.joint_numbers.index(j) for j in partition.active if j in report.joint_numbers]
    bounded = [k for k in active if math.isfinite(lim.effort_Nm[k])]
    if bounded:
        fractions = np.asarray(report.effort_fraction, dtype=float)
        k = max(bounded, key=lambda i: fractions[i])
        entries.append(_entry("joint_effort_limits", report, robot, k, fractions[k], "effort"))
    return entries


def scenario_limits(robot: Robot, scenario: Scenario):
    """``robot.limits`` tightened by the scenario's ``[limits]`` table: ``velocity_rad_s``
    [rad/s] and ``effort_Nm`` [N m] lower the limits of the revolute joints (a prismatic
    joint's limits are in m/s and N, and keep their own)."""
    revolute = np.array([t != "prismatic" for t in robot.limits.joint_types])

    def per_joint(value):
        return None if value is None else np.where(revolute, float(value), math.inf)

    return robot.limits.tightened(
        effort_Nm=per_joint(scenario.limits.get("effort_Nm")),
        velocity_rad_s=per_joint(scenario.limits.get("velocity_rad_s")),
    )


def judge_limits(
    robot: Robot, partition: Partition, physics: SimulationResult, scenario: Scenario
) -> tuple[dict, list[dict]]:
    """``(report, entries)``: the limit report of ``physics`` (JSON-ready) and its verdict entries.

    Args:
        robot, partition: what ran.
        physics: the zero-torque run (its samples are judged).
        scenario: its ``limits`` table tightens the robot's limits (:func:`scenario_limits`).

    Returns:
        The monitor's ``to_dict()`` (with the limits used) and :func:`limit_entries`.
    """
    limits = scenario_limits(robot, scenario)
    report = monitor_limits(robot, physics, partition, limits=limits)
    report_dict = report.to_dict()
    report_dict["limits_used"] = limits.to_dict()
    return report_dict, limit_entries(robot, report, partition)


__all__ = [
    "LIMIT_ENTRIES",
    "LIMIT_USE_MEANING",
    "LIMIT_USE_UNIT",
    "is_limit_entry",
    "judge_limits",
    "limit_entries",
    "position_use",
    "scenario_limits",
]
