"""The unit of each joint's quantities at fsjf's edges, and values written with their unit.

Inside fsjf every joint coordinate is SI: a revolute (or continuous) joint's angle in rad,
its rate in rad/s and its torque in N m; a prismatic joint's displacement in m, its rate in
m/s and its force in N.  Where people read or write them (the CLI, scenario files, the
summary JSON, verdicts, figures, viewer labels) each joint carries its own *display unit*:

========== ========= ========= =======
joint      position  rate      effort
========== ========= ========= =======
revolute   deg       deg/s     N m
prismatic  m         m/s       N
========== ========= ========= =======

A value typed by a person carries its unit: ``"-30 deg"``, ``"0.5rad"``, ``"0.1 m"``,
``"100 mm"`` (:func:`parse_joint_value`).  It is stored as ``(value, unit)`` in display
units (``"deg"`` or ``"m"``) and checked against the joint it is for once the robot is
known (:func:`joint_values_si`): an angle for a prismatic joint, or a length for a revolute
one, is refused by name.
"""

from __future__ import annotations

import math
import re
from collections.abc import Sequence
from dataclasses import dataclass

from fsjf.errors import InvalidArgumentError, JointNumberError

#: URDF joint types whose coordinate is an angle.
ANGULAR_TYPES = ("revolute", "continuous")
#: Display units of positions: angles in deg, lengths in m.
DISPLAY_UNITS = ("deg", "m")
#: Units accepted on typed values -> (display unit, factor to the display unit).
_UNITS = {"deg": ("deg", 1.0), "rad": ("deg", 180.0 / math.pi), "m": ("m", 1.0), "mm": ("m", 1e-3)}
_VALUE = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*([a-zA-Z]+)\s*$")


@dataclass(frozen=True)
class JointUnits:
    """The display units of one joint (see the module docstring).

    Attributes:
        joint: the joint number (1-based).
        type: its URDF type (``revolute``, ``continuous`` or ``prismatic``).
        position: ``"deg"`` or ``"m"``; rate: ``"deg/s"`` or ``"m/s"``; effort: ``"N m"`` or ``"N"``.
    """

    joint: int
    type: str
    position: str
    rate: str
    effort: str

    @property
    def prismatic(self) -> bool:
        return self.position == "m"

    @property
    def quantity(self) -> str:
        """``"angle"`` or ``"displacement"``, for messages."""
        return "displacement" if self.prismatic else "angle"

    def to_display(self, value_si: float) -> float:
        """A position or rate in SI (rad, rad/s | m, m/s) in this joint's display unit."""
        return float(value_si) if self.prismatic else math.degrees(value_si)

    def from_display(self, value: float) -> float:
        """A position or rate in this joint's display unit (deg | m) in SI (rad | m)."""
        return float(value) if self.prismatic else math.radians(value)


def units_of_type(joint: int, joint_type: str) -> JointUnits:
    """The :class:`JointUnits` of joint ``joint`` whose URDF type is ``joint_type``."""
    if joint_type in ANGULAR_TYPES:
        return JointUnits(joint, joint_type, "deg", "deg/s", "N m")
    if joint_type == "prismatic":
        return JointUnits(joint, joint_type, "m", "m/s", "N")
    raise InvalidArgumentError(f"joint {joint} type", joint_type, "revolute, continuous or prismatic")


def joint_units(robot, joint: int) -> JointUnits:
    """The display units of arm joint ``joint`` (1-based) of ``robot`` (a
    :class:`~fsjf.robot.model.Robot`; locked joints included)."""
    types = robot.joint_types
    if not (isinstance(joint, int) and 1 <= joint <= len(types)):
        raise JointNumberError("joint", joint, len(types))
    return units_of_type(joint, types[joint - 1])


def parse_joint_value(name: str, text) -> tuple[float, str]:
    """``(value, display unit)`` of a value typed with its unit.

    Args:
        name: what to call it in an error (e.g. ``"--target"``).
        text: ``"<number> <unit>"`` with unit ``deg``, ``rad``, ``m`` or ``mm`` (the space
            is optional), or a ``(value, unit)`` pair.

    Returns:
        The value in display units (``deg`` for angles, ``m`` for lengths) and that unit.

    Raises:
        InvalidArgumentError: no number, no unit, an unknown unit or a non-finite number.
    """
    if isinstance(text, tuple | list) and len(text) == 2:
        number, unit = text
        try:
            number = float(number)
        except (TypeError, ValueError):
            number = math.nan
    else:
        match = _VALUE.match(str(text))
        number, unit = (float(match.group(1)), match.group(2)) if match else (math.nan, "")
    unit = str(unit).lower()
    if unit not in _UNITS or not math.isfinite(number):
        raise InvalidArgumentError(
            name, text, "a finite number with its unit: deg or rad for an angle, m or mm for a displacement"
        )
    display, factor = _UNITS[unit]
    return number * factor, display


def joint_values_si(
    robot, joints: Sequence[int], values: Sequence[float], units: Sequence[str], name: str
) -> list[float]:
    """Display-unit values for ``joints`` (one each) in SI (rad | m), each unit checked
    against its joint's type.

    Args:
        robot: the :class:`~fsjf.robot.model.Robot`.
        joints: joint numbers (1-based).
        values: (len(joints),) values in ``units``.
        units: (len(joints),) ``"deg"`` or ``"m"`` each.
        name: what to call them in an error (e.g. ``"passive target"``).

    Raises:
        InvalidArgumentError: a length for a revolute joint or an angle for a prismatic one
            (naming the joint and the unit it needs), or lengths that differ.
    """
    if not (len(joints) == len(values) == len(units)):
        raise InvalidArgumentError(name, list(values), f"{len(joints)} values for joints {list(joints)}")
    out = []
    for joint, value, unit in zip(joints, values, units, strict=True):
        want = joint_units(robot, joint)
        if unit != want.position:
            raise InvalidArgumentError(
                f"{name} of joint {joint}",
                f"{value:g} {unit}",
                f"a {want.quantity} in {want.position} (joint {joint} is {want.type})",
            )
        out.append(want.from_display(value))
    return out


def format_joint_value(units: JointUnits, value_si: float | None, digits: int = 4) -> str:
    """``"-30.0013 deg"`` or ``"0.1000 m"``: an SI position shown in the joint's unit."""
    if value_si is None or not math.isfinite(value_si):
        return "n/a"
    return f"{units.to_display(value_si):.{digits}f} {units.position}"


__all__ = [
    "ANGULAR_TYPES",
    "DISPLAY_UNITS",
    "JointUnits",
    "format_joint_value",
    "joint_units",
    "joint_values_si",
    "parse_joint_value",
    "units_of_type",
]
