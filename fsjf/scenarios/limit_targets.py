"""Joint limits as task targets: a run that leaves a position limit or exceeds an effort
limit misses its task (issue 14), judged under the zero-torque physics like every target.

The monitor (:func:`fsjf.sim.limit_monitor.monitor_limits`) measures every joint; this
module turns its report into verdict entries (:func:`fsjf.scenarios.targets.target_entry`):

- ``joint_position_limits``: the largest excursion beyond any joint's position range [deg]
  (tolerance 0: inside means met); ``wanted`` is the limit and ``reached`` the worst angle
  [deg] (``None`` when inside), with the joint, the time and the side;
- ``joint_effort_limits``: the largest use of any active joint's effort limit, as a fraction
  (met when <= 1), where an active joint has a finite effort limit;
- velocity limits are reported in ``summary["limits"]`` (fractions), not judged.
"""

from __future__ import annotations

import math

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.robot.model import Robot
from fsjf.scenarios.spec import Scenario
from fsjf.scenarios.targets import target_entry
from fsjf.sim.limit_monitor import monitor_limits
from fsjf.sim.results import SimulationResult


def judge_limits(
    robot: Robot, partition: Partition, physics: SimulationResult, scenario: Scenario
) -> tuple[dict, list[dict]]:
    """``(report, entries)``: the limit report of ``physics`` (JSON-ready) and its verdict entries.

    Args:
        robot, partition: what ran.
        physics: the zero-torque run (its samples are judged).
        scenario: its ``limits`` table tightens the robot's effort [N m] and velocity
            [rad/s] limits.

    Returns:
        The monitor's ``to_dict()`` (with the limits used) and the entries
        ``joint_position_limits`` (error [deg]) and, where an effort limit is finite,
        ``joint_effort_limits`` (error: fraction of the limit).
    """
    limits = robot.limits.tightened(
        effort_Nm=scenario.limits.get("effort_Nm"), velocity_rad_s=scenario.limits.get("velocity_rad_s")
    )
    report = monitor_limits(robot, physics, partition, limits=limits)
    entries = []
    position = [v for v in report.violations() if v.kind.startswith("position")]
    worst = max(position, key=lambda v: abs(v.value - v.limit), default=None)
    if worst is None:
        entries.append(target_entry("joint_position_limits", None, None, 0.0, 0.0, "deg"))
    else:
        entries.append(
            target_entry(
                "joint_position_limits",
                math.degrees(worst.limit),
                math.degrees(worst.value),
                math.degrees(abs(worst.value - worst.limit)),
                0.0,
                "deg",
                at_joint=worst.joint,
                time_s=worst.time_s,
                kind=worst.kind,
            )
        )
    active = [robot.joint_numbers.index(j) for j in partition.active]
    bounded = [k for k in active if math.isfinite(limits.effort_Nm[k])]
    if bounded:
        fractions = np.asarray(report.effort_fraction, dtype=float)
        k = max(bounded, key=lambda i: fractions[i])
        entries.append(
            target_entry(
                "joint_effort_limits",
                1.0,
                float(fractions[k]),
                float(fractions[k]),
                1.0,
                "fraction of the effort limit",
                at_joint=robot.joint_numbers[k],
                effort_limit_Nm=float(limits.effort_Nm[k]),
            )
        )
    report_dict = report.to_dict()
    report_dict["limits_used"] = limits.to_dict()
    return report_dict, entries
