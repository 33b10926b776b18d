"""Meshcat views of fsjf results: the arm, its passive joints, the ee frame and path, the CoM.

What is drawn (world = inertial frame, metres):

- the base box and the links, from the URDF's visual primitives (Pinocchio's VISUAL
  ``GeometryModel``; URDF box / cylinder / sphere -> meshcat ``Box`` / ``Cylinder`` /
  ``Sphere``; a URDF cylinder's axis is z, meshcat's is y, so cylinders get a +90 deg
  turn about x), in the URDF's material colours;
- each passive (free-swinging) joint highlighted: its housing in :data:`PASSIVE_JOINT_RGBA`
  (red) and the rest of the link it drives in :data:`PASSIVE_LINK_RGBA` (orange); the
  housings of locked joints in :data:`LOCKED_JOINT_RGBA` (dark grey);
- the ``ee`` frame as a triad (x red, y green, z blue);
- the end-effector path as a line (:data:`EE_PATH_RGB`), and the desired path of the
  result's metadata, when there is one, in :data:`DESIRED_PATH_RGB`;
- the system centre of mass (``pin.centerOfMass``) as a sphere seen through the other
  bodies (:data:`COM_RGB`).

meshcat's orbit camera always looks at the world origin, so the scene (with meshcat's grid,
which marks the inertial origin) is shifted to put the motion's centre there, and the
camera is backed off until every joint position of the motion is in view.

Two ways to show a result file (``.npz`` of :func:`fsjf.simulate.save_result`, read here
by :func:`load_replay`, never unpickling):

- :func:`write_replay_html`: a self-contained HTML page (meshcat's viewer script inline, the
  scene and a meshcat ``Animation`` as embedded messages) that plays from ``file://`` with
  no network.  ``replay.html#t=12.5`` opens paused at t = 12.5 s of playback; ``#legend=0``
  hides the legend.  No meshcat server is involved: the commands are recorded in process.
- :class:`LiveViewer` + :func:`play`: meshcat's server, bound to 127.0.0.1 only, in a child
  process that :meth:`LiveViewer.close` (also run at exit) terminates; the child also
  exits by itself when its parent dies.

``python -m fsjf.viz`` is that child (a loopback meshcat server); people use ``fsjf view``.
"""

from __future__ import annotations

import atexit
import base64
import contextlib
import html
import io
import json
import os
import select
import subprocess
import sys
import tempfile
import time
import xml.etree.ElementTree as ET
import zipfile
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from fsjf.errors import FsjfError, InvalidArgumentError, ResultFileError
from fsjf.fileio import atomic_write_text, check_output_dir
from fsjf.model import Robot, default_urdf_path, load_robot

RESULT_KEYS = ("t", "q", "v", "tau", "status", "message", "metadata")

BACKGROUND_TOP_RGB = (0.97, 0.97, 0.97)
BACKGROUND_BOTTOM_RGB = (0.78, 0.78, 0.78)
PASSIVE_JOINT_RGBA = (0.90, 0.10, 0.08, 1.0)
PASSIVE_LINK_RGBA = (1.00, 0.55, 0.05, 1.0)
LOCKED_JOINT_RGBA = (0.22, 0.22, 0.22, 1.0)
EE_PATH_RGB = (0.05, 0.62, 0.22)
DESIRED_PATH_RGB = (0.80, 0.10, 0.70)
COM_RGB = (0.45, 0.10, 0.65)
COM_RADIUS_M = 0.25
TRIAD_SCALE_M = 1.5
CAMERA_FOV_DEG = 75.0  # meshcat's default camera
_HOUSING_MATERIAL = "fsjf_joint"  # robots/ssrms.urdf: the visual that is a joint's housing
_ROOT = "fsjf"


class ViewerError(FsjfError, RuntimeError):
    """The meshcat server could not be started or stopped answering."""


