"""Write a URDF for any :class:`fsjf.robot.dh.DHRobot`: a yourdfpy object model, written by yourdfpy.

Layout of the generated model (:func:`dh_to_yourdfpy`):

- link ``base``: DH frame 0, with the base inertial (m_0, I_0 about C_0) and a box visual;
- for each joint i: a revolute joint ``joint{i}`` about z from ``link{i-1}`` (``base`` for
  i = 1) to ``link{i}``, whose origin is the constant part of the modified-DH transform
  (:func:`fsjf.robot.dh.dh_fixed_transform`), so link i's frame is DH frame i;
- its ``<limit>``: the table row's position range (default [-180, 180] deg, Section
  5.2.1) and its velocity and effort limits, :data:`~fsjf.robot.limits.UNBOUNDED_SENTINEL`
  where the table gives none (URDF has no "unbounded");
- link ``link{i}``: inertial at P_cii with the centroidal inertia in frame-i axes, and
  primitive visuals (cylinders along the DH lengths, a joint housing);
- a fixed joint ``{ee}_joint`` to a massless link named after the ``ee`` frame.

:func:`dh_to_urdf` serialises it (``URDF.write_xml`` builds the lxml tree, lxml prints it).
yourdfpy writes numbers with ``str()``, the shortest round-trip form of a float64, so no
precision is lost and the same table always gives byte-identical output.  Residues below
1e-14 (``cos(90 deg)``) are set to zero in the object model, so the file stays readable.
"""

from __future__ import annotations

import numpy as np
import yourdfpy
from lxml import etree

from fsjf.robot.dh import DHRobot, DHRow, dh_fixed_transform
from fsjf.robot.limits import sentinel_if_unbounded

#: RGBA of the primitive visuals.
COLOURS = {
    "fsjf_base": (0.85, 0.65, 0.13, 1.0),
    "fsjf_link": (0.55, 0.60, 0.70, 1.0),
    "fsjf_joint": (0.20, 0.35, 0.75, 1.0),
}
_TINY = 1e-14


def _clean(values) -> np.ndarray:
    """float64 copy with |x| < 1e-14 set to +0.0 (and -0.0 turned into +0.0)."""
    arr = np.array(values, dtype=np.float64)
    arr[np.abs(arr) < _TINY] = 0.0
    return arr + 0.0


def _pose(xyz=(0.0, 0.0, 0.0), rotation=None) -> np.ndarray:
    """(4, 4) homogeneous matrix: yourdfpy's form of an ``<origin>``."""
    t = np.eye(4)
    if rotation is not None:
        t[:3, :3] = rotation
    t[:3, 3] = xyz
    return _clean(t)


def _inertial(mass_kg: float, centroid_m, inertia_kg_m2) -> yourdfpy.Inertial:
    """Inertial at ``centroid_m`` (link-frame axes) with the centroidal inertia."""
    return yourdfpy.Inertial(origin=_pose(centroid_m), mass=float(mass_kg), inertia=_clean(inertia_kg_m2))


def _cylinder(pose: np.ndarray, radius_m: float, length_m: float, material: str) -> yourdfpy.Visual:
    geometry = yourdfpy.Geometry(cylinder=yourdfpy.Cylinder(radius=float(radius_m), length=float(length_m)))
    return yourdfpy.Visual(origin=pose, geometry=geometry, material=yourdfpy.Material(name=material))


def segment_rotation(direction) -> np.ndarray:
    """(3, 3) rotation taking z onto the unit vector ``direction`` (Rodrigues about z x d)."""
    z = np.asarray(direction, float)
    z0 = np.array([0.0, 0.0, 1.0])
    v = np.cross(z0, z)
    c = float(z0 @ z)
    if c < -1.0 + 1e-9:  # antiparallel: Rodrigues' formula divides by 1 + c = 0
        return np.diag([1.0, -1.0, -1.0])
    if np.linalg.norm(v) < 1e-12:  # parallel
        return np.eye(3)
    vx = np.array([[0, -v[2], v[1]], [v[2], 0, -v[0]], [-v[1], v[0], 0]])
    return np.eye(3) + vx + vx @ vx / (1.0 + c)


def _segment(start, end, radius_m: float) -> list[yourdfpy.Visual]:
    """A cylinder between two points of the link frame; none when they coincide."""
    start, end = np.asarray(start, float), np.asarray(end, float)
    length = float(np.linalg.norm(end - start))
    if length < 1e-9:
        return []
    rotation = segment_rotation((end - start) / length)
    return [_cylinder(_pose(0.5 * (start + end), rotation), radius_m, length, "fsjf_link")]


