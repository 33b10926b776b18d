"""Base pose and twist: the paper's conventions <-> Pinocchio's (q, v).

Paper state (Section 2):
    r_0 (3) [m] base centroid position, inertial frame;
    attitude as roll-pitch-yaw (3) [rad], ``R_0 = Rz(yaw) Ry(pitch) Rx(roll)`` (``pin.rpy``);
    theta (n) [rad] joint angles;
    thetadot_b = [v_0; omega_0] (6) [m/s, rad/s], both in the INERTIAL frame;
    thetadot (n) [rad/s] joint rates.

Pinocchio state (free flyer):
    q = [r_0 (3), quaternion x y z w (4), theta (n)];
    v = [v_0, omega_0 in the LOCAL base frame (6), thetadot (n)].

So ``thetadot_b = blockdiag(R_0, R_0) @ v[:6]``: see :func:`base_twist_world_from_local`.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import pinocchio as pin

from fsjf.errors import InvalidArgumentError, ShapeError
from fsjf.robot.model import Robot
from fsjf.validation import as_finite_array, per_joint_values


@dataclass(frozen=True)
class PaperState:
    """A state in the paper's convention (see the module docstring).

    Attributes:
        base_position_m: (3,) r_0, inertial frame [m].
        base_rpy_rad: (3,) roll, pitch, yaw of the base [rad].
        joint_angles_rad: (n,) theta, for the joints in the model, in v order [rad].
        base_twist_world: (6,) [v_0; omega_0] in the inertial frame [m/s, rad/s].
        joint_rates_rad_s: (n,) thetadot [rad/s].
    """

    base_position_m: np.ndarray
    base_rpy_rad: np.ndarray
    joint_angles_rad: np.ndarray
    base_twist_world: np.ndarray
    joint_rates_rad_s: np.ndarray


def _n_arm(robot: Robot) -> int:
    return robot.nv - 6


def base_rotation(q: np.ndarray) -> np.ndarray:
    """(3, 3) R_0: base axes -> inertial axes, from the quaternion in ``q[3:7]`` (x y z w)."""
    quat = pin.Quaternion(np.array(q[3:7], dtype=float))  # Eigen coeffs order: x y z w
    quat.normalize()
    return quat.toRotationMatrix()


def rotation_angle_rad(r_a, r_b) -> float:
    """Angle [rad], in [0, pi], of the relative rotation ``r_a^T r_b`` of two (3, 3) rotation
    matrices given in one frame: ``|log3(r_a^T r_b)|``, how far ``r_b`` is turned from ``r_a``
    (symmetric in the two).  The one formula fsjf uses for every attitude and orientation error."""
    return float(np.linalg.norm(pin.log3(np.asarray(r_a, float).T @ np.asarray(r_b, float))))


def base_twist_world_from_local(q: np.ndarray) -> np.ndarray:
    """(6, 6) ``blockdiag(R_0, R_0)``: maps Pinocchio's local ``v[:6]`` to the paper's thetadot_b."""
    rot = base_rotation(q)
    out = np.zeros((6, 6))
    out[:3, :3] = rot
    out[3:, 3:] = rot
    return out


def make_configuration(
    robot: Robot,
    joint_angles_rad: Any = None,
    base_position_m: Any = (0.0, 0.0, 0.0),
    base_rpy_rad: Any = None,
    *,
    joint_angles_deg: Any = None,
    base_rpy_deg: Any = None,
) -> np.ndarray:
    """Pinocchio's configuration ``q`` (nq,) from joint angles and a base pose.

    Args:
        robot: a :class:`Robot`, a robot name or a URDF path (see :func:`fsjf.robot.resolve.as_robot`).
        joint_angles_rad: (n,) joint angles [rad] of the joints in the model, in joint-number
            order (``robot.joint_numbers``), or a ``{joint number: angle [rad]}`` mapping
            (joints left out are at 0).  Default all zero.
        base_position_m: (3,) r_0, inertial frame [m].
        base_rpy_rad: (3,) base roll, pitch, yaw [rad] (``pin.rpy``: R = Rz Ry Rx); default 0.
        joint_angles_deg: the joint angles in degrees instead (array or mapping) [deg].
        base_rpy_deg: the base attitude in degrees instead [deg].

    Returns:
        (nq,) ``q = [r_0 (3), quaternion x y z w (4), joint angles (n)]``.

    Raises:
        InvalidArgumentError: both the radian and the degree form of one input.
        ShapeError, NonFiniteError: a bad array; JointNumberError: a mapping key that is not a
        joint of the model.

    Example::

        q = make_configuration(robot, joint_angles_deg=[-50, -170, 150, -60, 130, 170, 0])
    """
    from fsjf.robot.resolve import as_robot

    robot = as_robot(robot)
    angles = _radians("joint_angles", joint_angles_rad, joint_angles_deg, robot, joint=True)
    rpy = _radians("base_rpy", base_rpy_rad, base_rpy_deg, robot, joint=False)
    state = PaperState(
        base_position_m=np.asarray(as_finite_array("base_position_m", base_position_m, (3,))),
        base_rpy_rad=rpy,
        joint_angles_rad=angles,
        base_twist_world=np.zeros(6),
        joint_rates_rad_s=np.zeros(_n_arm(robot)),
    )
    return pinocchio_from_paper(robot, state)[0]


def _radians(stem: str, rad: Any, deg: Any, robot: Robot, *, joint: bool) -> np.ndarray:
    """The ``<stem>_rad`` input, or ``<stem>_deg`` converted; zeros when neither is given."""
    if rad is not None and deg is not None:
        raise InvalidArgumentError(f"{stem}_deg", deg, f"{stem}_rad or {stem}_deg, not both")
    value, unit = (rad, "rad") if deg is None else (deg, "deg")
    name = f"{stem}_{unit}"
    if value is None:
        return np.zeros(_n_arm(robot) if joint else 3)
    if joint:
        out = per_joint_values(name, value, robot.joint_numbers, robot.n_joints, what="joint of the model")
    else:
        out = as_finite_array(name, value, (3,))
    return np.radians(out) if unit == "deg" else np.asarray(out, float)


def pinocchio_from_paper(robot: Robot, state: PaperState) -> tuple[np.ndarray, np.ndarray]:
    """Pinocchio's ``(q (nq,), v (nv,))`` from a state in the paper's convention.

    Args:
        robot: the robot (``nq``, ``nv``).
        state: a :class:`PaperState`: r_0 (3,) [m], RPY (3,) [rad], joint angles (n,) [rad],
            base twist (6,) in the INERTIAL frame [m/s, rad/s], joint rates (n,) [rad/s].

    Returns:
        ``(q, v)``: ``q = [r_0, quaternion x y z w, angles]``, ``v = [v_0, omega_0`` in the
        LOCAL base frame, ``rates]``.

    Raises:
        ShapeError, NonFiniteError: a field of the wrong shape or not finite.
    """
    n = _n_arm(robot)
    r0 = as_finite_array("base_position_m", state.base_position_m, (3,))
    rpy = as_finite_array("base_rpy_rad", state.base_rpy_rad, (3,))
    theta = as_finite_array("joint_angles_rad", state.joint_angles_rad)
    if theta.shape != (n,):
        raise ShapeError("joint_angles_rad", theta.shape, f"({n},), one angle per model joint")
    twist = as_finite_array("base_twist_world", state.base_twist_world, (6,))
    rates = as_finite_array("joint_rates_rad_s", state.joint_rates_rad_s)
    if rates.shape != (n,):
        raise ShapeError("joint_rates_rad_s", rates.shape, f"({n},), one rate per model joint")
    rot = pin.rpy.rpyToMatrix(rpy)
    quat = pin.Quaternion(rot)
    quat.normalize()
    q = np.concatenate([r0, quat.coeffs(), theta])
    v = np.concatenate([rot.T @ twist[:3], rot.T @ twist[3:], rates])
    return q, v


def paper_from_pinocchio(robot: Robot, q, v) -> PaperState:
    """The state in the paper's convention (inertial base twist, RPY) of Pinocchio's ``(q, v)``.

    Args:
        robot: the robot (``nq``, ``nv``).
        q: (nq,) configuration, Pinocchio's free-flyer layout.
        v: (nv,) velocity, base twist in the LOCAL base frame [m/s, rad/s].

    Returns:
        A :class:`PaperState` (base twist in the INERTIAL frame, RPY [rad]).

    Raises:
        ShapeError, NonFiniteError: ``q`` or ``v`` of the wrong shape or not finite.
    """
    q = as_finite_array("q", q, (robot.nq,))
    v = as_finite_array("v", v, (robot.nv,))
    rot = base_rotation(q)
    return PaperState(
        base_position_m=q[:3].copy(),
        base_rpy_rad=np.asarray(pin.rpy.matrixToRpy(rot)),
        joint_angles_rad=q[7:].copy(),
        base_twist_world=np.concatenate([rot @ v[:3], rot @ v[3:6]]),
        joint_rates_rad_s=v[6:].copy(),
    )


#: Largest accepted deviation of the base quaternion's norm from 1 (Pinocchio uses the
#: quaternion as given, so a non-unit one would silently scale rotations).
QUATERNION_NORM_TOL = 1e-6


def check_state(robot: Robot, q, v=None) -> tuple[np.ndarray, np.ndarray | None]:
    """Validated ``q`` (nq,) and ``v`` (nv,) for ``robot``: right shapes, finite, and a unit
    base quaternion ``q[3:7]`` (within :data:`QUATERNION_NORM_TOL`)."""
    q = as_finite_array("q", q, (robot.nq,))
    check_unit_quaternion("q", q[np.newaxis])
    if v is not None:
        v = as_finite_array("v", v, (robot.nv,))
    return q, v


def check_unit_quaternion(name: str, qs: np.ndarray) -> None:
    """Raise :class:`InvalidArgumentError` unless every row of ``qs`` (N, nq) has a unit
    base quaternion in columns 3:7 (x y z w)."""
    norms = np.linalg.norm(np.asarray(qs)[:, 3:7], axis=1)
    bad = np.flatnonzero(np.abs(norms - 1.0) > QUATERNION_NORM_TOL)
    if bad.size:
        raise InvalidArgumentError(
            f"{name}[3:7]" if len(norms) == 1 else f"{name}[{int(bad[0])}, 3:7]",
            f"<quaternion of norm {norms[bad[0]]:.9g}>",
            "a unit quaternion x y z w (normalize it, e.g. with pin.normalize)",
        )
