"""Terms of the equations of motion at one state, computed by Pinocchio once.

:class:`StateTerms` is the one place that computes them: ``M``, ``c``, the ``ee`` Jacobian
and its drift, and (when asked) ``dM/dq`` of chosen joints.  The coupling functions take it
(keyword ``terms=``) instead of each calling ``crba`` and validating the state again; the
single-quantity functions below (:func:`mass_matrix`, ...) remain for one-off use.

Frames: Pinocchio's coordinates, ``v = [v_0, omega_0 (LOCAL base frame), qdot]``; where a
function reports inertial quantities, its docstring says so.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from types import MappingProxyType

import numpy as np
import pinocchio as pin

from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import Robot
from fsjf.robot.state import base_rotation, check_state
from fsjf.validation import as_finite_array


@dataclass(frozen=True, eq=False)
class StateTerms:
    """The terms of the equations of motion ``M a + c = tau`` at one state (q, v).

    Built by :meth:`compute` (validates the state once, one ``crba``); read-only.

    Attributes:
        robot: the robot they belong to.
        q: (nq,) the validated configuration (free flyer: ``[r_0, quaternion xyzw, q_1..]``).
        v: (nv,) the validated velocity (base twist in the LOCAL base frame), or ``None``.
        M: (nv, nv) joint-space inertia [SI], symmetric, Pinocchio coordinates.
        J_ee: (6, nv) ``ee`` Jacobian, [linear velocity of its origin; angular velocity] in
            inertial axes (``LOCAL_WORLD_ALIGNED``), columns in Pinocchio's v.
        c: (nv,) Coriolis and centrifugal forces [N, N m] (gravity is zero), or ``None``
            without ``v``.
        ee_drift: (6,) classical ``ee`` acceleration at zero joint-space acceleration
            (``Jdot v``) [m/s^2, rad/s^2], inertial axes, or ``None`` without ``v``.
        dM_dq: ``{joint number: (nv, nv) dM/dq_joint}`` for the joints asked for
            (analytic, from Pinocchio's Coriolis matrix: ``dM/dq_k = C(q, e_k) + C(q, e_k)^T``).
    """

    robot: Robot
    q: np.ndarray
    v: np.ndarray | None
    M: np.ndarray
    J_ee: np.ndarray
    c: np.ndarray | None = None
    ee_drift: np.ndarray | None = None
    dM_dq: Mapping[int, np.ndarray] = field(default_factory=dict)

    @classmethod
    def compute(cls, robot: Robot, q, v=None, *, mass_derivative_joints: Iterable[int] = ()) -> StateTerms:
        """Validate (q (nq,), v (nv,) or ``None``) once and compute every term.

        ``mass_derivative_joints``: joint numbers (1..n) whose ``dM/dq`` to compute too
        (one Coriolis pass each).  Raises :class:`~fsjf.errors.ShapeError`,
        :class:`~fsjf.errors.NonFiniteError` or :class:`InvalidArgumentError` on a bad state,
        :class:`~fsjf.errors.JointNumberError` on a bad joint number.
        """
        q, v = check_state(robot, q, v)
        q, v = q.copy(), (None if v is None else v.copy())  # frozen below: never the caller's array
        v_indices = {int(j): robot.v_index(int(j)) for j in mass_derivative_joints}
        m = _mass_matrix(robot, q)
        jac = pin.computeFrameJacobian(
            robot.model, robot.data, q, robot.ee_frame_id, pin.LOCAL_WORLD_ALIGNED
        ).copy()
        c = drift = None
        if v is not None:
            c = _bias_forces(robot, q, v)
            drift = _ee_acceleration_drift(robot, q, v)
        dms = {j: mass_derivative(robot, q, k) for j, k in v_indices.items()}
        for array in (q, v, m, jac, c, drift, *dms.values()):
            if array is not None:
                array.setflags(write=False)
        return cls(robot, q, v, m, jac, c, drift, MappingProxyType(dms))

    @property
    def H(self) -> np.ndarray:
        """(6, nv) momentum matrix ``M[0:6, :]`` (LOCAL base axes, see :func:`momentum_matrix`)."""
        return self.M[:6, :]

    def mass_derivative(self, joint_number: int) -> np.ndarray:
        """(nv, nv) ``dM/dq`` of ``joint_number``; it must have been asked for in :meth:`compute`."""
        if joint_number not in self.dM_dq:
            raise InvalidArgumentError(
                "joint_number", joint_number, f"one of the joints computed: {sorted(self.dM_dq)}"
            )
        return self.dM_dq[joint_number]

    def check_for(self, robot: Robot, q=None, *, needs_velocity: bool = False) -> StateTerms:
        """``self`` if it was computed for ``robot`` (and for ``q`` (nq,) when given), else
        :class:`InvalidArgumentError`: terms handed in must describe the state asked about."""
        if robot is not self.robot:
            raise InvalidArgumentError(
                "terms", "<terms of another robot>", "StateTerms computed for this robot"
            )
        if q is not None and not np.array_equal(np.asarray(q, dtype=float), self.q):
            raise InvalidArgumentError(
                "terms", "<terms of another configuration>", "StateTerms computed at this q"
            )
        if needs_velocity and self.v is None:
            raise InvalidArgumentError("terms", "<terms without v>", "StateTerms computed with a velocity v")
        return self


def mass_derivative(robot: Robot, q: np.ndarray, v_index: int) -> np.ndarray:
    """(nv, nv) ``dM/dq_k`` at a validated ``q`` (nq,) for the 1-DOF coordinate with v index ``v_index``.

    Analytic: with ``C(q, v)`` Pinocchio's Coriolis matrix, ``Mdot = C + C^T``, so
    ``dM/dq_k = C(q, e_k) + C(q, e_k)^T``.
    """
    e = np.zeros(robot.nv)
    e[v_index] = 1.0
    c = pin.computeCoriolisMatrix(robot.model, robot.data, np.asarray(q, float), e)
    return c + c.T


def mass_matrix(robot: Robot, q) -> np.ndarray:
    """(nv, nv) joint-space inertia M(q) [SI], symmetric, Pinocchio coordinates (local base twist)."""
    (q, _) = check_state(robot, q)
    return _mass_matrix(robot, q)


def _mass_matrix(robot: Robot, q: np.ndarray) -> np.ndarray:
    m = pin.crba(robot.model, robot.data, q)
    return np.triu(m) + np.triu(m, 1).T  # CRBA fills the upper triangle only


def bias_forces(robot: Robot, q, v) -> np.ndarray:
    """(nv,) c(q, v): Coriolis and centrifugal forces (gravity is zero), Pinocchio coordinates."""
    q, v = check_state(robot, q, v)
    return _bias_forces(robot, q, v)


def _bias_forces(robot: Robot, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    return pin.nonLinearEffects(robot.model, robot.data, q, v).copy()


def base_acceleration_world(q, v, base_acceleration_local) -> np.ndarray:
    """(6,) paper's thetaddot_b (inertial) from Pinocchio's ``a[:6]`` (spatial, local frame).

    ``[R_0 (a_lin + omega_l x v_l); R_0 alpha_l]``: the classical acceleration of the base
    origin C_0 and the angular acceleration, inertial axes [m/s^2, rad/s^2].
    """
    rot = base_rotation(q)
    a = as_finite_array("base_acceleration_local", base_acceleration_local)
    v = as_finite_array("v", v)
    if a.shape[0] < 6 or v.shape[0] < 6 or a.ndim != 1 or v.ndim != 1:
        raise InvalidArgumentError(
            "base_acceleration_local/v", (a.shape, v.shape), "vectors of at least 6 entries"
        )
    return np.concatenate([rot @ (a[:3] + np.cross(v[3:6], v[:3])), rot @ a[3:6]])


def _base_drift_world(q, v) -> np.ndarray:
    """(6,) ``[R_0 (omega_l x v_l); 0]``: the bias term of :func:`base_acceleration_world`."""
    return base_acceleration_world(q, v, np.zeros(6))


def ee_jacobian(robot: Robot, q) -> np.ndarray:
    """(6, nv) Jacobian of the ``ee`` frame: [linear velocity of its origin; angular velocity],
    inertial axes (``LOCAL_WORLD_ALIGNED``), columns in Pinocchio's v (local base twist)."""
    (q, _) = check_state(robot, q)
    return pin.computeFrameJacobian(
        robot.model, robot.data, q, robot.ee_frame_id, pin.LOCAL_WORLD_ALIGNED
    ).copy()


def ee_acceleration_drift(robot: Robot, q, v) -> np.ndarray:
    """(6,) classical ``ee`` acceleration at zero joint-space acceleration (``Jdot v``), inertial axes."""
    q, v = check_state(robot, q, v)
    return _ee_acceleration_drift(robot, q, v)


def _ee_acceleration_drift(robot: Robot, q: np.ndarray, v: np.ndarray) -> np.ndarray:
    pin.forwardKinematics(robot.model, robot.data, q, v, np.zeros(robot.nv))
    acc = pin.getFrameClassicalAcceleration(
        robot.model, robot.data, robot.ee_frame_id, pin.LOCAL_WORLD_ALIGNED
    )
    return acc.vector.copy()


def momentum_matrix(robot: Robot, q) -> np.ndarray:
    """(6, nv) ``H = M[0:6, :]``: system spatial momentum [linear; angular] at the base
    origin in LOCAL base axes per unit of Pinocchio's v (see the module docstring)."""
    return mass_matrix(robot, q)[:6, :]


def momentum_world(robot: Robot, q, v, point=(0.0, 0.0, 0.0)) -> np.ndarray:
    """(6,) total momentum [P (kg m/s); L about ``point`` (kg m^2/s)], inertial frame.

    ``point`` (3,) is a fixed point of the inertial frame [m].  Computed by Pinocchio's
    centroidal momentum (at the CoM), then moved to ``point``.
    """
    q, v = check_state(robot, q, v)
    h = pin.computeCentroidalMomentum(robot.model, robot.data, q, v)
    com = robot.data.com[0]
    linear = h.linear.copy()
    angular = h.angular + np.cross(com - as_finite_array("point", point, (3,)), linear)
    return np.concatenate([linear, angular])
