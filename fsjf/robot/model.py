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

from fsjf.errors import FrameNotFoundError, InvalidArgumentError, JointNumberError, RobotFileError
from fsjf.robot.base import resolve_base
from fsjf.robot.dh import DHRobot, load_dh_table
from fsjf.robot.limits import JointLimits
from fsjf.validation import UNSET, as_finite_array, renamed_keyword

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
        joint_types: their URDF types (``revolute``, ``continuous`` or ``prismatic``), locked
            joints included; :func:`fsjf.robot.joint_units.joint_units` gives each one's units.
        joint_numbers: numbers (1-based) of the arm joints still in ``model``, in v order.
        locked: ``{joint number: angle [rad]}`` of the joints locked out of the model.
        base_mass_kg: m_0 [kg] in use (URDF value or override).
        base_inertia_kg_m2: (3, 3) I_0 about the base centroid, base axes [kg m^2].
        source: where the description came from (path or name).
        limits: position [rad], velocity [rad/s] and effort [N m] limits of the joints in
            ``joint_numbers`` (locked joints are rigid and have none), from the URDF.
        dh: the DH table when the robot was built from one (else ``None``).
        notes: what loading changed (joints locked off the chain, continuous joints).
        name: the robot's name (``ssrms``, ``ur5``, ... or the URDF file stem).
        package_dirs: where ``package://`` mesh URIs resolve (for visualisation).
        recipe: the :func:`load_robot` arguments it was built from (``robot``,
            ``base_mass_kg``, ``base_inertia_kg_m2`` (3, 3) or ``None``, ``locked``,
            ``ee_frame``), so that it can be rebuilt elsewhere (worker processes).

    ``repr(robot)`` is a one-line summary (name, nq, nv, base, ee frame).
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
    limits: JointLimits
    dh: DHRobot | None = None
    notes: tuple[str, ...] = field(default=())
    name: str = ""
    package_dirs: tuple[str, ...] = field(default=())
    joint_types: tuple[str, ...] = field(default=())
    recipe: Mapping[str, Any] = field(default_factory=dict, repr=False)

    def __repr__(self) -> str:
        inertia = np.asarray(self.base_inertia_kg_m2, float)
        diagonal = np.allclose(
            inertia, np.diag(np.diag(inertia)), rtol=0.0, atol=1e-12 * np.abs(inertia).max()
        )
        shown = (
            f"diag({', '.join(f'{x:g}' for x in np.diag(inertia))})" if diagonal else str(inertia.tolist())
        )
        locked = f", locked={sorted(self.locked)}" if self.locked else ""
        return (
            f"Robot({self.name or Path(self.source).stem!r}, nq={self.nq}, nv={self.nv}, "
            f"base_mass_kg={self.base_mass_kg:g}, base_inertia_kg_m2={shown}, "
            f"ee_frame={self.ee_frame!r}{locked})"
        )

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


def _arm_chain(model: pin.Model, ee_frame_id: int) -> list[int]:
    """Joint ids from the root's first child to the joint carrying the ee frame."""
    chain = []
    jid = model.frames[ee_frame_id].parentJoint
    while jid > 1:  # 1 is the free-flyer
        chain.append(jid)
        jid = model.parents[jid]
    return chain[::-1]


def _check_moving_inertia(model: pin.Model, doc) -> None:
    """Refuse a joint of ``model`` (free-flyer root excluded) that moves no inertia.

    ``M[i, i]`` (CRBA at the neutral configuration) is the composite inertia of everything
    outboard of joint i about its axis, parallel-axis terms included (revolute) [kg m^2],
    or the outboard mass (prismatic) [kg].  It is zero exactly when all those bodies are
    massless (a body of mass > 0 has a positive definite inertia, checked by the reader),
    at every configuration; then M is singular.  A link without ``<inertial>`` and one of
    mass 0 are treated alike; massless frames on fixed joints (tool frames) are fine.

    Raises:
        RobotFileError: naming the joint and its child link.
    """
    diagonal = np.diag(pin.crba(model, model.createData(), pin.neutral(model)))
    child = doc.children
    for jid in range(2, model.njoints):
        if not diagonal[model.joints[jid].idx_v] > 0.0:
            name = model.names[jid]
            kind = doc.joint_limits[name].type
            what = "mass" if kind == "prismatic" else "inertia about its axis"
            raise RobotFileError(
                doc.path,
                f"joint {name!r} ({kind}) moves no {what}: link {child[name]!r} and every link "
                "outboard of it are massless (no <inertial>, or mass 0), so the mass matrix is "
                "singular; give one of them a mass and inertia, or make the joint fixed",
            )


