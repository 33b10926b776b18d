"""The headline numbers of a run's ``summary.json``: what the physics did, each joint in its unit.

Every top-level number of a summary is the zero-torque physics (the run that is judged);
what the plan said is labelled ``plan_...``.  Per passive joint (:func:`passive_records`)::

    {"joint": 3, "type": "prismatic", "unit": "m",
     "target": 0.1,           # the task's target, or None
     "final": 0.0999,         # the physics at the end of the run
     "final_error": 1e-4,     # |target - final| (wrapped to [0, 180] deg for a revolute joint)
     "plan_final": 0.1}       # the plan's (or reference's) value at its end, or None

Revolute joints are in deg, prismatic ones in m (:mod:`fsjf.robot.joint_units`).  A plan
replayed through the physics also gets ``plan_deviation`` (:func:`plan_deviation`): the
largest distance over time between the physics and the plan.
"""

from __future__ import annotations

import math

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.robot.joint_units import joint_units
from fsjf.robot.model import Robot
from fsjf.sim.replay import attitude_change_deg, ee_positions
from fsjf.sim.results import SimulationResult


def _wrapped_error(units, target_si: float, final_si: float) -> float:
    """|target - final| in the joint's display unit; angles wrapped to [0, 180] deg."""
    difference = units.to_display(final_si) - units.to_display(target_si)
    if units.prismatic:
        return abs(difference)
    return abs((difference + 180.0) % 360.0 - 180.0)


def passive_records(
    robot: Robot,
    partition: Partition,
    physics: SimulationResult,
    targets_si=None,
    plan_final_si=None,
) -> list[dict]:
    """One record per passive joint (module docstring), values in the joint's display unit.

    Args:
        robot, partition: what ran.
        physics: the zero-torque run; its last sample is the ``final`` value.
        targets_si: (p,) passive targets [rad | m], or ``None``.
        plan_final_si: (p,) the plan's final passive values [rad | m], or ``None``.
    """
    final = physics.q[-1, [robot.q_index(j) for j in partition.passive]]
    out = []
    for k, joint in enumerate(partition.passive):
        units = joint_units(robot, joint)
        target = None if targets_si is None else float(targets_si[k])
        out.append(
            {
                "joint": joint,
                "type": units.type,
                "unit": units.position,
                "target": None if target is None else units.to_display(target),
                "final": units.to_display(final[k]),
                "final_error": None if target is None else _wrapped_error(units, target, final[k]),
                "plan_final": None if plan_final_si is None else units.to_display(plan_final_si[k]),
            }
        )
    return out


def plan_deviation(robot: Robot, partition: Partition, passive_error_si, ee_error_m, meaning: str) -> dict:
    """``{"meaning", "passive": [{"joint", "unit", "max"}], "ee_max_m"}``: how far the physics
    went from the plan, per passive joint in its unit ([deg | m]) and for the ee [m]
    (``None`` where the plan has no ee motion)."""
    records = []
    for joint, error in zip(partition.passive, passive_error_si, strict=True):
        units = joint_units(robot, joint)
        records.append({"joint": joint, "unit": units.position, "max": units.to_display(error)})
    return {
        "meaning": meaning,
        "passive": records,
        "ee_max_m": None if ee_error_m is None else float(ee_error_m),
    }


def physics_headline(
    robot: Robot,
    partition: Partition,
    physics: SimulationResult,
    targets_si=None,
    ee_target_m=None,
    plan_final_si=None,
) -> dict:
    """The top-level physics keys of a summary: ``passive`` (:func:`passive_records`),
    ``ee_final_m`` (3,), ``ee_target_m`` (3,) [m, inertial frame] and ``ee_final_error_m`` [m] (``None`` without an ee
    target), ``base_attitude_change_deg`` (start to end) and ``passive_effort_max`` (the
    largest |generalized force| on the passive rows of the record, per joint in N m or N:
    0 for free-swinging joints)."""
    ee_final = ee_positions(robot, physics.q[-1:])[0]
    ee_error = None if ee_target_m is None else float(np.linalg.norm(ee_final - np.asarray(ee_target_m)))
    efforts = np.abs(np.asarray(physics.tau)[:, partition.passive_indices])
    return {
        "passive": passive_records(robot, partition, physics, targets_si, plan_final_si),
        "ee_final_m": ee_final.tolist(),
        "ee_target_m": None if ee_target_m is None else [float(x) for x in ee_target_m],
        "ee_final_error_m": ee_error,
        "base_attitude_change_deg": attitude_change_deg(physics.q[0], physics.q[-1]),
        "passive_effort_max": [
            {"joint": j, "unit": joint_units(robot, j).effort, "max": float(efforts[:, k].max(initial=0.0))}
            for k, j in enumerate(partition.passive)
        ],
    }


def passive_line(records: list[dict], key: str, digits: int = 4) -> str:
    """``"joint 1 -30.0013 deg, joint 3 0.1000 m"``: ``key`` of each record in its unit."""
    parts = []
    for r in records:
        value = r.get(key)
        shown = "n/a" if value is None or not math.isfinite(value) else f"{value:.{digits}f} {r['unit']}"
        parts.append(f"joint {r['joint']} {shown}")
    return ", ".join(parts)


__all__ = ["passive_line", "passive_records", "physics_headline", "plan_deviation"]