# -- result files ---------------------------------------------------------------------------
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
    """Read a result ``.npz`` (keys ``t, q, v, tau, status, message, metadata``) without pickle.

    Raises:
        ResultFileError: missing or corrupt file, missing keys, bad shapes or values, or
            metadata that is not a JSON object.
    """
    path = Path(path)
    if not path.is_file():
        raise ResultFileError(path, "no such file")
    try:
        with path.open("rb") as fh:
            magic = fh.read(6)
    except OSError as exc:
        raise ResultFileError(path, f"unreadable ({exc.strerror or exc})") from exc
    if magic == b"\x93NUMPY":
        raise ResultFileError(path, "a single .npy array, not an .npz archive")
    if not magic.startswith(b"PK"):
        raise ResultFileError(path, "corrupt: not an .npz (zip) archive")
    try:
        with np.load(path, allow_pickle=False) as npz:
            missing = [k for k in RESULT_KEYS if k not in npz.files]
            if missing:
                raise ResultFileError(path, f"missing keys {missing} (it has {sorted(npz.files)})")
            t, q, v = (np.asarray(npz[k], dtype=float) for k in ("t", "q", "v"))
            meta_text = str(npz["metadata"][()])
            status, message = int(npz["status"]), str(npz["message"][()])
    except ResultFileError:
        raise
    except Exception as exc:  # BadZipFile, zlib.error, ValueError (object arrays), OSError ...
        kind = "truncated or damaged archive" if isinstance(exc, zipfile.BadZipFile) else "unreadable"
        raise ResultFileError(path, f"corrupt .npz file, {kind} ({type(exc).__name__}: {exc})") from exc
    try:
        meta = json.loads(meta_text)
    except ValueError as exc:
        raise ResultFileError(path, f"metadata is not JSON ({exc})") from exc
    if not isinstance(meta, dict):
        raise ResultFileError(path, "metadata is not a JSON object")
    replay = ReplayData(t=t, q=q, metadata=meta, source=str(path), status=status, message=message)
    return _checked(replay, v_rows=v.shape[0] if v.ndim else -1)


def _checked(replay: ReplayData, v_rows: int | None = None) -> ReplayData:
    t, q, src = replay.t, replay.q, replay.source
    if t.ndim != 1 or t.size == 0 or q.ndim != 2 or q.shape[0] != t.size or q.shape[1] < 7:
        raise ResultFileError(src, f"t has shape {t.shape} and q {q.shape}: expected (N,) and (N, nq >= 7)")
    if v_rows is not None and v_rows != t.size:
        raise ResultFileError(src, f"v has {v_rows} rows but t has {t.size} samples")
    if not (np.isfinite(t).all() and np.isfinite(q).all()):
        bad = int(np.flatnonzero(~(np.isfinite(t) & np.isfinite(q).all(axis=1)))[0])
        raise ResultFileError(src, f"t or q holds NaN or inf (first at sample {bad})")
    if np.any(np.diff(t) < 0):
        raise ResultFileError(src, "t is not non-decreasing")
    if np.any(np.linalg.norm(q[:, 3:7], axis=1) < 1e-9):
        raise ResultFileError(src, "q holds a zero base quaternion (q[:, 3:7])")
    return replay


def as_replay(result: Any) -> ReplayData:
    """A :class:`ReplayData` from a result path, a ``{"t", "q", "metadata"}`` mapping, or an
    object with ``t``, ``q`` and ``metadata`` attributes (e.g. a ``SimulationResult``)."""
    if isinstance(result, ReplayData):
        return result
    if isinstance(result, (str, Path)):
        return load_replay(result)
    get = result.get if isinstance(result, Mapping) else lambda k, d=None: getattr(result, k, d)
    t, q, meta = get("t"), get("q"), get("metadata", {})
    status, message = get("status", 0), get("message", "")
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
    return _checked(ReplayData(arrays[0], arrays[1], dict(meta), "<arrays>", status, message))


def _resolve_urdf(name: Any, source: str) -> Path:
    if name in (None, ""):
        return default_urdf_path()
    given = Path(str(name))
    here = Path(source).parent if source != "<arrays>" else Path.cwd()
    for candidate in [given] if given.is_absolute() else [given, here / given]:
        if candidate.is_file():
            return candidate
    shipped = default_urdf_path().parent / f"{given.stem}.urdf"  # "ssrms", or a path on another machine
    if shipped.is_file():
        return shipped
    raise ResultFileError(source, f"its robot {str(name)!r} is neither a file here nor a shipped robot")


