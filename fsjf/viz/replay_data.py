"""Result files for the viewers: load and check them, find their robot, resample them.

A result file is the ``.npz`` of :func:`fsjf.sim.results.save_result` (keys ``t, q, v, tau,
status, message, metadata``), read by the one loader :func:`fsjf.sim.results.load_result`;
:func:`as_replay` cuts a result (a path, arrays or a result object) down to a view's needs, and
:func:`robot_for_result` rebuilds the robot the result was computed with (base override,
locked joints) from its metadata: from its URDF file, or from the URDF text the result
stores when the file is gone; a file that changed since the run is refused.
"""

from __future__ import annotations

import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fsjf.errors import FsjfError, InvalidArgumentError, ResultFileError
from fsjf.robot.catalog import known_robots, resolve_robot
from fsjf.robot.model import Robot, default_urdf_path, load_robot
from fsjf.sim.results import check_trajectory, check_urdf_unchanged, load_result
from fsjf.viz.stored_urdf import robot_from_stored_urdf


@dataclass(frozen=True)
class ReplayData:
    """The part of a result that a view needs.

    Attributes:
        t: (N,) sample times [s], non-decreasing.
        q: (N, nq) configurations, Pinocchio's free-flyer layout ``[r_0 (3) inertial [m],
            quaternion x y z w (4), joint angles [rad]]``.
        metadata: the result's metadata (``robot``, ``base_mass_kg``, ``partition`` ...).
        source: the file it came from, or ``"<arrays>"``.
        status, message: the simulation's (``status < 0``: it stopped early).
    """

    t: np.ndarray
    q: np.ndarray
    metadata: dict = field(default_factory=dict)
    source: str = "<arrays>"
    status: int = 0
    message: str = ""

    def joints(self, kind: str) -> tuple[int, ...]:
        """1-based numbers of the ``"passive"``, ``"active"`` or ``"locked"`` joints (metadata)."""
        part = self.metadata.get("partition")
        values = part.get(kind) if isinstance(part, Mapping) else self.metadata.get(kind)
        if values is None:
            return ()
        try:
            return tuple(sorted(int(k) for k in values))
        except (TypeError, ValueError) as exc:
            raise ResultFileError(self.source, f"metadata {kind} joints {values!r} are not numbers") from exc

    def mode_segments(self) -> list[tuple[float, float, dict[int, str]]]:
        """``[(t_start, t_end [s], {joint: mode}), ...]`` of a run with joint-mode events
        (metadata ``mode_segments``, :mod:`fsjf.sim.event_result`); ``[]`` for other runs."""
        raw = self.metadata.get("mode_segments") or []
        try:
            return [(float(a), float(b), {int(k): str(m) for k, m in modes.items()}) for a, b, modes in raw]
        except (TypeError, ValueError, AttributeError) as exc:
            raise ResultFileError(self.source, f"metadata mode_segments is malformed ({exc})") from exc

    def modes_at(self, t: float) -> dict[int, str]:
        """``{joint: mode}`` at simulation time ``t`` [s] (the later segment at an event time)."""
        segments = self.mode_segments()
        return next((m for a, b, m in reversed(segments) if a <= t), segments[0][2] if segments else {})

    def mode_joints(self) -> tuple[int, ...]:
        """Joints whose mode changes during the run (their colours follow the modes)."""
        segments = self.mode_segments()
        return tuple(
            sorted(k for k in (segments[0][2] if segments else {}) if len({m[k] for *_, m in segments}) > 1)
        )

    def ee_desired_path(self) -> np.ndarray | None:
        """(M, 3) desired end-effector path [m] (inertial frame), or ``None``."""
        raw = self.metadata.get("ee_desired_path_m")
        if raw is None:
            return None
        try:
            path = np.asarray(raw, dtype=float)
        except (TypeError, ValueError) as exc:
            raise ResultFileError(self.source, "metadata ee_desired_path_m is not numbers") from exc
        if path.ndim != 2 or path.shape[1] != 3 or not np.isfinite(path).all():
            raise ResultFileError(
                self.source, f"metadata ee_desired_path_m has shape {path.shape}: expected finite (M, 3)"
            )
        return path