def default_urdf_path() -> Path:
    """The shipped SSRMS URDF."""
    from fsjf.robots import ssrms_urdf_path

    return ssrms_urdf_path()


def _frame_id(model: pin.Model, name: str) -> int:
    """Id of frame ``name``; a BODY frame wins when a joint frame has the same name."""
    matches = [k for k, f in enumerate(model.frames) if f.name == name]
    bodies = [k for k in matches if model.frames[k].type == pin.FrameType.BODY]
    return (bodies or matches)[-1]


def _pick_ee_frame(model: pin.Model, requested: str | None, default: str | None, path) -> int:
    """Id of the end-effector frame: the requested one, the source's default, ``ee``, or the
    unique leaf of the kinematic tree.  A requested or default frame that does not exist is
    an error (never a silent fallback to the leaf)."""
    for name in (requested, default, None if requested else "ee"):
        if name is None:
            continue
        if model.existFrame(name):
            return _frame_id(model, name)
        if name in (requested, default):
            raise FrameNotFoundError(name, [f.name for f in model.frames if f.type == pin.FrameType.BODY])
    parents = set(model.parents[2:])
    leaves = [j for j in range(2, model.njoints) if j not in parents]
    if len(leaves) != 1:
        names = [model.names[j] for j in leaves]
        raise RobotFileError(
            path,
            f"no single chain to an end-effector: the tree ends in joints {names}; "
            "name the end-effector frame (ee_frame / --ee-frame)",
        )
    body = [
        k for k, f in enumerate(model.frames) if f.parentJoint == leaves[0] and f.type == pin.FrameType.BODY
    ]
    return body[-1]


