"""Reading URDF files safely, through yourdfpy, before Pinocchio sees them.

In this order:

1. **Screen** the raw bytes: size cap, and any ``<!DOCTYPE`` or ``<!ENTITY`` declaration is
   refused before any parser runs (a URDF never needs a DTD), so entity expansion ("billion
   laughs") cannot hang the parser and external entities cannot read local files.
2. **Parse** with a strict lxml parser that resolves, loads and fetches nothing and
   recovers from nothing (``yourdfpy.URDF.load`` is not used: it silently re-parses
   malformed XML in recovery mode).  yourdfpy builds its typed object model from the tree
   (``Robot``, ``Link``, ``Joint``, ``Limit``, ``Inertial``); no mesh file is opened.
3. **Limits**, joint by joint (named): a revolute or prismatic joint needs a ``<limit>``
   with lower <= upper, velocity >= 0 and effort >= 0, all finite (urdfdom refuses
   ``inf``); a continuous joint's position is unbounded; velocity and effort values >=
   :data:`~fsjf.robot.limits.UNBOUNDED_SENTINEL` mean unbounded.
4. **Physics**: every ``<inertial>`` has a finite mass > 0 and a symmetric positive definite
   inertia (the triangle inequality of the principal moments is enforced on DH tables,
   not on URDFs, whose exported inertias often miss it by rounding), or is exactly zero
   (mass 0, inertia 0 or none): a massless link, the same as one without ``<inertial>``.
   Whether each moving joint still moves some inertia is checked on the built model
   (:func:`fsjf.robot.model.load_robot`): massless tool frames on fixed joints are fine.
5. **Continuous joints** become revolute joints with limits +-:data:`UNBOUNDED_RAD` in the
   text handed to Pinocchio (one angle in q, not Pinocchio's (cos, sin)); the object model
   is edited and written by yourdfpy.

:func:`read_urdf` returns a :class:`UrdfDocument`.  A file that passed every check is
remembered by content (:mod:`fsjf.robot.urdf_cache`), so the next process that reads the same
bytes gets the same document without importing yourdfpy (about 1 s, through trimesh).
"""

from __future__ import annotations

import copy
import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import pinocchio as pin

from fsjf.errors import InvalidArgumentError, InvalidMassError, RobotFileError
from fsjf.robot import urdf_cache
from fsjf.robot.limits import check_joint_limit, unbounded_if_sentinel
from fsjf.validation import check_inertia

if TYPE_CHECKING:
    import yourdfpy

_DTD = re.compile(rb"<!\s*(DOCTYPE|ENTITY)", re.IGNORECASE)
#: Largest URDF accepted [bytes]: real ones are well below 1 MB.
MAX_URDF_BYTES = 20_000_000
#: Limits written for continuous joints turned revolute [rad] (dynamics ignore limits).
UNBOUNDED_RAD = 1e6
#: Joint types with one coordinate.
ONE_DOF = ("revolute", "continuous", "prismatic")


@dataclass(frozen=True)
class UrdfJointLimit:
    """One 1-DOF joint's type and limits as the URDF gives them (SI; ``inf``: unbounded)."""

    type: str
    lower: float
    upper: float
    velocity: float
    effort: float


@dataclass(frozen=True)
class UrdfDocument:
    """A checked URDF.

    Attributes:
        path: the file.
        xml: the XML text to give Pinocchio (continuous joints turned revolute).
        root_link: name of the root link.
        root_inertia: the root link's inertia about its frame origin (zero if massless).
        continuous_joints: names of the joints that were continuous.
        joint_limits: ``{joint name: UrdfJointLimit}`` of every 1-DOF joint.
        children: ``{joint name: child link name}`` of every joint.
    """

    path: Path
    xml: str
    root_link: str
    root_inertia: pin.Inertia
    continuous_joints: tuple[str, ...]
    joint_limits: Mapping[str, UrdfJointLimit]
    children: Mapping[str, str]


def _screened_bytes(path: Path) -> bytes:
    if not path.is_file():
        raise RobotFileError(path, "no such file")
    try:
        size = path.stat().st_size
        if size > MAX_URDF_BYTES:
            raise RobotFileError(path, f"{size} bytes is larger than the {MAX_URDF_BYTES} accepted")
        raw = path.read_bytes()
    except OSError as exc:
        raise RobotFileError(path, str(exc)) from exc
    if _DTD.search(raw):
        raise RobotFileError(
            path,
            "DTD or entity declarations are not allowed in a URDF (they enable entity-expansion "
            "and external-entity attacks); remove the <!DOCTYPE>/<!ENTITY> lines",
        )
    return raw


