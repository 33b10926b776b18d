"""A scenario's per-joint inputs on one robot, checked before anything runs.

A :class:`~fsjf.scenarios.spec.Scenario` holds its initial joint values and its passive
targets in display units (deg for revolute joints, m for prismatic ones), each with its
unit, because a scenario file does not know the robot it will run on.  Here they meet the
robot, once, at the start of a run:

- each unit must fit its joint (an angle for a revolute joint, a length for a prismatic
  one; :func:`fsjf.robot.joint_units.joint_values_si`);
- each value must lie inside its joint's own position range (the URDF's ``<limit>``), else
  the run would start outside the range, or chase a target the joint may not reach;
  an unbounded revolute joint takes angles within +-360 deg;
- the values are converted to SI (rad | m) and handed on.

:func:`with_overrides` applies the CLI's and the API's overrides (failure set, targets,
initial values) to a scenario, with the same checks and the same one-line errors for both.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import replace
from typing import Any

import numpy as np

from fsjf.errors import InvalidArgumentError, JointNumberError
from fsjf.robot.joint_units import joint_units, joint_values_si, parse_joint_value
from fsjf.robot.model import Robot
from fsjf.robot.state import make_configuration
from fsjf.scenarios.spec import (
    Scenario,
    known_scenarios,
    load_scenario,
    passive_target_of,
    with_passive_target,
)
from fsjf.validation import joint_numbers_arg

#: Largest |angle| [deg] accepted for a revolute joint without position limits.
UNBOUNDED_ANGLE_DEG = 360.0


def _range_text(units, lower: float, upper: float) -> str:
    return f"[{units.to_display(lower):g}, {units.to_display(upper):g}] {units.position}"


def check_in_range(robot: Robot, joint: int, value_si: float, name: str) -> float:
    """``value_si`` [rad | m] for ``joint`` if it lies in the joint's position range.

    Raises:
        InvalidArgumentError: naming the joint, the value and its range, in the joint's unit.
    """
    units = joint_units(robot, joint)
    if joint in robot.limits.joint_numbers:
        lower, upper = robot.limits.position_range_rad(joint)
    else:  # a locked joint: the URDF range is not in the model's limits
        lower, upper = -math.inf, math.inf
    if not units.prismatic and not (math.isfinite(lower) and math.isfinite(upper)):
        bound = math.radians(UNBOUNDED_ANGLE_DEG)
        lower, upper = max(lower, -bound), min(upper, bound)
    if not lower <= value_si <= upper:
        raise InvalidArgumentError(
            f"{name} of joint {joint}",
            f"{units.to_display(value_si):g} {units.position}",
            f"a value inside joint {joint}'s range {_range_text(units, lower, upper)}",
        )
    return value_si


def initial_joint_values_si(robot: Robot, scenario: Scenario) -> np.ndarray:
    """(n,) the scenario's initial joint values [rad | m], units and ranges checked."""
    if len(scenario.q0) != robot.n_joints:
        raise InvalidArgumentError(
            f"scenario {scenario.source or scenario.name}: q0",
            list(scenario.q0),
            f"{robot.n_joints} joint values for this robot",
        )
    joints = range(1, robot.n_joints + 1)
    values = joint_values_si(robot, joints, scenario.q0, scenario.q0_units, "initial value")
    return np.array(
        [check_in_range(robot, j, x, "initial value") for j, x in zip(joints, values, strict=True)]
    )


def initial_configuration(robot: Robot, scenario: Scenario) -> np.ndarray:
    """q0 (nq,) from the scenario's joint values (each in its unit) and base pose [m, deg]."""
    values = initial_joint_values_si(robot, scenario)
    pose = np.asarray(scenario.base_pose)
    model_values = np.array([values[k - 1] for k in robot.joint_numbers])
    return make_configuration(robot, model_values, pose[:3], np.radians(pose[3:]))


def passive_targets_si(robot: Robot, scenario: Scenario) -> np.ndarray | None:
    """(p,) the passive targets [rad | m] in ``scenario.passive`` order, units and ranges
    checked; ``None`` when the task sets none."""
    given = passive_target_of(scenario)
    if given is None:
        return None
    values = joint_values_si(robot, scenario.passive, given[0], given[1], "passive target")
    return np.array(
        [check_in_range(robot, j, x, "passive target") for j, x in zip(scenario.passive, values, strict=True)]
    )


def check_joint_inputs(robot: Robot, scenario: Scenario) -> None:
    """Refuse, before anything runs, a scenario whose per-joint inputs do not fit ``robot``
    (:func:`initial_joint_values_si`, :func:`passive_targets_si`)."""
    initial_joint_values_si(robot, scenario)
    passive_targets_si(robot, scenario)


def _per_joint(name: str, value: Any, joints: Sequence[int]) -> list:
    """``value`` as a list with one entry per joint of ``joints``: a sequence in that order,
    or a mapping ``{joint number: value}`` naming each of them."""
    if isinstance(value, Mapping):
        if sorted(value) != sorted(joints):
            raise InvalidArgumentError(name, dict(value), f"one value for each of joints {list(joints)}")
        return [value[j] for j in joints]
    if isinstance(value, str | bytes) or not isinstance(value, Sequence | np.ndarray):
        value = [value]
    value = list(value)
    if len(value) != len(joints):
        raise InvalidArgumentError(
            name, value, f"{len(joints)} values, one for each of joints {list(joints)}"
        )
    return value


