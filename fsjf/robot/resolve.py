"""One convention for "which robot": a :class:`Robot`, a catalogue name, a URDF path or a
:class:`RobotSpec` are accepted alike by every public function that needs a robot.

- :func:`as_robot`: any of those (or ``None``: SSRMS) -> a :class:`Robot`; a ``Robot`` with no
  overrides is returned as it is (no reload);
- :func:`as_robot_spec`: the same -> a picklable :class:`RobotSpec`, for worker processes.

Overrides are :func:`fsjf.robot.model.load_robot`'s keywords (``base``, ``base_mass_kg``,
``base_inertia_kg_m2``, ``locked``, ``ee_frame``); ``None`` means "not given".  Given with a
``Robot`` or a ``RobotSpec``, they replace that robot's own choices (a new base replaces the
whole base override, never one half of it).
"""

from __future__ import annotations

import os
from typing import Any

from fsjf.errors import InvalidArgumentError
from fsjf.robot.base import resolve_base
from fsjf.robot.catalog import known_robots
from fsjf.robot.model import Robot, load_robot
from fsjf.robot.robot_spec import RobotSpec

#: What a "robot" argument may be, for error messages.
ROBOT_KINDS = "a Robot, a RobotSpec, a robot name ({names}) or a URDF path"
OVERRIDES = ("base", "base_mass_kg", "base_inertia_kg_m2", "locked", "ee_frame")
_BASE_KEYS = ("base", "base_mass_kg", "base_inertia_kg_m2")


def _check_overrides(robot: Any, overrides: dict) -> dict:
    """The given (not ``None``) overrides, after checking ``robot``'s type and their names."""
    if robot is not None and not isinstance(robot, (Robot, RobotSpec, str, os.PathLike)):
        raise InvalidArgumentError("robot", robot, ROBOT_KINDS.format(names=", ".join(known_robots())))
    unknown = sorted(set(overrides) - set(OVERRIDES))
    if unknown:
        raise InvalidArgumentError(unknown[0], overrides[unknown[0]], "one of " + ", ".join(OVERRIDES))
    return {k: v for k, v in overrides.items() if v is not None}


def _recipe(robot: Any) -> dict:
    """``load_robot`` keywords (and ``robot``) that rebuild ``robot`` (a Robot or a RobotSpec)."""
    if isinstance(robot, RobotSpec):
        return {
            "robot": robot.urdf,
            "base_mass_kg": robot.base_mass_kg,
            "base_inertia_kg_m2": robot.inertia_matrix_kg_m2,
            "locked": dict(robot.locked),
            "ee_frame": robot.ee_frame,
        }
    recipe = dict(robot.recipe)
    if not recipe:
        raise InvalidArgumentError(
            "robot", robot, "a Robot made by load_robot (this one has no recipe to rebuild it from)"
        )
    name = recipe["robot"]
    if name is not None and name not in known_robots():
        recipe["robot"] = robot.source  # the resolved path: independent of the working directory
    return recipe


def _merged(robot: Any, overrides: dict) -> dict:
    """``robot``'s recipe (a Robot's or a RobotSpec's; a name's or path's is just that) with
    ``overrides``; a base override replaces the whole base."""
    if isinstance(robot, (Robot, RobotSpec)):
        recipe = _recipe(robot)
    else:
        recipe = {"robot": robot, "base_mass_kg": None, "base_inertia_kg_m2": None}
    if any(k in overrides for k in _BASE_KEYS):
        mass, inertia = resolve_base(
            overrides.pop("base", None),
            overrides.pop("base_mass_kg", None),
            overrides.pop("base_inertia_kg_m2", None),
        )
        recipe["base_mass_kg"], recipe["base_inertia_kg_m2"] = mass, inertia
    recipe.update(overrides)
    return recipe


def as_robot(robot: Robot | RobotSpec | str | os.PathLike | None = None, **overrides: Any) -> Robot:
    """The :class:`Robot` meant by ``robot``, with ``overrides`` applied.

    Args:
        robot: a :class:`Robot` (returned as is when there are no overrides), a
            :class:`RobotSpec`, a catalogue name (:func:`fsjf.robot.catalog.known_robots`),
            a URDF path, or ``None`` (SSRMS).
        **overrides: ``base``, ``base_mass_kg`` [kg], ``base_inertia_kg_m2`` [kg m^2],
            ``locked`` ({joint number: angle [rad]}), ``ee_frame``, as
            :func:`fsjf.robot.model.load_robot`; ``None`` values are ignored.

    Returns:
        A :class:`Robot`.

    Raises:
        InvalidArgumentError: ``robot`` of another type, or an unknown override.
        Everything :func:`fsjf.robot.model.load_robot` raises.

    Example::

        as_robot("ur5", base="paper-light")
    """
    overrides = _check_overrides(robot, overrides)
    if isinstance(robot, Robot) and not overrides:
        return robot
    recipe = _merged(robot, overrides)
    return load_robot(recipe.pop("robot"), **recipe)


def as_robot_spec(robot: Robot | RobotSpec | str | os.PathLike | None = None, **overrides: Any) -> RobotSpec:
    """The picklable :class:`RobotSpec` of ``robot`` (same arguments as :func:`as_robot`).

    A name or path is not loaded here: the spec is checked where it is first loaded.
    """
    overrides = _check_overrides(robot, overrides)
    if isinstance(robot, RobotSpec) and not overrides:
        return robot
    recipe = _merged(robot, overrides)
    return RobotSpec.create(
        recipe.get("robot"),
        recipe.get("base_mass_kg"),
        recipe.get("base_inertia_kg_m2"),
        recipe.get("locked"),
        recipe.get("ee_frame"),
    )


__all__ = ["as_robot", "as_robot_spec"]