def robot_for_result(result: Any, urdf: str | Path | None = None) -> Robot:
    """Load the robot a result was computed with, and check that its q fits.

    Uses the metadata's ``robot`` (a URDF path, relative to the working directory or to the
    result file, or a shipped robot's name such as ``"ssrms"``; ``urdf`` overrides it),
    ``base_mass_kg`` and ``base_inertia_kg_m2`` (the base override) and the locked joints
    (``partition.locked`` with their angles in ``locked_angles_rad``, ``{"4": angle}``).

    Raises:
        ResultFileError: the robot cannot be found or built from the metadata, or the
            result's q (N, nq) does not fit its nq.
    """
    replay = as_replay(result)
    meta, src = replay.metadata, replay.source
    path = Path(urdf) if urdf is not None else _resolve_urdf(meta.get("robot"), src)
    angles = meta.get("locked_angles_rad") or {}
    locked_numbers = replay.joints("locked")
    try:
        locked = {int(k): float(angles[str(k)] if str(k) in angles else angles[k]) for k in locked_numbers}
    except (KeyError, TypeError, ValueError) as exc:
        raise ResultFileError(
            src, f"metadata locks joints {list(locked_numbers)} but locked_angles_rad is {angles!r}"
        ) from exc
    kwargs = {k: meta[k] for k in ("base_mass_kg", "base_inertia_kg_m2") if meta.get(k) is not None}
    try:
        robot = load_robot(path, locked=locked, **kwargs)
    except FsjfError as exc:
        raise ResultFileError(src, f"cannot build its robot: {exc}") from exc
    check_fits(robot, replay)
    return robot


def check_fits(robot: Robot, result: Any) -> None:
    """Raise :class:`ResultFileError` unless the result's q has ``robot.nq`` columns."""
    replay = as_replay(result)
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


# -- the scene ------------------------------------------------------------------------------
def _hex(rgb) -> int:
    r, g, b = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


def _urdf_materials(urdf_path: str) -> dict[str, list[str]]:
    """``{link name: [material name of each visual, in order]}`` ("" where none)."""
    try:
        root = ET.parse(urdf_path).getroot()
    except (OSError, ET.ParseError):
        return {}
    out = {}
    for link in root.iter("link"):
        names = []
        for visual in link.findall("visual"):
            material = visual.find("material")
            names.append("" if material is None else material.get("name", ""))
        out[link.get("name", "")] = names
    return out


def _meshcat_geometry(obj) -> tuple[Any, np.ndarray] | None:
    """meshcat geometry and the transform (4, 4) from it to the Pinocchio geometry frame."""
    import meshcat.geometry as mg

    geom, kind = obj.geometry, type(obj.geometry).__name__
    if kind == "Box":
        return mg.Box((2.0 * np.asarray(geom.halfSide)).tolist()), np.eye(4)
    if kind in ("Cylinder", "Capsule"):  # a capsule is drawn as its cylinder
        turn = np.eye(4)
        turn[:3, :3] = pin.utils.rotate("x", np.pi / 2)  # meshcat's y axis -> URDF's z axis
        return mg.Cylinder(2.0 * float(geom.halfLength), float(geom.radius)), turn
    if kind == "Sphere":
        return mg.Sphere(float(geom.radius)), np.eye(4)
    return None


