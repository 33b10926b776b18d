"""Task verdicts: every target of a scenario judged under the zero-torque physics.

A scenario's task implies its targets; its ``[targets]`` table (:data:`fsjf.scenarios.spec.TARGET_KEYS`)
gives their tolerances, and :data:`DEFAULT_TOLERANCES` fills the keys it leaves out, so no
target of the task goes unjudged.  The judge (:func:`judge_task`) is a pure function of the
physics (a :class:`~fsjf.sim.results.SimulationResult`), never of the plan: a planner that
cannot address a target (the PD fallback and the ee target, say) has it judged and missed,
never dropped.

Targets (name, unit, error):

- ``ee_final_position`` [m]: ``|p_ee(t_end) - p_target|``, inertial frame;
- ``ee_path_deviation`` [m]: ``max_k |p_ee(t_k) - p_desired(t_k)|`` over the samples;
- ``ee_final_orientation`` [deg]: the angle of ``R_target^T R_ee(t_end)``;
- ``ee_orientation_path_deviation`` [deg]: ``max_k`` angle of ``R_desired(t_k)^T R_ee(t_k)``;
- ``passive_final_joint_<j>`` [deg | m]: ``|theta_j(t_end) - target|``, wrapped to [0, 180]
  deg for a revolute joint; in m, unwrapped, for a prismatic one (tolerance
  ``passive_final_m``);
- ``base_attitude_change`` [deg]: ``max_k`` angle of ``R_0(t_0)^T R_0(t_k)`` (the attitude held).

Entries are JSON-ready dicts ``{name, wanted, reached, error, tolerance, met, unit}``
(:func:`target_entry`).  Other judges append entries of the same form (e.g. joint-limit
excursions) before :func:`apply_verdict` writes ``task`` and ``task_met`` into the summary.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError, ShapeError
from fsjf.robot.model import Robot
from fsjf.robot.state import base_rotation, rotation_angle_rad
from fsjf.scenarios.spec import Scenario, passive_target_of
from fsjf.sim.replay import ee_positions
from fsjf.sim.results import SimulationResult

#: Tolerances of the targets a task implies when its ``[targets]`` table omits them.
DEFAULT_TOLERANCES = {
    "ee_final_position_m": 0.01,
    "ee_path_deviation_m": 0.01,
    "ee_final_orientation_deg": 0.1,
    "ee_orientation_path_deviation_deg": 0.1,
    "passive_final_deg": 0.1,
    "passive_final_m": 0.001,
    "base_attitude_change_deg": 0.1,
}


@dataclass(frozen=True)
class Target:
    """One target: ``kind`` (a ``[targets]`` key), its wanted value and tolerance.

    Attributes:
        name: the entry name (``passive_final_joint_4``, ``ee_final_position``, ...).
        kind: the ``[targets]`` key (:data:`fsjf.scenarios.spec.TARGET_KEYS`).
        wanted: (3,) position [m], (3, 3) rotation, angle [deg] or displacement [m] of a
            passive joint, or 0 for deviations.
        tolerance: largest allowed error, in ``unit``.
        unit: ``"m"`` or ``"deg"``.
        joint: the joint number (1-based) of a passive target, else ``None``.
    """

    name: str
    kind: str
    wanted: object
    tolerance: float
    unit: str
    joint: int | None = None


def target_tolerance(scenario: Scenario, key: str) -> float:
    """The tolerance of the ``[targets]`` key ``key``: the scenario's, else
    :data:`DEFAULT_TOLERANCES`' (in the key's unit)."""
    return float(scenario.targets.get(key, DEFAULT_TOLERANCES[key]))


def scenario_targets(scenario: Scenario) -> tuple[Target, ...]:
    """The targets of ``scenario``'s task (with overrides applied), in a fixed order.

    Passive targets follow ``scenario.passive`` (the failure set that runs), one per joint,
    each in its unit (deg, or m for a prismatic joint; checked against the robot by
    :func:`fsjf.scenarios.joint_inputs.check_joint_inputs` before the run).
    """
    task = scenario.plan.get("task", "regulate-passive" if scenario.kind == "pd" else None)
    values = {**scenario.pd, **scenario.plan}
    if "ee_target_m" not in values and "ee_target_m" in scenario.recovery:  # the ee motion after events
        values["ee_target_m"] = scenario.recovery["ee_target_m"]
    held = task == "regulate-fixed-attitude" or "base_attitude_change_deg" in scenario.targets
    wanted_rotation = None
    if "ee_target_rpy_deg" in values:
        wanted_rotation = pin.rpy.rpyToMatrix(np.radians(values["ee_target_rpy_deg"]))
    out: list[Target] = []
    if "ee_target_m" in values:
        tol = target_tolerance(scenario, "ee_final_position_m")
        out.append(Target("ee_final_position", "ee_final_position_m", tuple(values["ee_target_m"]), tol, "m"))
    if "path" in values:
        tol = target_tolerance(scenario, "ee_path_deviation_m")
        out.append(Target("ee_path_deviation", "ee_path_deviation_m", 0.0, tol, "m"))
    if wanted_rotation is not None:
        tol = target_tolerance(scenario, "ee_final_orientation_deg")
        out.append(Target("ee_final_orientation", "ee_final_orientation_deg", wanted_rotation, tol, "deg"))
        tol = target_tolerance(scenario, "ee_orientation_path_deviation_deg")
        out.append(
            Target("ee_orientation_path_deviation", "ee_orientation_path_deviation_deg", 0.0, tol, "deg")
        )
    given = passive_target_of(scenario) or ((), ())
    for joint, value, unit in zip(scenario.passive, *given, strict=False):
        kind = f"passive_final_{unit}"
        tol = target_tolerance(scenario, kind)
        out.append(Target(f"passive_final_joint_{joint}", kind, float(value), tol, unit, joint))
    if held:
        tol = target_tolerance(scenario, "base_attitude_change_deg")
        out.append(Target("base_attitude_change", "base_attitude_change_deg", 0.0, tol, "deg"))
    return tuple(out)


def _json(value):
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple):
        return list(value)
    return float(value) if isinstance(value, (float, np.floating, int)) else value


#: What every verdict entry's ``ratio`` is.
RATIO_MEANING = "error / tolerance: met when <= 1 (for a joint limit: the limit use, 1 at the limit)"


def target_entry(name: str, wanted, reached, error: float, tolerance: float, unit: str, **extra) -> dict:
    """A verdict entry; ``met`` is ``error <= tolerance`` with a finite error (NaN misses).

    ``ratio`` is ``error / tolerance`` (:data:`RATIO_MEANING`; ``None`` when not judged), the
    one number by which fsjf ranks targets everywhere (CLI, atlas).  ``tolerance`` must be > 0.
    """
    error = float(error)
    tolerance = float(tolerance)
    if not tolerance > 0.0:
        raise InvalidArgumentError(f"tolerance of target {name}", tolerance, "a tolerance > 0")
    finite = math.isfinite(error)
    return {
        "name": name,
        "wanted": _json(wanted),
        "reached": _json(reached),
        "error": error if finite else None,
        "tolerance": tolerance,
        "ratio": error / tolerance if finite else None,
        "met": bool(finite and error <= tolerance),
        "unit": unit,
        **extra,
    }


def entry_ratio(entry: dict) -> float:
    """The ``ratio`` of a verdict entry (:data:`RATIO_MEANING`); ``inf`` when not judged.

    Reads older entries without ``ratio`` as ``error / tolerance``."""
    ratio = entry.get("ratio")
    if ratio is None and entry.get("error") is not None and entry.get("tolerance"):
        ratio = entry["error"] / entry["tolerance"]
    return math.inf if ratio is None else float(ratio)


def worst_entry(entries: list[dict]) -> dict | None:
    """The entry with the largest :func:`entry_ratio` (the first on a tie), ``None`` when empty."""
    return max(entries, key=entry_ratio, default=None)


def rotation_angle_deg(r_a: np.ndarray, r_b: np.ndarray) -> float:
    """Angle [deg] of the relative rotation ``r_a^T r_b`` of two (3, 3) rotations."""
    return math.degrees(rotation_angle_rad(r_a, r_b))


def _ee_rotations(robot: Robot, qs: np.ndarray) -> np.ndarray:
    out = np.empty((len(qs), 3, 3))
    for k, q in enumerate(qs):
        pin.framesForwardKinematics(robot.model, robot.data, q)
        out[k] = robot.data.oMf[robot.ee_frame_id].rotation
    return out


def _check_path(name: str, value, n: int, shape: tuple) -> np.ndarray:
    arr = np.asarray(value, dtype=float)
    if arr.shape != (n, *shape):
        raise ShapeError(name, arr.shape, str((n, *shape)))
    return arr


def judge_task(
    physics: SimulationResult,
    robot: Robot,
    partition: Partition,
    targets: tuple[Target, ...],
    ee_desired_m=None,
    ee_desired_rotation=None,
) -> list[dict]:
    """Judge each target on the physics samples; one entry per target (see the module docstring).

    Args:
        physics: the zero-torque simulation (possibly truncated: judged as far as it ran).
        robot, partition: the arm and failure set that ran.
        targets: :func:`scenario_targets`.
        ee_desired_m: (N, 3) desired ee positions [m] at ``physics.t``; needed by ``ee_path_deviation``.
        ee_desired_rotation: (N, 3, 3) desired ee rotations at ``physics.t``; needed by
            ``ee_orientation_path_deviation``.

    A target whose reference is missing is missed (error ``None``), never dropped.
    """
    partition.check_robot(robot)
    q = np.asarray(physics.q, dtype=float)
    n = len(q)
    need_positions = any(t.kind in ("ee_final_position_m", "ee_path_deviation_m") for t in targets)
    need_rotations = any(t.kind.startswith(("ee_final_orientation", "ee_orientation")) for t in targets)
    positions = ee_positions(robot, q) if need_positions else None
    rotations = _ee_rotations(robot, q) if need_rotations else None
    entries = []
    for target in targets:
        wanted, reached, error = target.wanted, None, math.nan
        if target.kind == "ee_final_position_m":
            reached = positions[-1]
            error = np.linalg.norm(reached - np.asarray(wanted))
        elif target.kind == "ee_path_deviation_m" and ee_desired_m is not None:
            desired = _check_path("ee_desired_m", ee_desired_m, n, (3,))
            error = reached = float(np.linalg.norm(positions - desired, axis=1).max())
        elif target.kind == "ee_final_orientation_deg":
            reached = pin.rpy.matrixToRpy(rotations[-1])
            error = rotation_angle_deg(wanted, rotations[-1])
            wanted, reached = np.degrees(pin.rpy.matrixToRpy(wanted)), np.degrees(reached)
        elif target.kind == "ee_orientation_path_deviation_deg" and ee_desired_rotation is not None:
            desired = _check_path("ee_desired_rotation", ee_desired_rotation, n, (3, 3))
            error = reached = max(rotation_angle_deg(d, r) for d, r in zip(desired, rotations, strict=True))
        elif target.kind == "passive_final_deg":
            reached = math.degrees(q[-1, robot.q_index(target.joint)])
            error = abs((reached - wanted + 180.0) % 360.0 - 180.0)
        elif target.kind == "passive_final_m":
            reached = float(q[-1, robot.q_index(target.joint)])
            error = abs(reached - wanted)
        elif target.kind == "base_attitude_change_deg":
            start = base_rotation(q[0])
            error = reached = max(rotation_angle_deg(start, base_rotation(qk)) for qk in q)
        extra = {} if target.joint is None else {"joint": target.joint}
        entries.append(
            target_entry(target.name, wanted, reached, error, target.tolerance, target.unit, **extra)
        )
    return entries


def _show(value) -> str:
    if value is None:
        return "n/a"
    if isinstance(value, list):
        return "[" + ", ".join(f"{x:.4g}" for x in value) + "]"
    return f"{value:.4g}"


def missed_message(entry: dict) -> str:
    """One line saying which target was missed, by how much, against which tolerance."""
    if "value_unit" in entry:  # a joint limit: its values in the joint's unit, its error the use
        value_unit = entry["value_unit"]
        return (
            f"target {entry['name']} missed under the physics: joint {entry['at_joint']} reached "
            f"{_show(entry['reached'])} {value_unit} at t = {entry['time_s']:.4g} s against its limit "
            f"{_show(entry['wanted'])} {value_unit} ({entry['kind']}): limit use {_show(entry['error'])} > 1"
        )
    unit = entry["unit"]
    error = "not judged (no reference)" if entry["error"] is None else f"{entry['error']:.3g} {unit}"
    where = f" (joint {entry['at_joint']})" if "at_joint" in entry else ""
    return (
        f"target {entry['name']}{where} missed under the physics: wanted {_show(entry['wanted'])} {unit}, "
        f"reached {_show(entry['reached'])} {unit}, error {error} > tolerance {entry['tolerance']:g} {unit}"
    )


def apply_verdict(summary: dict, entries: list[dict], completed: bool) -> dict:
    """Write ``task`` (the entries), ``task_met`` (all met and the run completed) and one
    warning per missed target into ``summary`` (in place); returns ``summary``."""
    summary["task"] = list(entries)
    summary["task_met"] = bool(completed and all(e["met"] for e in entries))
    summary.setdefault("warnings", []).extend(missed_message(e) for e in entries if not e["met"])
    return summary


def failure_set_text(partition: Partition) -> str:
    """``"joint 4 passive"`` or ``"joints 1 and 4 passive"`` (plus locked joints), from the partition."""

    def joints(numbers) -> str:
        numbers = list(numbers)
        head = "joint" if len(numbers) == 1 else "joints"
        listed = ", ".join(map(str, numbers[:-1])) + (" and " if len(numbers) > 1 else "") + str(numbers[-1])
        return f"{head} {listed}"

    text = f"{joints(partition.passive)} passive"
    if partition.locked:
        text += f", {joints(partition.locked)} locked"
    return text


__all__ = [
    "DEFAULT_TOLERANCES",
    "RATIO_MEANING",
    "Target",
    "apply_verdict",
    "entry_ratio",
    "failure_set_text",
    "judge_task",
    "missed_message",
    "rotation_angle_deg",
    "scenario_targets",
    "target_tolerance",
    "target_entry",
    "worst_entry",
]