def _limit(row: DHRow) -> yourdfpy.Limit:
    lower, upper = row.position_limit_rad
    return yourdfpy.Limit(
        effort=sentinel_if_unbounded(row.effort_limit_Nm),
        velocity=sentinel_if_unbounded(row.velocity_limit_rad_s),
        lower=float(lower),
        upper=float(upper),
    )


def dh_to_yourdfpy(robot: DHRobot) -> yourdfpy.Robot:
    """The yourdfpy object model of ``robot`` (layout: see the module docstring)."""
    vis = robot.visual
    r_link = float(vis.get("link_radius_m", 0.1))
    r_joint = float(vis.get("joint_radius_m", 1.5 * r_link))
    l_joint = float(vis.get("joint_length_m", 3.0 * r_link))
    rows = robot.rows

    def to_next_joint(k: int) -> list[yourdfpy.Visual]:
        """Cylinders from frame k's origin to the corner (a along x) and on to frame k+1."""
        corner = np.array([rows[k].a_prev_m, 0.0, 0.0])
        origin = dh_fixed_transform(rows[k])[:3, 3]
        return _segment((0, 0, 0), corner, r_link) + _segment(corner, origin, r_link)

    box = yourdfpy.Geometry(box=yourdfpy.Box(size=_clean(vis.get("base_box_m", [1.0, 1.0, 1.0]))))
    base_visual = yourdfpy.Visual(
        origin=_pose(robot.base_centroid_m), geometry=box, material=yourdfpy.Material(name="fsjf_base")
    )
    links = [
        yourdfpy.Link(
            name="base",
            inertial=_inertial(robot.base_mass_kg, robot.base_centroid_m, robot.base_inertia_kg_m2),
            visuals=[base_visual, *to_next_joint(0)],
        )
    ]
    joints = []
    for k, row in enumerate(rows):
        child = f"link{row.number}"
        joints.append(
            yourdfpy.Joint(
                name=f"joint{row.number}",
                type="revolute",
                parent="base" if k == 0 else f"link{k}",
                child=child,
                origin=_clean(dh_fixed_transform(row)),
                axis=np.array([0.0, 0.0, 1.0]),
                limit=_limit(row),
            )
        )
        visuals = [_cylinder(_pose(), r_joint, l_joint, "fsjf_joint")]
        if k + 1 < len(rows):
            visuals += to_next_joint(k + 1)
        else:  # last link: a stub from the joint through the centroid
            visuals += _segment((0, 0, 0), 2.0 * row.centroid_m, r_link)
        links.append(
            yourdfpy.Link(
                name=child,
                inertial=_inertial(row.mass_kg, row.centroid_m, row.inertia_kg_m2),
                visuals=visuals,
            )
        )
    joints.append(
        yourdfpy.Joint(
            name=f"{robot.ee_frame}_joint",
            type="fixed",
            parent=f"link{rows[-1].number}",
            child=robot.ee_frame,
            origin=_pose(robot.ee_offset_m),
        )
    )
    links.append(yourdfpy.Link(name=robot.ee_frame))
    materials = [
        yourdfpy.Material(name=name, color=yourdfpy.Color(rgba=np.array(rgba)))
        for name, rgba in COLOURS.items()
    ]
    return yourdfpy.Robot(name=robot.name, links=links, joints=joints, materials=materials)


def yourdfpy_to_text(model: yourdfpy.Robot, comment: str | None = None) -> str:
    """URDF text of ``model``, written by yourdfpy, pretty-printed, with an optional header comment.

    ``URDF.write_xml_string`` is not used: yourdfpy 0.0.60 hands its keyword arguments on
    as positional ones, so it cannot pretty-print.  ``write_xml`` builds the lxml tree and
    lxml serialises it.

    Raises:
        ValueError: yourdfpy's own validation refuses the model.
    """
    urdf = yourdfpy.URDF(
        robot=model,
        build_scene_graph=False,
        load_meshes=False,
        filename_handler=yourdfpy.filename_handler_null,
    )
    if not urdf.validate():
        raise ValueError(f"yourdfpy refuses the URDF model {model.name!r}: {urdf.errors}")
    tree = urdf.write_xml()
    if comment is not None:
        tree.getroot().addprevious(etree.Comment(f" {comment} "))
    return etree.tostring(tree, pretty_print=True, xml_declaration=True, encoding="UTF-8").decode("utf-8")


def dh_to_urdf(robot: DHRobot) -> str:
    """The URDF text of ``robot`` (see the module docstring for the layout)."""
    comment = f"Generated by `fsjf urdf` from the {robot.name} DH table. Do not edit by hand."
    return yourdfpy_to_text(dh_to_yourdfpy(robot), comment)


__all__ = ["COLOURS", "dh_to_urdf", "dh_to_yourdfpy", "segment_rotation", "yourdfpy_to_text"]