def _degrees(name: str, values: list, joints: Sequence[int], robot: Robot) -> tuple[list, list]:
    """Values given in degrees: numbers, each for a revolute joint."""
    out = []
    for joint, value in zip(joints, values, strict=True):
        units = joint_units(robot, joint)
        if units.prismatic:
            raise InvalidArgumentError(
                name, value, f"angles only: joint {joint} is prismatic, so give its target in m (with units)"
            )
        try:
            number = float(value)
        except (TypeError, ValueError):
            number = math.nan
        if not math.isfinite(number):
            raise InvalidArgumentError(name, value, "finite numbers [deg]")
        out.append(number)
    return out, ["deg"] * len(out)


def _with_units(name: str, values: list) -> tuple[list, list]:
    pairs = [parse_joint_value(name, v) for v in values]
    return [v for v, _ in pairs], [u for _, u in pairs]


def _joint_numbers(name: str, value: Any, n_joints: int) -> tuple[int, ...]:
    joints = joint_numbers_arg(name, value)  # a string or a float is refused, never read digit by digit
    if not joints:
        raise InvalidArgumentError(name, value, "at least one passive joint")
    if len(set(joints)) != len(joints):
        raise InvalidArgumentError(name, value, "each joint once")
    for joint in joints:
        if not 1 <= joint <= n_joints:
            raise JointNumberError(name, joint, n_joints)
    return tuple(joints)


def with_overrides(
    scenario: Scenario,
    robot: Robot,
    *,
    passive: Any = None,
    targets: Any = None,
    targets_deg: Any = None,
    q0: Any = None,
    q0_deg: Any = None,
    names: Mapping[str, str] | None = None,
) -> Scenario:
    """``scenario`` with another failure set, passive targets or initial joint values.

    Args:
        scenario: the scenario as loaded.
        robot: the robot it will run on (joint count, types and ranges).
        passive: the free-swinging joints instead of the scenario's (1-based).
        targets: the passive targets with units, one per passive joint: a sequence or a
            mapping ``{joint: value}``, each ``"-30 deg"``, ``"0.1 m"``, ``(value, unit)``.
        targets_deg: the passive targets in degrees (revolute joints only), as ``targets``
            without units.  With ``passive`` and neither, the scenario's target serves
            every passive joint when it is the same for each of its own (else an error).
        q0: initial values of every arm joint with units (as ``targets``).
        q0_deg: initial angles of every arm joint [deg] (revolute arms only).  With
            neither, a shipped scenario (written for SSRMS) starts another arm at zero.
        names: what to call each argument in an error (the CLI passes its option names).

    Returns:
        A new :class:`Scenario`; nothing is run.  :func:`check_joint_inputs` then checks the
        units and the ranges.

    Raises:
        InvalidArgumentError, JointNumberError: naming the argument, the value and what is allowed.
    """
    names = {k: k for k in ("passive", "targets", "targets_deg", "q0", "q0_deg")} | dict(names or {})
    given = {"targets": targets, "targets_deg": targets_deg, "q0": q0, "q0_deg": q0_deg}
    for first, second in (("targets", "targets_deg"), ("q0", "q0_deg")):
        if given[first] is not None and given[second] is not None:
            raise InvalidArgumentError(names[second], given[second], f"not together with {names[first]}")
    changes: dict = {}
    if passive is not None:
        changes["passive"] = _joint_numbers(names["passive"], passive, robot.n_joints)
    joints = changes.get("passive", scenario.passive)
    out = replace(scenario, **changes) if changes else scenario
    current = passive_target_of(out)
    key = "targets" if targets is not None else "targets_deg" if targets_deg is not None else None
    if key is not None:
        if current is None:
            raise InvalidArgumentError(
                names[key], given[key], f"no passive target in scenario {scenario.name}"
            )
        per_joint = _per_joint(names[key], given[key], joints)
        if key == "targets":
            values, units = _with_units(names[key], per_joint)
        else:
            values, units = _degrees(names[key], per_joint, joints, robot)
        out = with_passive_target(out, values, units)
    elif passive is not None and current is not None and tuple(joints) != tuple(scenario.passive):
        values, units = current
        if len(set(zip(values, units, strict=True))) != 1:
            shown = ", ".join(f"{v:g} {u}" for v, u in zip(values, units, strict=True))
            raise InvalidArgumentError(
                names["passive"],
                passive,
                f"passive targets for joints {list(joints)} too ({names['targets']}): the scenario's "
                f"({shown}) belong to joints {list(scenario.passive)}",
            )
        out = with_passive_target(out, values[:1] * len(joints), units[:1] * len(joints))
    every_joint = range(1, robot.n_joints + 1)
    if q0 is not None:
        values, units = _with_units(names["q0"], _per_joint(names["q0"], q0, every_joint))
        out = replace(out, q0=tuple(values), q0_units=tuple(units))
    elif q0_deg is not None:
        values, units = _degrees(
            names["q0_deg"], _per_joint(names["q0_deg"], q0_deg, every_joint), every_joint, robot
        )
        out = replace(out, q0=tuple(values), q0_units=tuple(units))
    elif robot.name != "ssrms" and starts_as_shipped(scenario):
        zero_units = tuple(joint_units(robot, j).position for j in every_joint)
        out = replace(out, q0=(0.0,) * robot.n_joints, q0_units=zero_units)
    return out


def starts_as_shipped(scenario: Scenario) -> bool:
    """Whether ``scenario`` is one of fsjf's own (written for SSRMS, loaded by name) and still
    starts from its file's joint values."""
    if not (scenario.source == f"{scenario.name}.toml" and scenario.name in known_scenarios()):
        return False
    shipped = load_scenario(scenario.name)
    return (scenario.q0, scenario.q0_units) == (shipped.q0, shipped.q0_units)


__all__ = [
    "UNBOUNDED_ANGLE_DEG",
    "check_in_range",
    "check_joint_inputs",
    "initial_configuration",
    "initial_joint_values_si",
    "starts_as_shipped",
    "passive_targets_si",
    "with_overrides",
]
