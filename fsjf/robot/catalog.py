"""Robots by name: the shipped SSRMS and arms of ``example-robot-data``.

``example-robot-data`` ships no Python module (5.0.0, the version crocoddyl's loaders pin,
and 6.0.0 alike): its URDFs live in the installed package data, under ``<site-packages>/cmeel.prefix/share/example-robot-data/robots``.
That directory is also the mesh package path (``package://<pkg>/...`` resolves inside it).
Install it with the ``robots`` extra (``pip install 'fsjf[robots]'``).
"""

from __future__ import annotations

import site
import sys
import sysconfig
from dataclasses import dataclass
from pathlib import Path

from fsjf.errors import RobotFileError

#: name -> (URDF path inside example-robot-data's robots directory, default ee frame).
EXAMPLE_ROBOTS = {
    "ur5": ("ur_description/urdf/ur5_robot.urdf", "tool0"),
    "panda": ("panda_description/urdf/panda.urdf", "panda_hand_tcp"),
    "kinova": ("kinova_description/robots/kinova.urdf", "j2s6s200_end_effector"),
    "z1": ("z1_description/urdf/z1.urdf", "gripperStator"),
}
SSRMS = "ssrms"


@dataclass(frozen=True)
class RobotSource:
    """Where a robot description comes from.

    Attributes:
        name: the robot's name (``ssrms``, ``ur5``, ... or the URDF file stem).
        urdf: path of the URDF file.
        ee_frame: default end-effector frame (``None``: decide from the model).
        package_dirs: directories in which ``package://`` mesh URIs resolve.
    """

    name: str
    urdf: Path
    ee_frame: str | None
    package_dirs: tuple[Path, ...] = ()


def example_robot_data_dir() -> Path | None:
    """``.../cmeel.prefix/share/example-robot-data/robots`` if installed, else ``None``."""
    roots = {sysconfig.get_paths()["purelib"], sysconfig.get_paths()["platlib"], *sys.path}
    try:
        roots.update(site.getsitepackages())
    except AttributeError:  # pragma: no cover - virtualenv without getsitepackages
        pass
    for root in roots:
        candidate = Path(root) / "cmeel.prefix" / "share" / "example-robot-data" / "robots"
        if candidate.is_dir():
            return candidate
    return None


def known_robots() -> list[str]:
    """The robot names that every ``robot`` argument accepts besides a Robot or a URDF path.

    Returns:
        ``["ssrms", "ur5", "panda", "kinova", "z1"]`` (no physical quantities); the
        example-robot-data arms need the ``robots`` extra.
    """
    return [SSRMS, *EXAMPLE_ROBOTS]


def resolve_robot(name_or_path: str | Path | None) -> RobotSource:
    """A :class:`RobotSource` for ``ssrms`` (default), an example-robot-data name, or a URDF path."""
    from fsjf.robots import ssrms_urdf_path

    if name_or_path is None or str(name_or_path) == SSRMS:
        return RobotSource(SSRMS, ssrms_urdf_path(), "ee")
    key = str(name_or_path)
    if key in EXAMPLE_ROBOTS:
        base = example_robot_data_dir()
        if base is None:
            raise RobotFileError(
                key,
                "example-robot-data is not installed: pip install 'fsjf[robots]' "
                "(or pip install example-robot-data)",
            )
        relative, ee = EXAMPLE_ROBOTS[key]
        return RobotSource(key, base / relative, ee, (base,))
    path = Path(key)
    if path.suffix.lower() != ".urdf" and not path.exists():
        raise RobotFileError(key, f"not a URDF path nor a known robot name ({', '.join(known_robots())})")
    return RobotSource(path.stem, path, None, (path.parent,))
