"""Reading URDF files safely, before Pinocchio sees them.

- **Hostile XML:** a URDF never needs a DTD.  Any ``<!DOCTYPE`` or ``<!ENTITY``
  declaration is refused before parsing, so entity expansion ("billion laughs") cannot
  hang the parser and external entities cannot read local files.
- **Physics:** every ``<inertial>`` must have a finite mass > 0 and a symmetric positive
  definite inertia.  Massless frames are fine: links without ``<inertial>``, and links
  welded by a fixed joint whose inertial is exactly zero (mass 0, inertia 0).
- **Continuous joints** become revolute joints without limits, so every arm joint has one
  angle coordinate (Pinocchio would otherwise use (cos, sin), nq = 2).

:func:`read_urdf` returns the checked XML text for ``pin.buildModelFromXML`` and the
root link's inertia (for the base override).
"""

from __future__ import annotations

import math
import re
import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pinocchio as pin

from fsjf.errors import InvalidInertiaError, InvalidMassError, RobotFileError
from fsjf.validation import check_inertia

_DTD = re.compile(rb"<!\s*(DOCTYPE|ENTITY)", re.IGNORECASE)
#: Largest URDF accepted [bytes]: real ones are well below 1 MB.
MAX_URDF_BYTES = 20_000_000
#: Limits written for continuous joints turned revolute [rad] (dynamics ignore limits).
UNBOUNDED_RAD = 1e6


@dataclass(frozen=True)
class UrdfDocument:
    """A checked URDF.

    Attributes:
        path: the file.
        xml: the XML text to give Pinocchio (continuous joints turned revolute).
        root_link: name of the root link.
        root_inertia: the root link's inertia about its frame origin (zero if massless).
        continuous_joints: names of the joints that were continuous.
    """

    path: Path
    xml: str
    root_link: str
    root_inertia: pin.Inertia
    continuous_joints: tuple[str, ...]


def _floats(text: str | None, count: int, default: float, where: str, path: Path) -> np.ndarray:
    if text is None:
        return np.full(count, default)
    try:
        values = np.array([float(x) for x in text.split()])
    except ValueError as exc:
        raise RobotFileError(path, f"{where}: {text!r} is not {count} numbers") from exc
    if values.shape != (count,) or not np.all(np.isfinite(values)):
        raise RobotFileError(path, f"{where}: {text!r} is not {count} finite numbers")
    return values


def _link_inertia(link: ET.Element, path: Path, welded: bool) -> pin.Inertia:
    """The link's inertia about its frame origin.  ``welded``: attached by a fixed joint
    (or the root), where an explicit zero mass with zero inertia marks a massless frame."""
    name = link.get("name")
    inertial = link.find("inertial")
    if inertial is None:
        return pin.Inertia.Zero()
    mass_el = inertial.find("mass")
    if mass_el is None:
        raise RobotFileError(path, f"link {name!r}: <inertial> without <mass>")
    try:
        mass = float(mass_el.get("value"))
    except (TypeError, ValueError):
        raise InvalidMassError(f"link {name!r} mass", mass_el.get("value")) from None
    tensor = inertial.find("inertia")
    if mass == 0.0 and welded and _all_zero(tensor):
        return pin.Inertia.Zero()
    if not math.isfinite(mass) or mass <= 0.0:
        raise InvalidMassError(f"link {name!r} mass", mass)
    if tensor is None:
        raise RobotFileError(path, f"link {name!r}: <inertial> without <inertia>")
    try:
        i = {k: float(tensor.get(k, "0")) for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz")}
    except ValueError as exc:
        raise RobotFileError(path, f"link {name!r}: inertia values are not numbers") from exc
    matrix = np.array(
        [[i["ixx"], i["ixy"], i["ixz"]], [i["ixy"], i["iyy"], i["iyz"]], [i["ixz"], i["iyz"], i["izz"]]]
    )
    try:
        check_inertia(f"link {name!r} inertia", matrix, triangle=False)
    except InvalidInertiaError:
        raise
    origin = inertial.find("origin")
    xyz = _floats(None if origin is None else origin.get("xyz"), 3, 0.0, f"link {name!r} inertial xyz", path)
    rpy = _floats(None if origin is None else origin.get("rpy"), 3, 0.0, f"link {name!r} inertial rpy", path)
    rot = pin.rpy.rpyToMatrix(rpy)
    return pin.Inertia(mass, xyz, rot @ matrix @ rot.T)


def _all_zero(tensor: ET.Element | None) -> bool:
    if tensor is None:
        return True
    try:
        return all(float(tensor.get(k, "0")) == 0.0 for k in ("ixx", "ixy", "ixz", "iyy", "iyz", "izz"))
    except ValueError:
        return False


def read_urdf(path: str | Path) -> UrdfDocument:
    """Read and check a URDF (see the module docstring).

    Raises:
        RobotFileError: missing, unreadable, too large, DTD/entities, malformed XML, no
            single root link.
        InvalidMassError, InvalidInertiaError: a link with a non-physical inertial.
    """
    path = Path(path)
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
    try:
        root = ET.fromstring(raw)
    except ET.ParseError as exc:
        raise RobotFileError(path, f"malformed XML ({exc})") from exc
    if root.tag != "robot":
        raise RobotFileError(path, f"the root element is <{root.tag}>, not <robot>")
    links = {link.get("name"): link for link in root.findall("link")}
    if not links:
        raise RobotFileError(path, "the URDF has no <link>")
    children: dict[str, str] = {}
    continuous = []
    for joint in root.findall("joint"):
        child = joint.find("child")
        if child is not None:
            children[child.get("link")] = joint.get("type", "")
        if joint.get("type") == "continuous":
            joint.set("type", "revolute")
            limit = joint.find("limit")
            if limit is None:
                limit = ET.SubElement(joint, "limit", {"effort": "0", "velocity": "0"})
            limit.set("lower", repr(-UNBOUNDED_RAD))
            limit.set("upper", repr(UNBOUNDED_RAD))
            continuous.append(joint.get("name"))
    inertias = {
        name: _link_inertia(link, path, welded=children.get(name, "fixed") == "fixed")
        for name, link in links.items()
    }
    roots = [name for name in links if name not in children]
    if len(roots) != 1:
        raise RobotFileError(path, f"expected one root link, found {roots}")
    xml = ET.tostring(root, encoding="unicode") if continuous else raw.decode("utf-8")
    return UrdfDocument(path, xml, roots[0], inertias[roots[0]], tuple(continuous))