def _parse(raw: bytes, path: Path) -> yourdfpy.URDF:
    """Screened bytes -> yourdfpy's URDF (strict parser; no scene graph, no mesh I/O)."""
    import yourdfpy
    from lxml import etree

    parser = etree.XMLParser(
        resolve_entities=False,
        load_dtd=False,
        no_network=True,
        huge_tree=False,
        remove_comments=True,  # yourdfpy reads <geometry>'s first child: no comments there
        remove_pis=True,
        recover=False,
    )
    try:
        root = etree.fromstring(raw, parser)
    except etree.XMLSyntaxError as exc:
        raise RobotFileError(path, f"malformed XML ({exc})") from exc
    if root.tag != "robot":
        raise RobotFileError(path, f"the root element is <{root.tag}>, not <robot>")
    try:
        robot = yourdfpy.URDF._parse_robot(xml_element=root)
    except (KeyError, AttributeError, IndexError, TypeError, ValueError) as exc:
        # a <link>/<joint> without a name, a joint without <parent>/<child>, an empty
        # <geometry>, a value that is not a number
        raise RobotFileError(path, f"not a valid URDF ({type(exc).__name__}: {exc})") from exc
    if not robot.links:
        raise RobotFileError(path, "the URDF has no <link>")
    return yourdfpy.URDF(
        robot=robot,
        build_scene_graph=False,
        load_meshes=False,
        filename_handler=yourdfpy.filename_handler_null,
    )


def _joint_limit(joint: yourdfpy.Joint, path: Path) -> UrdfJointLimit:
    """The checked limits of a 1-DOF joint (errors name the joint)."""
    where = f"joint {joint.name!r}"
    limit = joint.limit
    if limit is None and joint.type != "continuous":
        raise RobotFileError(path, f"{where} ({joint.type}) has no <limit>")
    if limit is not None:
        for attr in ("velocity", "effort"):
            if getattr(limit, attr) is None:  # urdfdom refuses a <limit> without them
                raise RobotFileError(path, f"{where}: <limit> has no {attr}")
    if joint.type == "continuous":
        lower, upper = -math.inf, math.inf
    elif limit.lower is None or limit.upper is None:  # urdfdom would take 0: refuse to guess
        raise RobotFileError(path, f"{where}: <limit> needs both lower and upper")
    else:
        lower, upper = float(limit.lower), float(limit.upper)
        if not (math.isfinite(lower) and math.isfinite(upper)):
            raise RobotFileError(path, f"{where}: position limits ({lower}, {upper}) are not finite numbers")
    velocity = math.inf if limit is None else unbounded_if_sentinel(float(limit.velocity))
    effort = math.inf if limit is None else unbounded_if_sentinel(float(limit.effort))
    try:
        check_joint_limit(where, lower, upper, velocity, effort)
    except InvalidArgumentError as exc:
        raise RobotFileError(path, str(exc)) from None
    return UrdfJointLimit(joint.type, lower, upper, velocity, effort)


def _link_inertia(link: yourdfpy.Link, path: Path) -> pin.Inertia:
    """The link's checked inertia about its frame origin; zero for a massless link (no
    ``<inertial>``, or mass 0 with inertia 0 or none)."""
    inertial = link.inertial
    if inertial is None:
        return pin.Inertia.Zero()
    where = f"link {link.name!r}"
    if inertial.mass is None:
        raise RobotFileError(path, f"{where}: <inertial> without <mass>")
    mass, tensor = float(inertial.mass), inertial.inertia
    if mass == 0.0 and (tensor is None or not np.any(tensor)):
        return pin.Inertia.Zero()
    if not math.isfinite(mass) or mass <= 0.0:
        raise InvalidMassError(f"{where} mass", mass)
    if tensor is None:
        raise RobotFileError(path, f"{where}: <inertial> without <inertia>")
    matrix = check_inertia(f"{where} inertia", tensor)
    origin = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin, float)
    if not np.all(np.isfinite(origin)):
        raise RobotFileError(path, f"{where}: the inertial <origin> is not finite")
    rot = origin[:3, :3]
    return pin.Inertia(mass, origin[:3, 3].copy(), rot @ matrix @ rot.T)


