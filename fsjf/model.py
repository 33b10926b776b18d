"""URDF -> Pinocchio model on a free-flyer root: the one place that builds models.

Conventions (DESIGN.md):

- the root joint is a ``JointModelFreeFlyer``: ``q = [r_0 (3), quaternion x y z w (4),
  q_1..q_n]``, ``v = [v_0, omega_0 (both in the LOCAL base frame), qdot_1..qdot_n]``;
- gravity is zero (space);
- the arm's joints are numbered 1..n along the chain from the base to the end-effector
  frame, as in the paper; :attr:`Robot.joint_numbers` lists those still in the model.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pinocchio as pin

from fsjf.dh import DHRobot, load_dh_table
from fsjf.errors import FrameNotFoundError, JointNumberError, RobotFileError
from fsjf.validation import as_finite_array, check_inertia, check_mass

ROOT_JOINT_NAME = "root_joint"


@dataclass(frozen=True, eq=False)
class Robot:
    """A free-floating arm ready for Pinocchio.

    Attributes:
        model: Pinocchio model, free-flyer root, gravity zero.  With locked joints it is
            the reduced model.
        data: a ``pin.Data`` workspace for ``model`` (not thread-safe; one per worker).
        ee_frame: name of the end-effector frame.
        ee_frame_id: its id in ``model.frames``.
        joint_names: URDF names of all arm joints; ``joint_names[k - 1]`` is joint k.
        joint_numbers: numbers (1-based) of the arm joints still in ``model``, in v order.
        locked: ``{joint number: angle [rad]}`` of the joints locked out of the model.
        base_mass_kg: m_0 [kg] in use (URDF value or override).
        base_inertia_kg_m2: (3, 3) I_0 about the base centroid, base axes [kg m^2].
        source: where the description came from (path or name).
        dh: the DH table when the robot was built from one (else ``None``).
    """

    model: pin.Model
    data: pin.Data
    ee_frame: str
    ee_frame_id: int
    joint_names: tuple[str, ...]
    joint_numbers: tuple[int, ...]
    locked: Mapping[int, float]
    base_mass_kg: float
    base_inertia_kg_m2: np.ndarray
    source: str
    dh: DHRobot | None = None
    notes: tuple[str, ...] = field(default=())

    @property
    def n_joints(self) -> int:
        """Number of arm joints before locking (the paper's n)."""
        return len(self.joint_names)

    @property
    def nq(self) -> int:
        return self.model.nq

    @property
    def nv(self) -> int:
        return self.model.nv

    def v_index(self, joint_number: int) -> int:
        """Index into ``v`` (and rows/columns of M) of arm joint ``joint_number``."""
        return 6 + self._position(joint_number)

    def q_index(self, joint_number: int) -> int:
        """Index into ``q`` of arm joint ``joint_number``."""
        return 7 + self._position(joint_number)

    def _position(self, joint_number: int) -> int:
        if joint_number not in self.joint_numbers:
            if joint_number in self.locked:
                raise JointNumberError(f"joint {joint_number} (locked)", joint_number, self.n_joints)
            raise JointNumberError("joint", joint_number, self.n_joints)
        return self.joint_numbers.index(joint_number)

    def total_mass_kg(self) -> float:
        """Total system mass M [kg]."""
        return float(pin.computeTotalMass(self.model))


def _root_link_inertia(urdf_path: Path) -> tuple[str, pin.Inertia]:
    """Name and inertia (about the root link frame origin) of the URDF's root link."""
    import yourdfpy

    try:
        urdf = yourdfpy.URDF.load(
            str(urdf_path), build_scene_graph=False, load_meshes=False, load_collision_meshes=False
        )
    except Exception as exc:  # yourdfpy raises many kinds
        raise RobotFileError(urdf_path, f"not a readable URDF ({exc})") from exc
    children = {j.child for j in urdf.robot.joints}
    roots = [link.name for link in urdf.robot.links if link.name not in children]
    if len(roots) != 1:
        raise RobotFileError(urdf_path, f"expected one root link, found {roots}")
    inertial = urdf.link_map[roots[0]].inertial
    if inertial is None:
        return roots[0], pin.Inertia.Zero()
    origin = np.eye(4) if inertial.origin is None else np.asarray(inertial.origin)
    rot = origin[:3, :3]
    inertia = pin.Inertia(float(inertial.mass), origin[:3, 3], rot @ np.asarray(inertial.inertia) @ rot.T)
    return roots[0], inertia


def _arm_chain(model: pin.Model, ee_frame_id: int) -> list[int]:
    """Joint ids from the root's first child to the joint carrying the ee frame."""
    chain = []
    jid = model.frames[ee_frame_id].parentJoint
    while jid > 1:  # 1 is the free-flyer
        chain.append(jid)
        jid = model.parents[jid]
    return chain[::-1]


def default_urdf_path() -> Path:
    """The shipped SSRMS URDF."""
    from fsjf.robots import ssrms_urdf_path

    return ssrms_urdf_path()


def load_robot(
    urdf: str | Path | None = None,
    *,
    base_mass_kg: float | None = None,
    base_inertia_kg_m2: Any = None,
    locked: Mapping[int, float] | None = None,
    ee_frame: str = "ee",
) -> Robot:
    """Load an arm on a free-flyer root.

    Args:
        urdf: URDF path; default the shipped SSRMS URDF (``robots/ssrms.urdf``).
        base_mass_kg: override of the base mass m_0 [kg] (> 0).
        base_inertia_kg_m2: override of I_0 [kg m^2] about the base centroid, base axes:
            a 3-vector (diagonal) or a 3x3 SPD matrix.  Given alone, the URDF mass is kept.
        locked: ``{joint number (1-based): angle [rad]}``; those joints are removed with
            ``pin.buildReducedModel`` at the given angles.
        ee_frame: name of the end-effector frame (DH frame 7 for SSRMS).

    The base override replaces the root link's URDF inertial by (m_0, I_0) placed at the
    root link's URDF centroid (for SSRMS: C_0, the base frame origin); links welded to the
    root keep theirs.  The URDF file is not touched.

    Raises:
        RobotFileError: the URDF is missing or unreadable.
        InvalidMassError, InvalidInertiaError: a bad override.
        JointNumberError: a locked joint number out of range.
        FrameNotFoundError: ``ee_frame`` is not in the model.
    """
    path = Path(urdf) if urdf is not None else default_urdf_path()
    if not path.is_file():
        raise RobotFileError(path, "no such file")
    try:
        xml = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise RobotFileError(path, str(exc)) from exc
    try:
        model = pin.buildModelFromXML(xml, pin.JointModelFreeFlyer(), ROOT_JOINT_NAME)
    except Exception as exc:  # Pinocchio raises ValueError/RuntimeError on bad XML
        raise RobotFileError(path, f"not a valid URDF ({exc})") from exc

    if not model.existFrame(ee_frame):
        raise FrameNotFoundError(ee_frame, [f.name for f in model.frames])
    ee_id = model.getFrameId(ee_frame)
    chain = _arm_chain(model, ee_id)
    for jid in chain:
        if model.joints[jid].nq != 1 or model.joints[jid].nv != 1:
            raise RobotFileError(
                path,
                f"joint {model.names[jid]!r} has nq={model.joints[jid].nq}; only 1-DOF joints "
                "(revolute or prismatic) are supported on the arm chain",
            )
    joint_names = tuple(model.names[j] for j in chain)

    _, root_inertia = _root_link_inertia(path)
    mass = root_inertia.mass if base_mass_kg is None else check_mass("base_mass_kg", base_mass_kg)
    if base_inertia_kg_m2 is None:
        inertia = root_inertia.inertia
    else:
        inertia = check_inertia("base_inertia_kg_m2", base_inertia_kg_m2)
    if base_mass_kg is not None or base_inertia_kg_m2 is not None:
        new_base = pin.Inertia(mass, root_inertia.lever.copy(), np.asarray(inertia, float))
        params = (
            model.inertias[1].toDynamicParameters()
            - root_inertia.toDynamicParameters()
            + new_base.toDynamicParameters()
        )
        model.inertias[1] = pin.Inertia.FromDynamicParameters(params)

    locked = dict(locked or {})
    n = len(chain)
    for number, angle in locked.items():
        if not isinstance(number, (int, np.integer)) or not 1 <= number <= n:
            raise JointNumberError("locked joint", number, n)
        as_finite_array(f"locked angle of joint {number}", angle, ())
    model.gravity.setZero()
    if locked:
        q_ref = pin.neutral(model)
        for number, angle in locked.items():
            q_ref[model.joints[chain[number - 1]].idx_q] = float(angle)
        model = pin.buildReducedModel(model, [chain[k - 1] for k in sorted(locked)], q_ref)
        model.gravity.setZero()
        ee_id = model.getFrameId(ee_frame)

    numbers = tuple(k for k in range(1, n + 1) if k not in locked)
    return Robot(
        model=model,
        data=model.createData(),
        ee_frame=ee_frame,
        ee_frame_id=ee_id,
        joint_names=joint_names,
        joint_numbers=numbers,
        locked={k: float(locked[k]) for k in sorted(locked)},
        base_mass_kg=float(mass),
        base_inertia_kg_m2=np.asarray(inertia, float),
        source=str(path),
        dh=_default_dh_table() if urdf is None else None,
    )


def _default_dh_table() -> DHRobot:
    from fsjf.robots import ssrms_table_path

    return load_dh_table(ssrms_table_path())
