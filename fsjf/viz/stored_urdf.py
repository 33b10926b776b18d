"""The robot of a result whose URDF file is gone, rebuilt from the URDF text the result stores.

:func:`fsjf.sim.setup.urdf_record` stores in every result's metadata the URDF's absolute path
(``robot``), its SHA-256 (``urdf_sha256``) and its text (``urdf_text``; meshes are not
stored).  :func:`robot_from_stored_urdf` writes that text, byte for byte, to a private
temporary directory and loads it as any URDF (the same screening and checks), so the model
is the one of the run.  The directory is removed when the robot is garbage-collected, or
at exit.  Its meshes resolve where they still exist (the old URDF's directory, a catalogue
robot's installed package); the viewer leaves out those that do not
(:class:`fsjf.viz.scene.ArmScene`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import re
import shutil
import tempfile
import weakref
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from fsjf.errors import FsjfError, ResultFileError
from fsjf.robot.catalog import known_robots, resolve_robot
from fsjf.robot.model import Robot, load_robot

#: The start of the note (``Robot.notes``) of a robot rebuilt from a result's stored text.
REBUILT_NOTE = "rebuilt from the URDF text stored in the result"


def _file_stem(meta: Mapping[str, Any]) -> str:
    """A safe file stem that gives the rebuilt robot its recorded name: ``robot_name``
    (``ssrms``, ``ur5``, or a URDF's stem), else the stem of the recorded path."""
    for candidate in (meta.get("robot_name"), Path(str(meta.get("robot") or "")).stem):
        if isinstance(candidate, str) and re.fullmatch(r"[A-Za-z0-9_][A-Za-z0-9_.-]*", candidate):
            return candidate
    return "robot"


def _mesh_dirs(meta: Mapping[str, Any]) -> tuple[str, ...]:
    """Where the stored URDF's meshes may still be: the recorded URDF's directory (if it
    exists) and a catalogue robot's package directories (if installed here)."""
    dirs = []
    recorded = Path(str(meta.get("robot") or ""))
    if recorded.is_absolute() and recorded.parent.is_dir():
        dirs.append(str(recorded.parent))
    name = meta.get("robot_name")
    if isinstance(name, str) and name in known_robots():
        try:
            dirs += [str(p) for p in resolve_robot(name).package_dirs]
        except FsjfError:  # example-robot-data not installed here
            pass
    return tuple(dirs)


def robot_from_stored_urdf(meta: Mapping[str, Any], source: str, **load_kwargs: Any) -> Robot:
    """The robot of the URDF text in a result's metadata.

    Args:
        meta: the result's metadata, with ``urdf_text`` (and ``urdf_sha256``, ``robot``,
            ``robot_name``).
        source: the result (for messages).
        **load_kwargs: :func:`fsjf.robot.model.load_robot`'s keywords (locked joints, base,
            ee frame).

    Returns:
        The :class:`~fsjf.robot.model.Robot`, named as recorded, with a note starting
        :data:`REBUILT_NOTE`; its ``source`` is the private copy of the text.

    Raises:
        ResultFileError: the text is not text, does not match ``urdf_sha256``, or is not a
            URDF that fsjf loads.
    """
    text, recorded = meta.get("urdf_text"), meta.get("urdf_sha256")
    if not isinstance(text, str):
        raise ResultFileError(source, "its stored URDF text is not text")
    payload = text.encode("utf-8")
    if isinstance(recorded, str) and hashlib.sha256(payload).hexdigest() != recorded:
        raise ResultFileError(source, "its stored URDF text does not match its SHA-256 (a damaged file?)")
    folder = Path(tempfile.mkdtemp(prefix="fsjf-urdf-"))
    try:
        path = folder / f"{_file_stem(meta)}.urdf"
        path.write_bytes(payload)
        robot = load_robot(path, **load_kwargs)
    except FsjfError as exc:
        shutil.rmtree(folder, ignore_errors=True)
        raise ResultFileError(source, f"cannot build its robot from the stored URDF text: {exc}") from exc
    except BaseException:
        shutil.rmtree(folder, ignore_errors=True)
        raise
    note = f"{REBUILT_NOTE} ({meta.get('robot')} is not here)"
    robot = dataclasses.replace(
        robot,
        package_dirs=(*robot.package_dirs, *_mesh_dirs(meta)),
        notes=(*robot.notes, note),
    )
    weakref.finalize(robot, shutil.rmtree, str(folder), True)
    return robot


__all__ = ["REBUILT_NOTE", "robot_from_stored_urdf"]