def _pinocchio_xml(urdf: yourdfpy.URDF, raw: bytes) -> str:
    """Text for Pinocchio: the file itself, or (with continuous joints) a copy of the object
    model with them as revolute +-UNBOUNDED_RAD, written by yourdfpy."""
    import yourdfpy
    from lxml import etree

    if not any(j.type == "continuous" for j in urdf.robot.joints):
        return raw.decode("utf-8")
    robot = copy.deepcopy(urdf.robot)
    for joint in robot.joints:
        if joint.type == "continuous":
            old = joint.limit or yourdfpy.Limit(effort=0.0, velocity=0.0)
            joint.type = "revolute"
            joint.limit = yourdfpy.Limit(
                effort=old.effort, velocity=old.velocity, lower=-UNBOUNDED_RAD, upper=UNBOUNDED_RAD
            )
    copy_urdf = yourdfpy.URDF(
        robot=robot,
        build_scene_graph=False,
        load_meshes=False,
        filename_handler=yourdfpy.filename_handler_null,
    )
    return etree.tostring(copy_urdf.write_xml(), encoding="unicode")


def _as_entry(doc: UrdfDocument) -> dict:
    """``doc``'s checked data, JSON-ready, for :mod:`fsjf.robot.urdf_cache` (floats exact)."""
    inertia = doc.root_inertia
    return {
        "xml": doc.xml,
        "root_link": doc.root_link,
        "root_inertia": [float(inertia.mass), [float(x) for x in inertia.lever], inertia.inertia.tolist()],
        "continuous_joints": list(doc.continuous_joints),
        "joint_limits": {
            name: [lim.type, lim.lower, lim.upper, lim.velocity, lim.effort]
            for name, lim in doc.joint_limits.items()
        },
        "children": dict(doc.children),
    }


def _from_entry(entry: dict | None, path: Path) -> UrdfDocument | None:
    """The :class:`UrdfDocument` of a cache entry (:func:`_as_entry`) for the file ``path``, or
    ``None`` when there is none or it is not whole (the file is then read again)."""
    if entry is None:
        return None
    try:
        mass, lever, tensor = entry["root_inertia"]
        lever, tensor = np.array(lever, dtype=float), np.array(tensor, dtype=float)
        finite = math.isfinite(mass) and np.all(np.isfinite(lever)) and np.all(np.isfinite(tensor))
        if lever.shape != (3,) or tensor.shape != (3, 3) or not finite or mass < 0.0:
            return None
        limits = {
            str(name): UrdfJointLimit(str(kind), float(lo), float(hi), float(vel), float(eff))
            for name, (kind, lo, hi, vel, eff) in entry["joint_limits"].items()
        }
        return UrdfDocument(
            path=path,
            xml=str(entry["xml"]),
            root_link=str(entry["root_link"]),
            root_inertia=pin.Inertia(float(mass), lever, tensor),
            continuous_joints=tuple(str(j) for j in entry["continuous_joints"]),
            joint_limits=limits,
            children={str(j): str(c) for j, c in entry["children"].items()},
        )
    except (KeyError, TypeError, ValueError, AttributeError):
        return None


def read_urdf(path: str | Path) -> UrdfDocument:
    """Read and check a URDF (see the module docstring).

    Raises:
        RobotFileError: missing, unreadable, too large, DTD/entities, malformed XML, not a
            URDF, no single root link, a joint's limits missing or non-physical (named).
        InvalidMassError, InvalidInertiaError: a link with a non-physical inertial.
    """
    path = Path(path)
    raw = _screened_bytes(path)
    key = urdf_cache.cache_key(raw)
    known = _from_entry(urdf_cache.load(key), path)
    if known is not None:
        return known
    urdf = _parse(raw, path)
    robot = urdf.robot
    limits = {j.name: _joint_limit(j, path) for j in robot.joints if j.type in ONE_DOF}
    if not urdf.validate():  # yourdfpy's own checks: names, joint types, parent and child
        raise RobotFileError(path, "not a valid URDF: " + "; ".join(str(e) for e in urdf.errors))
    child_type = {j.child: j.type for j in robot.joints}
    inertias = {link.name: _link_inertia(link, path) for link in robot.links}
    roots = [link.name for link in robot.links if link.name not in child_type]
    if len(roots) != 1:
        raise RobotFileError(path, f"expected one root link, found {roots}")
    continuous = tuple(j.name for j in robot.joints if j.type == "continuous")
    children = {j.name: j.child for j in robot.joints}
    doc = UrdfDocument(
        path, _pinocchio_xml(urdf, raw), roots[0], inertias[roots[0]], continuous, limits, children
    )
    urdf_cache.store(key, _as_entry(doc))
    return doc


__all__ = ["MAX_URDF_BYTES", "UNBOUNDED_RAD", "UrdfDocument", "UrdfJointLimit", "read_urdf"]
