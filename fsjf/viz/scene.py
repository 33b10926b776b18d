"""The meshcat scene of one robot: what is drawn, in which colours, and the camera.

What is drawn (world = inertial frame, metres):

- the base box and the links, from the URDF's visual primitives (Pinocchio's VISUAL
  ``GeometryModel``; URDF box / cylinder / sphere -> meshcat ``Box`` / ``Cylinder`` /
  ``Sphere``; a URDF cylinder's axis is z, meshcat's is y, so cylinders get a +90 deg
  turn about x), and its mesh files (``.dae`` / ``.stl`` / ``.obj``, ``package://`` URIs
  resolved in ``Robot.package_dirs``) as meshcat mesh geometry, in the URDF's material
  colours; other geometry, and visuals whose mesh file is missing (e.g. a robot rebuilt
  from a result's stored URDF text), are left out and listed in :attr:`ArmScene.skipped`;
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
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from fsjf.errors import ViewerError
from fsjf.robot.model import Robot
from fsjf.viz.replay_data import ReplayData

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


def _hex(rgb) -> int:
    r, g, b = (int(round(255 * min(max(float(c), 0.0), 1.0))) for c in rgb[:3])
    return (r << 16) | (g << 8) | b


def _urdf_materials(urdf: str | ET.Element) -> dict[str, list[str]]:
    """``{link name: [material name of each visual, in order]}`` ("" where none), of a URDF
    file or its parsed root."""
    try:
        root = urdf if isinstance(urdf, ET.Element) else ET.parse(urdf).getroot()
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
    loader = _MESH_LOADERS.get(Path(obj.meshPath or "").suffix.lower())
    if loader is None or not Path(obj.meshPath).is_file():
        return None
    try:
        mesh = getattr(mg, loader).from_file(obj.meshPath)
    except (OSError, UnicodeDecodeError, ValueError):
        return None
    return mesh, np.diag([*np.asarray(obj.meshScale, dtype=float), 1.0])


#: mesh file suffix -> meshcat geometry class that reads it (``from_file``)
_MESH_LOADERS = {".dae": "DaeMeshGeometry", ".stl": "StlMeshGeometry", ".obj": "ObjMeshGeometry"}


def _package_dirs(robot: Robot) -> list[str]:
    """``robot.package_dirs`` and their two parents: example-robot-data's URIs are
    ``package://example-robot-data/robots/...`` with ``.../example-robot-data/robots`` given."""
    out: list[str] = []
    for folder in robot.package_dirs:
        for candidate in (Path(folder), *list(Path(folder).parents)[:2]):
            if str(candidate) not in out:
                out.append(str(candidate))
    return out


def _mesh_file(filename: str, urdf_dir: Path, package_dirs: list[str]) -> Path | None:
    """The file a URDF mesh ``filename`` names (``package://`` URIs in ``package_dirs``, as
    Pinocchio resolves them; relative paths from ``urdf_dir``), or ``None`` when it is missing."""
    if filename.startswith("package://"):
        rest = filename[len("package://") :]
        return next((Path(d) / rest for d in package_dirs if (Path(d) / rest).is_file()), None)
    path = Path(filename.removeprefix("file://"))
    path = path if path.is_absolute() else urdf_dir / path
    return path if path.is_file() else None


def _visuals_without_missing_meshes(model: pin.Model, urdf_path: str, package_dirs: list[str]):
    """``(GeometryModel, parsed URDF, ["link: mesh (not found)", ...])``: the VISUAL geometry
    with the visuals whose mesh file is missing left out (Pinocchio refuses the whole model
    for one missing mesh, e.g. of a robot rebuilt from a result's stored URDF text)."""
    root = ET.parse(urdf_path).getroot()
    missing = []
    for link in root.iter("link"):
        for visual in link.findall("visual"):
            mesh = visual.find("geometry/mesh")
            if mesh is None:
                continue
            found = _mesh_file(mesh.get("filename", ""), Path(urdf_path).parent, package_dirs)
            if found is None:
                link.remove(visual)
                missing.append(f"{link.get('name')}: {mesh.get('filename')} (not found)")
            else:
                mesh.set("filename", str(found))  # the text below has no directory of its own
    text = ET.tostring(root, encoding="unicode")
    geom = pin.buildGeomFromUrdfString(model, text, pin.GeometryType.VISUAL, package_dirs=package_dirs)
    return geom, root, missing


