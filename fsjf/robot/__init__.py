"""The robot: its description (DH tables, URDF writer and safe reader, catalogue of named
arms), the Pinocchio model on a free-flyer root, and the state conventions.

- :mod:`~fsjf.robot.dh`: modified-DH tables (``robots/ssrms.toml``);
- :mod:`~fsjf.robot.urdf_writer`, :mod:`~fsjf.robot.urdf_reader`: URDF out and (screened) in,
  both through yourdfpy's object model;
- :mod:`~fsjf.robot.limits`: the joints' position, velocity and effort limits;
- :mod:`~fsjf.robot.catalog`: named arms (SSRMS, example-robot-data's);
- :mod:`~fsjf.robot.model`: :func:`load_robot`, the :class:`Robot` (free flyer, gravity zero);
- :mod:`~fsjf.robot.base`: base overrides, both halves or a preset (``"paper-light"``);
- :mod:`~fsjf.robot.resolve`: a Robot, a name, a URDF path or a spec, alike (:func:`as_robot`);
- :mod:`~fsjf.robot.robot_spec`: a picklable recipe for a robot (for worker processes);
- :mod:`~fsjf.robot.free_flyer`, :mod:`~fsjf.robot.state`: configuration algebra, the paper's
  state against Pinocchio's, and state validation;
- :mod:`~fsjf.robot.summary`: the model summary of ``fsjf info`` and a robot's identity for reports.
"""

from fsjf.robot.base import BASE_PRESETS, resolve_base
from fsjf.robot.catalog import known_robots, resolve_robot
from fsjf.robot.dh import DHRobot, load_dh_table
from fsjf.robot.limits import JointLimits
from fsjf.robot.model import Robot, load_robot
from fsjf.robot.resolve import as_robot, as_robot_spec
from fsjf.robot.robot_spec import RobotSpec, cached_robot
from fsjf.robot.state import (
    PaperState,
    base_rotation,
    check_state,
    make_configuration,
    paper_from_pinocchio,
    pinocchio_from_paper,
)
from fsjf.robot.summary import fsjf_version, model_summary, robot_identity

__all__ = [
    "BASE_PRESETS",
    "as_robot",
    "as_robot_spec",
    "base_rotation",
    "cached_robot",
    "check_state",
    "DHRobot",
    "JointLimits",
    "known_robots",
    "load_dh_table",
    "fsjf_version",
    "load_robot",
    "make_configuration",
    "model_summary",
    "paper_from_pinocchio",
    "PaperState",
    "pinocchio_from_paper",
    "resolve_base",
    "resolve_robot",
    "robot_identity",
    "Robot",
    "RobotSpec",
]