class ArmScene:
    """The meshcat scene of one robot: static objects, and node transforms per configuration.

    Nodes (under ``/meshcat/fsjf``): ``robot/<joint name>`` per joint (world placement
    ``data.oMi``), with its geometry objects and, on the ee's joint, the ee triad as
    children; ``com`` (the centre of mass); ``ee_path`` and ``ee_desired_path`` (lines).
    """

    def __init__(self, robot: Robot, passive=(), locked=()):
        self.robot = robot
        self.model = robot.model
        self.data = robot.model.createData()
        self.passive = tuple(passive)
        self.locked = tuple(locked)
        try:
            self.geom_model = pin.buildGeomFromUrdf(self.model, robot.source, pin.GeometryType.VISUAL)
        except (RuntimeError, ValueError, OSError) as exc:
            raise ViewerError(f"cannot read the visuals of {robot.source!r}: {exc}") from exc
        self.skipped: list[str] = []
        self.joint_ids = list(range(1, self.model.njoints))

    def _joint_path(self, jid: int) -> str:
        return f"{_ROOT}/robot/{self.model.names[jid].replace('/', '_')}"

    def _link_frames(self, numbers) -> set[int]:
        """Frame ids of the links directly after the arm joints ``numbers`` (1-based)."""
        names = {self.robot.joint_names[k - 1] for k in numbers}
        frames = self.model.frames
        return {
            i
            for i, f in enumerate(frames)
            if f.type == pin.FrameType.BODY and frames[f.parentFrame].name in names
        }

    def _colours(self) -> list[tuple[float, ...]]:
        materials = _urdf_materials(self.robot.source)
        passive, locked = self._link_frames(self.passive), self._link_frames(self.locked)
        seen: dict[str, int] = {}
        out = []
        for obj in self.geom_model.geometryObjects:
            link = self.model.frames[obj.parentFrame].name
            index = seen.get(link, 0)
            seen[link] = index + 1
            names = materials.get(link, [])
            housing = index < len(names) and names[index] == _HOUSING_MATERIAL
            rgba = tuple(float(c) for c in obj.meshColor)
            if obj.parentFrame in passive:
                rgba = PASSIVE_JOINT_RGBA if housing else PASSIVE_LINK_RGBA
            elif obj.parentFrame in locked and housing:
                rgba = LOCKED_JOINT_RGBA
            out.append(rgba)
        return out

    def draw(self, vis, replay: ReplayData | None = None) -> None:
        """Send the static scene (and the camera, background, paths of ``replay``) to ``vis``."""
        import meshcat.geometry as mg

        vis[_ROOT].delete()
        for obj, rgba in zip(self.geom_model.geometryObjects, self._colours(), strict=True):
            converted = _meshcat_geometry(obj)
            if converted is None:
                self.skipped.append(obj.name)
                continue
            geometry, offset = converted
            material = mg.MeshPhongMaterial(color=_hex(rgba), opacity=float(rgba[3]))
            node = vis[f"{self._joint_path(obj.parentJoint)}/{obj.name}"]
            node.set_object(geometry, material)
            node.set_transform(obj.placement.homogeneous @ offset)
        ee = self.model.frames[self.robot.ee_frame_id]
        triad = vis[f"{self._joint_path(ee.parentJoint)}/{self.robot.ee_frame}_triad"]
        triad.set_object(mg.triad(TRIAD_SCALE_M))
        triad.set_transform(ee.placement.homogeneous)
        com_material = mg.MeshPhongMaterial(
            color=_hex(COM_RGB), transparent=True, opacity=0.95, depthTest=False
        )
        vis[f"{_ROOT}/com"].set_object(mg.Sphere(COM_RADIUS_M), com_material)
        vis["/Background"].set_property("top_color", list(BACKGROUND_TOP_RGB))
        vis["/Background"].set_property("bottom_color", list(BACKGROUND_BOTTOM_RGB))
        if replay is None:
            return
        self._line(vis, "ee_path", self.ee_positions(replay.q), EE_PATH_RGB)
        desired = replay.ee_desired_path()
        if desired is not None:
            self._line(vis, "ee_desired_path", desired, DESIRED_PATH_RGB)
        self.set_camera(vis, replay.q)

    @staticmethod
    def _line(vis, name: str, points: np.ndarray, rgb) -> None:
        import meshcat.geometry as mg

        geometry = mg.PointsGeometry(np.ascontiguousarray(points.T, dtype=np.float32))
        vis[f"{_ROOT}/{name}"].set_object(mg.Line(geometry, mg.LineBasicMaterial(color=_hex(rgb))))

    def transforms(self, q: np.ndarray) -> dict[str, np.ndarray]:
        """``{node path: (4, 4) world placement}`` of every moving node at ``q`` (nq,)."""
        pin.forwardKinematics(self.model, self.data, q)
        com = pin.centerOfMass(self.model, self.data, q)
        out = {self._joint_path(j): self.data.oMi[j].homogeneous.copy() for j in self.joint_ids}
        placement = np.eye(4)
        placement[:3, 3] = com
        out[f"{_ROOT}/com"] = placement
        return out

    def show(self, vis, q: np.ndarray) -> None:
        """Move the live scene to configuration ``q`` (nq,)."""
        for path, matrix in self.transforms(np.asarray(q, float)).items():
            vis[path].set_transform(matrix)

    def ee_positions(self, qs: np.ndarray) -> np.ndarray:
        """(N, 3) ee frame origins [m], inertial frame, for configurations ``qs`` (N, nq)."""
        out = np.empty((len(qs), 3))
        for k, q in enumerate(qs):
            pin.framesForwardKinematics(self.model, self.data, q)
            out[k] = self.data.oMf[self.robot.ee_frame_id].translation
        return out

    def set_camera(self, vis, qs: np.ndarray) -> None:
        """Frame the motion: centre it where meshcat's camera looks, then back the camera off.

        meshcat's orbit camera always looks at the world origin, so the whole scene (ours
        under ``/meshcat``, and meshcat's grid and axes, which mark the inertial origin) is
        shifted by minus the centre of the joints' bounding box over the motion.
        """
        points = []
        for q in qs[:: max(1, len(qs) // 60)]:
            pin.framesForwardKinematics(self.model, self.data, q)
            points.extend(self.data.oMi[j].translation.copy() for j in self.joint_ids)
            points.append(self.data.oMf[self.robot.ee_frame_id].translation.copy())
        points = np.array(points)
        shift = np.eye(4)
        shift[:3, 3] = -(points.min(axis=0) + points.max(axis=0)) / 2
        for node in ("/meshcat", "/Grid", "/Axes"):
            vis[node].set_transform(shift)
        x, y, z = camera_position(points + shift[:3, 3])  # the camera's frame is turned +90 deg about x
        vis["/Cameras/default/rotated/<object>"].set_property("position", [x, z, -y])


def camera_position(points: np.ndarray, margin: float = 0.9) -> np.ndarray:
    """(3,) camera position [m] that sees ``points`` (M, 3) when looking at the origin.

    Looks from the side of the points' best-fit plane (its normal, tipped upwards), far
    enough back that every point is within ``margin`` of a square field of view.
    """
    centred = points - points.mean(axis=0)
    normal = np.linalg.svd(centred, full_matrices=False)[2][-1] if len(points) >= 3 else np.zeros(3)
    default = np.array([1.0, -1.0, 0.6])
    if normal @ default < 0:
        normal = -normal
    u = normal + 0.5 * default / np.linalg.norm(default) + np.array([0.0, 0.0, 0.3])
    u[2] = np.clip(u[2], -0.8 * np.linalg.norm(u[:2]) - 1e-3, 1.2 * np.linalg.norm(u[:2]) + 1e-3)
    u /= np.linalg.norm(u)
    right = np.cross(u, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, u)
    tan_half = np.tan(np.radians(CAMERA_FOV_DEG) / 2) * margin
    depth_needed = points @ u + np.maximum(np.abs(points @ right), np.abs(points @ up)) / tan_half
    return u * max(float(depth_needed.max()), 2.0)


# -- self-contained HTML ----------------------------------------------------------------------
class _Recorder:
    """A meshcat "window" that keeps the scene's commands instead of sending them to a server.

    ``meshcat.Visualizer(window=_Recorder())`` then works as usual; ``static_html()`` asks
    :meth:`get_scene` for the page.  Floats are packed in single precision (~1 um at 10 m).
    """

    def __init__(self, title: str = "fsjf replay", legend: str = ""):
        self.commands: dict[tuple, bytes] = {}
        self.title, self.legend = title, legend

    def send(self, command) -> None:
        import umsgpack

        data = command.lower()
        kind, path = data["type"], data["path"]
        if kind == "delete":
            prefix = path.rstrip("/") + "/"
            for key in [k for k in self.commands if k[1] == path or k[1].startswith(prefix)]:
                del self.commands[key]
            return
        key = (kind, path, data.get("property"))
        self.commands.pop(key, None)  # a repeated command moves to the end
        self.commands[key] = umsgpack.packb(data, force_float_precision="single")

    def get_scene(self) -> str:
        import meshcat

        script = Path(meshcat.__file__).with_name("viewer").joinpath("dist", "main.min.js").read_text("utf-8")
        ordered = sorted(self.commands.items(), key=lambda item: item[0][0] == "set_animation")
        blobs = ",\n".join(f'"{base64.b64encode(data).decode("ascii")}"' for _, data in ordered)
        return _PAGE.format(
            title=html.escape(self.title), legend=self.legend, viewer_js=script, commands=blobs
        )


_PAGE = """<!DOCTYPE html>
<html lang="en">
<head>
<meta charset="utf-8">
<title>{title}</title>
<style>
body {{ margin: 0; overflow: hidden; font: 13px/1.35 sans-serif; }}
#meshcat-pane {{ width: 100vw; height: 100vh; overflow: hidden; }}
#fsjf-legend {{ position: absolute; left: 8px; top: 8px; padding: 6px 9px; color: #222;
  background: rgba(255, 255, 255, 0.82); border-radius: 4px; pointer-events: none; }}
#fsjf-legend i {{ display: inline-block; width: 10px; height: 10px; margin-right: 5px; }}
</style>
</head>
<body>
<div id="meshcat-pane"></div>
<div id="fsjf-legend">{legend}</div>
<script>
{viewer_js}
</script>
<script>
(function () {{
  var viewer = new MeshCat.Viewer(document.getElementById("meshcat-pane"));
  window.viewer = viewer;
  var commands = [
{commands}
  ];
  commands.forEach(function (text) {{
    var raw = atob(text), bytes = new Uint8Array(raw.length);
    for (var i = 0; i < raw.length; i++) bytes[i] = raw.charCodeAt(i);
    viewer.handle_command_bytearray(bytes);
  }});
  var params = new URLSearchParams(window.location.hash.slice(1));
  if (params.has("t")) {{
    viewer.animator.pause();
    viewer.animator.seek(parseFloat(params.get("t")));
  }}
  if (params.get("legend") === "0") document.getElementById("fsjf-legend").style.display = "none";
}})();
</script>
</body>
</html>
"""


def _legend(robot: Robot, replay: ReplayData) -> str:
    def swatch(rgb, text):
        r, g, b = (int(round(255 * c)) for c in rgb[:3])
        return f'<i style="background: rgb({r}, {g}, {b})"></i>{html.escape(text)}'

    meta = replay.metadata
    name = meta.get("scenario") or Path(replay.source).stem
    passive = ", ".join(map(str, replay.joints("passive"))) or "none"
    rows = [
        f"<b>{html.escape(str(name))}</b> &mdash; {html.escape(Path(robot.source).stem)}, "
        f"t = {replay.t[0]:g}..{replay.t[-1]:g} s",
        swatch(PASSIVE_JOINT_RGBA, f"passive joint(s): {passive}"),
        swatch(PASSIVE_LINK_RGBA, "link driven by a passive joint"),
        swatch(EE_PATH_RGB, "end-effector path"),
    ]
    if replay.joints("locked"):
        rows.append(
            swatch(LOCKED_JOINT_RGBA, "locked joint(s): " + ", ".join(map(str, replay.joints("locked"))))
        )
    if replay.ee_desired_path() is not None:
        rows.append(swatch(DESIRED_PATH_RGB, "desired path"))
    rows.append(swatch(COM_RGB, "centre of mass"))
    if replay.status < 0:
        rows.append(f"<b>stopped early</b> (status {replay.status}): {html.escape(replay.message[:200])}")
    return "<br>".join(rows)


def replay_html(robot: Robot, result: Any, fps: float = 30, *, speed: float = 1.0) -> str:
    """The self-contained replay page (see the module docstring) as a string."""
    import meshcat
    from meshcat.animation import Animation

    for name, value in (("fps", fps), ("speed", speed)):
        if not (isinstance(value, (int, float, np.number)) and np.isfinite(value) and value > 0):
            raise InvalidArgumentError(name, value, "a finite number > 0")
    replay = as_replay(result)
    check_fits(robot, replay)
    scene = ArmScene(robot, replay.joints("passive"), replay.joints("locked"))
    title = f"fsjf: {replay.metadata.get('scenario') or Path(replay.source).stem}"
    vis = meshcat.Visualizer(window=_Recorder(title, _legend(robot, replay)))
    scene.draw(vis, replay)
    _, qs = resample(replay, fps, speed)
    scene.show(vis, qs[0])
    animation = Animation(default_framerate=fps)
    for frame, q in enumerate(qs):
        with animation.at_frame(vis, frame) as frame_vis:
            for path, matrix in scene.transforms(q).items():
                frame_vis[path].set_transform(matrix)
    vis.set_animation(animation, play=True, repetitions=1)
    return vis.static_html()


def write_replay_html(
    robot: Robot, result: Any, html_path: str | Path, fps: float = 30, *, speed: float = 1.0
) -> Path:
    """Write the self-contained, offline replay page of ``result`` to ``html_path`` atomically.

    Args:
        robot: the robot the result belongs to (e.g. :func:`robot_for_result`).
        result: a result ``.npz`` path, a ``SimulationResult``, or a mapping with ``t`` (N,),
            ``q`` (N, nq) and ``metadata``.
        html_path: output file; its directory must exist.
        fps: animation frames per second of playback.
        speed: simulation seconds per second of playback.

    Returns the path written.  Raises :class:`InvalidArgumentError` for a missing output
    directory and :class:`ResultFileError` for a result that is bad or does not fit ``robot``.
    """
    html_path = check_output_dir(html_path)
    return atomic_write_text(html_path, replay_html(robot, result, fps, speed=speed))


# -- live viewer ----------------------------------------------------------------------------------
class LiveViewer:
    """meshcat's server on 127.0.0.1 in a child process, and a ``meshcat.Visualizer`` on it.

    Use as a context manager (or call :meth:`close`; it also runs at interpreter exit).
    ``timeout_s`` bounds every request to the server, so a dead server raises
    :class:`ViewerError` instead of hanging.
    """

    def __init__(self, timeout_s: float = 20.0):
        import meshcat
        import zmq

        self._zmq = zmq
        self.timeout_s = float(timeout_s)
        self._stderr = tempfile.TemporaryFile()  # unlinked already; read only if the server fails
        self._proc = subprocess.Popen(
            [sys.executable, "-u", "-m", "fsjf.viz"],
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=self._stderr,
            start_new_session=True,  # Ctrl-C goes to us; we stop the server ourselves
        )
        atexit.register(self.close)
        try:
            lines = self._read_urls()
            with contextlib.redirect_stdout(io.StringIO()):  # meshcat prints the URL itself
                self.vis = meshcat.Visualizer(zmq_url=lines["zmq_url"])
            self._configure_socket()
        except BaseException:
            self.close()
            raise
        self.url: str = self.vis.url()

    def _read_urls(self) -> dict[str, str]:
        """The server's ``zmq_url=`` and ``web_url=`` lines (raw reads: nothing left in a buffer)."""
        found: dict[str, str] = {}
        deadline = time.monotonic() + self.timeout_s
        fd, pending = self._proc.stdout.fileno(), b""
        while len(found) < 2:
            if b"\n" in pending:
                line, pending = pending.split(b"\n", 1)
                key, _, value = line.decode("utf-8", "replace").strip().partition("=")
                if key in ("zmq_url", "web_url"):
                    found[key] = value
                continue
            ready, _, _ = select.select([fd], [], [], max(0.0, deadline - time.monotonic()))
            chunk = os.read(fd, 4096) if ready else b""
            if not chunk:  # timeout, or the server exited
                self._stderr.seek(0)
                lines = self._stderr.read().decode("utf-8", "replace").strip().splitlines() or ["no output"]
                raise ViewerError(
                    f"the meshcat server did not start (exit status {self._proc.poll()}): {lines[-1][:200]}"
                )
            pending += chunk
        return found

    def _configure_socket(self) -> None:
        socket = self.vis.window.zmq_socket
        socket.setsockopt(self._zmq.RCVTIMEO, int(1000 * self.timeout_s))
        socket.setsockopt(self._zmq.LINGER, 0)

    @property
    def pid(self) -> int:
        """Process id of the server."""
        return self._proc.pid

    @property
    def port(self) -> int:
        """TCP port of the web page (on 127.0.0.1)."""
        return int(self.url.split(":")[2].split("/")[0])

    @contextlib.contextmanager
    def answering(self):
        """Context in which a server that stops answering raises :class:`ViewerError`."""
        try:
            yield self.vis
        except self._zmq.Again as exc:
            raise ViewerError(f"the meshcat server (pid {self.pid}) stopped answering") from exc

    def wait_for_browser(self, timeout_s: float | None = None) -> bool:
        """Block until a browser shows the page (True), or ``timeout_s`` passes (False).

        Polls, so Ctrl-C interrupts it.
        """
        socket = self.vis.window.zmq_socket
        socket.send(b"wait")
        deadline = None if timeout_s is None else time.monotonic() + timeout_s
        while not socket.poll(100):
            if deadline is not None and time.monotonic() > deadline:
                socket.close(linger=0)
                self.vis.window.connect_zmq()
                self._configure_socket()
                return False
        socket.recv()
        return True

    def close(self) -> None:
        """Stop the server and wait for it; safe to call twice."""
        atexit.unregister(self.close)
        vis = getattr(self, "vis", None)
        if vis is not None:
            vis.window.zmq_socket.close(linger=0)
        proc = self._proc
        if proc.poll() is None:
            proc.terminate()
            try:
                proc.wait(timeout=3)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()
        if proc.stdout is not None:
            proc.stdout.close()
        self._stderr.close()

    def __enter__(self) -> LiveViewer:
        return self

    def __exit__(self, *exc) -> None:
        self.close()


def play(
    viewer: LiveViewer,
    scene: ArmScene,
    replay: ReplayData,
    *,
    speed: float = 1.0,
    fps: float = 30.0,
    loop: bool = False,
) -> int:
    """Play ``replay`` in real time (times ``speed``) on a live viewer; returns frames sent.

    Shows the newest sample whose time has come, at most ``fps`` times per second, so a
    slow link skips frames rather than falling behind.  With ``loop``, starts over until
    interrupted.
    """
    t, q = replay.t, replay.q
    sent, last = 0, -1
    start = time.monotonic()
    with viewer.answering():
        while True:
            now = time.monotonic()
            sim_t = t[0] + (now - start) * speed
            k = int(np.searchsorted(t, sim_t, side="right")) - 1
            if k != last:
                scene.show(viewer.vis, q[min(k, len(t) - 1)])
                sent, last = sent + 1, k
            if k >= len(t) - 1:
                if not loop:
                    return sent
                time.sleep(1.0 / fps)  # hold the last frame for one frame, then start over
                start, last = time.monotonic(), -1
                continue
            time.sleep(max(0.0, 1.0 / fps - (time.monotonic() - now)))


# -- the server child process (python -m fsjf.viz) --------------------------------------------
def serve_loopback() -> None:
    """Run meshcat's ZMQ/websocket bridge with its web server on 127.0.0.1 only.

    Prints ``zmq_url=...`` and ``web_url=...`` lines, then serves until terminated or until
    its parent process dies.
    """
    import tornado.ioloop
    import tornado.web
    from meshcat.servers import zmqserver

    class LoopbackApplication(tornado.web.Application):
        def listen(self, port, address=None, **kwargs):  # meshcat would listen on every interface
            return super().listen(port, address="127.0.0.1", **kwargs)

    class LoopbackBridge(zmqserver.ZMQWebSocketBridge):
        def make_app(self):
            return LoopbackApplication(
                [
                    (
                        r"/static/(.*)",
                        zmqserver.StaticFileHandlerNoCache,
                        {"path": zmqserver.VIEWER_ROOT, "default_filename": zmqserver.VIEWER_HTML},
                    ),
                    (r"/", zmqserver.WebSocketHandler, {"bridge": self}),
                ]
            )

        def wait_for_websockets(self):
            # meshcat answers "wait" with a direct socket send from a timer callback; the
            # ZMQStream then misses the next request's edge-triggered wake-up and the server
            # stops answering.  Replying through the stream keeps it in step.
            if self.websocket_pool:
                self.zmq_stream.send(b"ok")
            else:
                self.ioloop.call_later(0.1, self.wait_for_websockets)

    parent = os.getppid()
    bridge = LoopbackBridge(host="127.0.0.1")
    print(f"zmq_url={bridge.zmq_url}\nweb_url={bridge.web_url}", flush=True)
    devnull = os.open(os.devnull, os.O_WRONLY)
    os.dup2(devnull, 1)  # nobody reads our stdout from now on: never block on a full pipe

    def watch_parent():
        if os.getppid() != parent:
            bridge.ioloop.stop()

    tornado.ioloop.PeriodicCallback(watch_parent, 250).start()
    with contextlib.suppress(KeyboardInterrupt):
        bridge.run()


__all__ = [
    "ArmScene",
    "LiveViewer",
    "ReplayData",
    "ViewerError",
    "as_replay",
    "camera_position",
    "check_fits",
    "load_replay",
    "play",
    "replay_html",
    "resample",
    "robot_for_result",
    "serve_loopback",
    "write_replay_html",
]

if __name__ == "__main__":
    serve_loopback()