class ArmScene:
    """The meshcat scene of one robot: static objects, and node transforms per configuration.

    Nodes (under ``/meshcat/fsjf``): ``robot/<joint name>`` per joint (world placement
    ``data.oMi``), with its geometry objects and, on the ee's joint, the ee triad as
    children; ``com`` (the centre of mass); ``ee_path`` and ``ee_desired_path`` (lines).
    The objects of ``mode_joints`` (joints whose mode changes at events) are drawn once per
    mode (:meth:`mode_nodes`), coloured as that mode: free red/orange, locked dark grey.
    """

    def __init__(self, robot: Robot, passive=(), locked=(), mode_joints=()):
        self.robot = robot
        self.mode_joints = tuple(mode_joints)
        self.model = robot.model
        self.data = robot.model.createData()
        self.passive = tuple(passive)
        self.locked = tuple(locked)
        dirs = _package_dirs(robot)
        self._missing: list[str] = []  # visuals left out: their mesh file is missing
        self._materials: str | ET.Element = robot.source
        try:
            self.geom_model = pin.buildGeomFromUrdf(
                self.model, robot.source, pin.GeometryType.VISUAL, package_dirs=dirs
            )
        except ValueError:  # a mesh file not found: draw the rest
            try:
                self.geom_model, self._materials, self._missing = _visuals_without_missing_meshes(
                    self.model, robot.source, dirs
                )
            except (RuntimeError, ValueError, OSError, ET.ParseError) as exc:
                raise ViewerError(f"cannot read the visuals of {robot.source!r}: {exc}") from exc
        except (RuntimeError, OSError) as exc:
            raise ViewerError(f"cannot read the visuals of {robot.source!r}: {exc}") from exc
        self.skipped: list[str] = list(self._missing)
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

    def _housings(self) -> list[bool]:
        """Per geometry object: whether it is a joint's housing (robots/ssrms.urdf's material)."""
        materials = _urdf_materials(self._materials)
        seen: dict[str, int] = {}
        out = []
        for obj in self.geom_model.geometryObjects:
            link = self.model.frames[obj.parentFrame].name
            index = seen.get(link, 0)
            seen[link] = index + 1
            names = materials.get(link, [])
            out.append(index < len(names) and names[index] == _HOUSING_MATERIAL)
        return out

    @staticmethod
    def mode_colour(obj, housing: bool, mode: str) -> tuple[float, ...]:
        """The colour of a joint's housing or link in ``mode`` (active: the URDF's)."""
        if mode == "free":
            return PASSIVE_JOINT_RGBA if housing else PASSIVE_LINK_RGBA
        if mode == "locked" and housing:
            return LOCKED_JOINT_RGBA
        return tuple(float(c) for c in obj.meshColor)

    def _colours(self) -> list[tuple[float, ...]]:
        passive, locked = self._link_frames(self.passive), self._link_frames(self.locked)
        out = []
        for obj, housing in zip(self.geom_model.geometryObjects, self._housings(), strict=True):
            mode = (
                "free" if obj.parentFrame in passive else "locked" if obj.parentFrame in locked else "active"
            )
            out.append(self.mode_colour(obj, housing, mode))
        return out

    def mode_nodes(self) -> dict[str, tuple[int, str]]:
        """``{node path: (joint, mode)}`` of the mode variants drawn for :attr:`mode_joints`:
        each of their objects once per mode, under ``<joint node>/mode_<joint>_<mode>``; the
        page shows the variant of the mode at each frame (``visible``)."""
        out = {}
        for joint in self.mode_joints:
            frames = self._link_frames([joint])
            for obj in self.geom_model.geometryObjects:
                if obj.parentFrame in frames:
                    for mode in ("active", "free", "locked"):
                        out[f"{self._joint_path(obj.parentJoint)}/mode_{joint}_{mode}"] = (joint, mode)
        return out

    def draw(self, vis, replay: ReplayData | None = None) -> None:
        """Send the static scene (and the camera, background, paths of ``replay``) to ``vis``."""
        import meshcat.geometry as mg

        vis[_ROOT].delete()
        self.skipped = list(self._missing)
        changing = {f: k for k in self.mode_joints for f in self._link_frames([k])}
        for obj, rgba, housing in zip(
            self.geom_model.geometryObjects, self._colours(), self._housings(), strict=True
        ):
            converted = _meshcat_geometry(obj)
            if converted is None:
                self.skipped.append(obj.name)
                continue
            geometry, offset = converted
            joint_path = self._joint_path(obj.parentJoint)
            variants = [("", rgba)]
            if obj.parentFrame in changing:  # one copy per mode; the page shows the current one
                k = changing[obj.parentFrame]
                variants = [
                    (f"mode_{k}_{m}/", self.mode_colour(obj, housing, m))
                    for m in ("active", "free", "locked")
                ]
            for prefix, colour in variants:
                material = mg.MeshPhongMaterial(color=_hex(colour), opacity=float(colour[3]))
                node = vis[f"{joint_path}/{prefix}{obj.name}"]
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