def load_robot(
    robot: str | Path | None = None,
    *,
    base: str | Mapping[str, Any] | None = None,
    base_mass_kg: float | None = None,
    base_inertia_kg_m2: Any = None,
    locked: Mapping[int, float] | None = None,
    ee_frame: str | None = None,
    urdf: Any = UNSET,
) -> Robot:
    """Load an arm on a free-flyer root (gravity zero), optionally with another base.

    Args:
        robot: a robot name (``ssrms``, the default, or an example-robot-data arm: ``ur5``,
            ``panda``, ``kinova``, ``z1``; see :func:`fsjf.robot.catalog.known_robots`) or a
            URDF path.  (``urdf=`` is its deprecated old name.)
        base: a named base (``"paper-light"``: the paper's 100 kg, diag(100) kg m^2;
            ``"paper-heavy"``: Table 2's 1e6 kg, diag(1e6); :data:`fsjf.robot.base.BASE_PRESETS`)
            or a mapping ``{"base_mass_kg": ..., "base_inertia_kg_m2": ...}``.
        base_mass_kg: override of the base mass m_0 [kg] (> 0); only together with
            ``base_inertia_kg_m2`` (one half alone is an error: the URDF's other half would
            describe another body).
        base_inertia_kg_m2: override of I_0 [kg m^2] about the base centroid, base axes:
            a 3-vector (diagonal) or a 3x3 SPD matrix.
        locked: ``{joint number (1-based): angle [rad]}``; those joints are removed with
            ``pin.buildReducedModel`` at the given angles.
        ee_frame: name of the end-effector frame (default: the robot's; ``ee`` = DH frame 7
            for SSRMS; else the unique leaf of the tree).

    The arm's joints are those on the chain from the base to ``ee_frame``, numbered 1..n
    along it.  Joints off that chain (grippers, fingers) are locked at zero and listed in
    :attr:`Robot.notes`.  The base override replaces the root link's URDF inertial by
    (m_0, I_0) placed at the root link's URDF centroid (for SSRMS: C_0, the base frame
    origin); links welded to the root keep theirs.  The URDF file is not touched.

    Returns:
        A :class:`Robot`.

    Raises:
        RobotFileError: the URDF is missing, unreadable, hostile or has no single chain.
        InvalidMassError, InvalidInertiaError: a bad override or a non-physical link.
        IncompleteBaseError: ``base_mass_kg`` without ``base_inertia_kg_m2`` or the reverse.
        InvalidArgumentError: an unknown ``base`` preset or key.
        JointNumberError: a locked joint number out of range.
        FrameNotFoundError: ``ee_frame`` is not in the model.

    Example::

        robot = load_robot("ssrms", base="paper-light", locked={7: 0.0})
    """
    from fsjf.robot.catalog import resolve_robot
    from fsjf.robot.urdf_reader import read_urdf

    robot = renamed_keyword("load_robot", "urdf", urdf, "robot", robot)
    base_mass_kg, base_inertia_kg_m2 = resolve_base(base, base_mass_kg, base_inertia_kg_m2)
    if locked is not None and not isinstance(locked, Mapping):
        raise InvalidArgumentError("locked", locked, "a mapping {joint number (1-based): angle [rad]}")
    source = resolve_robot(robot)
    doc = read_urdf(source.urdf)
    path = doc.path
    try:
        model = pin.buildModelFromXML(doc.xml, pin.JointModelFreeFlyer(), ROOT_JOINT_NAME)
    except Exception as exc:  # Pinocchio raises ValueError/RuntimeError on bad URDFs
        raise RobotFileError(path, f"not a valid URDF ({exc})") from exc

    ee_id = _pick_ee_frame(model, ee_frame, source.ee_frame, path)
    ee_name = model.frames[ee_id].name
    chain = _arm_chain(model, ee_id)
    if not chain:
        raise RobotFileError(path, f"frame {ee_name!r} is on the base: the arm has no joint")
    for jid in chain:
        if model.joints[jid].nq != 1 or model.joints[jid].nv != 1:
            raise RobotFileError(
                path,
                f"joint {model.names[jid]!r} has nq={model.joints[jid].nq}; only 1-DOF joints "
                "(revolute, continuous or prismatic) are supported on the arm chain",
            )
    joint_names = tuple(model.names[j] for j in chain)
    off_chain = [j for j in range(2, model.njoints) if j not in chain]
    notes = []
    if doc.continuous_joints:
        notes.append(f"continuous joints modelled as unbounded revolute: {', '.join(doc.continuous_joints)}")
    if off_chain:
        notes.append(
            "joints off the chain to the end-effector, locked at zero: "
            + ", ".join(model.names[j] for j in off_chain)
        )

    root_inertia = doc.root_inertia
    mass = root_inertia.mass if base_mass_kg is None else base_mass_kg
    inertia = root_inertia.inertia if base_inertia_kg_m2 is None else base_inertia_kg_m2
    if base_mass_kg is not None:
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
    if locked or off_chain:
        q_ref = pin.neutral(model)
        for number, angle in locked.items():
            q_ref[model.joints[chain[number - 1]].idx_q] = float(angle)
        to_lock = sorted([chain[k - 1] for k in locked] + off_chain)
        model = pin.buildReducedModel(model, to_lock, q_ref)
        model.gravity.setZero()
        ee_id = _frame_id(model, ee_name)

    _check_moving_inertia(model, doc)
    if base_mass_kg is None:  # report the whole base body
        mass, inertia = model.inertias[1].mass, model.inertias[1].inertia.copy()
    numbers = tuple(k for k in range(1, n + 1) if k not in locked)
    chain_limits = [doc.joint_limits[joint_names[k - 1]] for k in numbers]
    limits = JointLimits.create(
        numbers,
        [joint_names[k - 1] for k in numbers],
        [lim.type for lim in chain_limits],
        [lim.lower for lim in chain_limits],
        [lim.upper for lim in chain_limits],
        [lim.velocity for lim in chain_limits],
        [lim.effort for lim in chain_limits],
    )
    return Robot(
        model=model,
        data=model.createData(),
        ee_frame=ee_name,
        ee_frame_id=ee_id,
        joint_names=joint_names,
        joint_numbers=numbers,
        locked={k: float(locked[k]) for k in sorted(locked)},
        base_mass_kg=float(mass),
        base_inertia_kg_m2=np.asarray(inertia, float),
        source=str(path),
        limits=limits,
        dh=_default_dh_table() if source.name == "ssrms" else None,
        notes=tuple(notes),
        name=source.name,
        package_dirs=tuple(str(p) for p in source.package_dirs),
        joint_types=tuple(doc.joint_limits[name].type for name in joint_names),
        recipe={
            "robot": None if robot is None else str(robot),
            "base_mass_kg": base_mass_kg,
            "base_inertia_kg_m2": None if base_inertia_kg_m2 is None else np.array(base_inertia_kg_m2, float),
            "locked": {k: float(locked[k]) for k in sorted(locked)},
            "ee_frame": ee_frame,
        },
    )


def _default_dh_table() -> DHRobot:
    from fsjf.robots import ssrms_table_path

    return load_dh_table(ssrms_table_path())
