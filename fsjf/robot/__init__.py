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

from fsjf.lazy_exports import exports_by_module, lazy_attributes

#: Public name -> the module that defines it, imported on first use (so that ``import fsjf.robot``
#: imports none of them; every name of ``__all__`` resolves, and ``dir()`` lists it).
_LAZY = exports_by_module(
    {
        "fsjf.robot.base": ("BASE_PRESETS", "resolve_base"),
        "fsjf.robot.catalog": ("known_robots", "resolve_robot"),
        "fsjf.robot.dh": ("DHRobot", "load_dh_table"),
        "fsjf.robot.limits": ("JointLimits",),
        "fsjf.robot.model": ("Robot", "load_robot"),
        "fsjf.robot.resolve": ("as_robot", "as_robot_spec"),
        "fsjf.robot.robot_spec": ("RobotSpec", "cached_robot"),
        "fsjf.robot.state": (
            "PaperState",
            "base_rotation",
            "check_state",
            "make_configuration",
            "paper_from_pinocchio",
            "pinocchio_from_paper",
        ),
        "fsjf.robot.summary": ("fsjf_version", "model_summary", "robot_identity"),
    }
)


__getattr__, __dir__ = lazy_attributes(__name__, globals(), _LAZY)


#: Every name of the table above.
__all__ = sorted(_LAZY)