def load_replay(path: str | Path) -> ReplayData:
    """The :class:`ReplayData` of a result file: :func:`fsjf.sim.results.load_result` (the one
    loader, with all its checks) cut down to what a view needs.  Internal to the viewers;
    people use :func:`fsjf.load_result`.

    Raises:
        ResultFileError: as :func:`fsjf.sim.results.load_result`.
    """
    return as_replay(load_result(path))


def _checked(replay: ReplayData) -> ReplayData:
    check_trajectory(replay.source, replay.t, replay.q)
    return replay


def as_replay(result: Any) -> ReplayData:
    """A :class:`ReplayData` from a result path, a ``{"t", "q", "metadata"}`` mapping, or an
    object with ``t``, ``q`` and ``metadata`` attributes (e.g. a ``SimulationResult``)."""
    if isinstance(result, ReplayData):
        return result
    if isinstance(result, (str, Path)):
        return load_replay(result)
    if result is None:
        raise InvalidArgumentError(
            "result",
            None,
            "a result file (.npz), a SimulationResult or ScenarioRun.physics, or a mapping with t and q",
        )
    get = result.get if isinstance(result, Mapping) else lambda k, d=None: getattr(result, k, d)
    t, q, meta = get("t"), get("q"), get("metadata", {})
    status, message = get("status", 0), get("message", "")
    source = str(get("source", "") or "<arrays>")
    if t is None or q is None:
        raise ResultFileError("<arrays>", "need t (N,) and q (N, nq)")
    if isinstance(meta, (str, bytes, np.ndarray)):
        try:
            meta = json.loads(str(np.asarray(meta)[()]) if isinstance(meta, np.ndarray) else meta)
        except ValueError as exc:
            raise ResultFileError("<arrays>", f"metadata is not JSON ({exc})") from exc
    if not isinstance(meta, Mapping):
        raise ResultFileError("<arrays>", "metadata is not a mapping")
    try:
        arrays = np.asarray(t, dtype=float), np.asarray(q, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ResultFileError("<arrays>", f"t or q is not numbers ({exc})") from exc
    try:
        status, message = int(np.asarray(status)), str(np.asarray(message)[()])
    except (TypeError, ValueError) as exc:
        raise ResultFileError("<arrays>", f"status {status!r} is not an integer") from exc
    return _checked(ReplayData(arrays[0], arrays[1], dict(meta), source, status, message))


def _resolve_urdf(
    name: Any, source: str, robot_name: Any = None, stored_text: bool = False
) -> str | Path | None:
    """A URDF path or a known robot's name (``load_robot``'s first argument) for the metadata's
    ``robot`` (a path) and ``robot_name``; ``None`` when that file is not here and the result
    stores the URDF's text (``stored_text``: rebuild from it)."""
    known = robot_name if isinstance(robot_name, str) and robot_name in known_robots() else None
    if name in (None, ""):
        return known or default_urdf_path()
    given = Path(str(name))
    here = Path(source).parent if source != "<arrays>" else Path.cwd()
    for candidate in [given] if given.is_absolute() else [given, here / given]:
        if candidate.is_file():
            return _by_name_if_known(candidate, known)
    if stored_text:
        return None
    if known is not None:  # a path on another machine: load the known robot by name
        return known
    if str(name) in known_robots():
        return str(name)
    shipped = default_urdf_path().parent / f"{given.stem}.urdf"  # "ssrms", or a path on another machine
    if shipped.is_file():
        return shipped
    raise ResultFileError(source, f"its robot {str(name)!r} is neither a file here nor a shipped robot")


def _by_name_if_known(path: Path, known: str | None) -> str | Path:
    """``known`` if ``path`` is that robot's own URDF (so that the loaded robot has its name
    and default ee frame), else ``path``."""
    if known is None:
        return path
    try:
        if resolve_robot(known).urdf.resolve() == path.resolve():
            return known
    except (FsjfError, OSError):
        pass
    return path


def _is_known_urdf(path: str, name: Any) -> bool:
    """Whether ``path`` is the URDF of the known robot ``name`` (loaded by path, not by name)."""
    return isinstance(name, str) and name in known_robots() and _by_name_if_known(Path(path), name) == name


def _source_name(target: str | Path) -> str | None:
    try:
        return resolve_robot(target).name
    except FsjfError:
        return None  # load_robot says why


def _source_file(target: str | Path) -> Path | None:
    """The URDF file ``load_robot(target)`` reads, or ``None`` (``load_robot`` says why)."""
    try:
        return resolve_robot(target).urdf
    except FsjfError:
        return None


def robot_for_result(
    result: Any, urdf: str | Path | None = None, ee_frame: str | None = None, force: bool = False
) -> Robot:
    """Load the robot a result was computed with, and check that its q fits.

    Args:
        result: a result path, a :class:`~fsjf.sim.results.SimulationResult` or a mapping
            with ``t`` (N,) [s], ``q`` (N, nq) and ``metadata``.
        urdf: a robot name or URDF path instead of the metadata's.
        ee_frame: an end-effector frame instead of the metadata's.
        force: use a URDF file that changed since the run (``fsjf view --force``).

    Returns:
        The :class:`~fsjf.robot.model.Robot`, with the result's base and locked joints.

    Uses the metadata's ``robot`` (a URDF path: absolute in files that store ``urdf_text``;
    in older files relative to the working directory or to the result file, or a shipped
    robot's name such as ``"ssrms"``; ``urdf`` overrides it).  When that file is not here,
    the robot is rebuilt from the stored ``urdf_text``
    (:func:`fsjf.viz.stored_urdf.robot_from_stored_urdf`); older files without the text load
    a known robot (:func:`fsjf.robot.catalog.known_robots`) by its ``robot_name``.  A URDF
    file whose SHA-256 is not the metadata's ``urdf_sha256`` (it changed since the run) is
    refused unless ``force``.  Also used: ``ee_frame`` (``ee_frame`` overrides it),
    ``base_override`` (or, in older files, ``base_mass_kg`` and ``base_inertia_kg_m2``) and the locked joints
    (``partition.locked`` with their angles in ``locked_angles_rad``, ``{"4": angle}``).

    Raises:
        ResultFileError: the robot cannot be found or built from the metadata, its URDF
            changed since the run (unless ``force``), it is not the metadata's
            ``robot_name``, or the result's q (N, nq) does not fit its nq.
    """
    replay = as_replay(result)
    meta, src = replay.metadata, replay.source
    robot_name = meta.get("robot_name")
    known = robot_name if isinstance(robot_name, str) and robot_name in known_robots() else None
    if urdf is None:
        target = _resolve_urdf(meta.get("robot"), src, robot_name, meta.get("urdf_text") is not None)
    elif str(urdf) in known_robots():
        target = str(urdf)
    else:
        target = _by_name_if_known(Path(urdf), known)
    if target is not None:
        name = _source_name(target)
        if robot_name and name not in (None, robot_name) and not _is_known_urdf(str(target), robot_name):
            raise ResultFileError(src, f"result was computed for robot {robot_name!r}, not {name!r}")
        file = _source_file(target)
        if file is not None:
            check_urdf_unchanged(src, meta, file, force, how="--force (force=True)")
    angles = meta.get("locked_angles_rad") or {}
    locked_numbers = replay.joints("locked")
    try:
        locked = {int(k): float(angles[str(k)] if str(k) in angles else angles[k]) for k in locked_numbers}
    except (KeyError, TypeError, ValueError) as exc:
        raise ResultFileError(
            src, f"metadata locks joints {list(locked_numbers)} but locked_angles_rad is {angles!r}"
        ) from exc
    if "base_override" in meta:  # the override itself (None: the URDF's base)
        override = meta["base_override"] or {}
        if not isinstance(override, Mapping):
            raise ResultFileError(src, f"metadata base_override {override!r} is not a mapping")
        kwargs = {
            k: override[k] for k in ("base_mass_kg", "base_inertia_kg_m2") if override.get(k) is not None
        }
    else:  # files written before base_override: the base body's values
        kwargs = {k: meta[k] for k in ("base_mass_kg", "base_inertia_kg_m2") if meta.get(k) is not None}
    kwargs = {"locked": locked, "ee_frame": ee_frame or meta.get("ee_frame") or None, **kwargs}
    if target is None:  # the file is not here: the URDF text the result stores
        robot = robot_from_stored_urdf(meta, src, **kwargs)
    else:
        try:
            robot = load_robot(target, **kwargs)
        except FsjfError as exc:
            raise ResultFileError(src, f"cannot build its robot: {exc}") from exc
    check_fits(robot, replay)
    return robot


def check_fits(robot: Robot, result: Any) -> None:
    """Raise :class:`ResultFileError` unless the result fits ``robot``: the metadata's
    ``robot_name`` (and ``joint_names``, when there) are the robot's, its base
    (``base_mass_kg``, ``base_inertia_kg_m2``, when there) is the robot's, and q has
    ``robot.nq`` columns."""
    replay = as_replay(result)
    meta = replay.metadata
    robot_name = meta.get("robot_name")
    if (
        robot_name
        and robot.name
        and robot.name != robot_name
        and not _is_known_urdf(robot.source, robot_name)
    ):
        raise ResultFileError(
            replay.source, f"result was computed for robot {robot_name!r}, not {robot.name!r}"
        )
    _check_base(robot, replay)
    joint_names = meta.get("joint_names")
    if joint_names is not None and tuple(map(str, joint_names)) != tuple(robot.joint_names):
        raise ResultFileError(
            replay.source,
            f"result's joints {list(joint_names)} are not robot {robot.name!r}'s {list(robot.joint_names)}",
        )
    if replay.q.shape[1] != robot.nq:
        raise ResultFileError(
            replay.source,
            f"q has {replay.q.shape[1]} columns but robot {Path(robot.source).name!r} has nq = {robot.nq}"
            f" (7 + {robot.nq - 7} joints): another robot, or other locked joints?",
        )
    for number in replay.joints("passive") + replay.joints("locked"):
        if not 1 <= number <= robot.n_joints:
            raise ResultFileError(
                replay.source, f"metadata names joint {number}; the robot has 1..{robot.n_joints}"
            )


#: Relative tolerance on the base mass and inertia when a result is matched to a robot.
_BASE_RTOL = 1e-9


def _check_base(robot: Robot, replay: ReplayData) -> None:
    """The result's base (metadata) is the robot's: else the centre of mass, the base motion
    and every coupling drawn for it would belong to another body."""
    meta = replay.metadata
    mass, inertia = meta.get("base_mass_kg"), meta.get("base_inertia_kg_m2")
    try:
        same_mass = mass is None or np.isclose(float(mass), robot.base_mass_kg, rtol=_BASE_RTOL, atol=0.0)
        same_inertia = inertia is None or np.allclose(
            np.asarray(inertia, float).reshape(3, 3), robot.base_inertia_kg_m2, rtol=_BASE_RTOL, atol=0.0
        )
    except (TypeError, ValueError) as exc:
        raise ResultFileError(replay.source, f"metadata base {mass!r}, {inertia!r} is not numbers") from exc
    if not (same_mass and same_inertia):
        shown = np.asarray(inertia, float).reshape(3, 3).tolist() if inertia is not None else "?"
        raise ResultFileError(
            replay.source,
            f"result was computed with a base of {mass} kg, I_0 = {shown} kg m^2, but the robot has "
            f"{robot.base_mass_kg:g} kg, I_0 = {np.asarray(robot.base_inertia_kg_m2).tolist()} kg m^2: "
            "load the robot with that base (or use fsjf.viz.robot_for_result)",
        )


def resample(replay: ReplayData, fps: float, speed: float = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """``(t_sim (K,), q (K, nq))`` at ``fps`` frames per second of playback at ``speed``.

    Frame k shows simulation time ``t[0] + k * speed / fps``; positions and joint angles are
    interpolated linearly, the quaternion by normalized linear interpolation.
    """
    t, q = replay.t, replay.q.copy()
    quat = q[:, 3:7]
    flips = np.cumprod(np.where(np.einsum("ij,ij->i", quat[1:], quat[:-1]) < 0, -1.0, 1.0))
    quat[1:] *= flips[:, None]  # one hemisphere, so that interpolation takes the short way
    count = int(np.floor((t[-1] - t[0]) * fps / speed + 1e-9)) + 1
    times = t[0] + np.arange(count) * speed / fps
    out = np.column_stack([np.interp(times, t, q[:, j]) for j in range(q.shape[1])])
    out[:, 3:7] /= np.linalg.norm(out[:, 3:7], axis=1, keepdims=True)
    return times, out
