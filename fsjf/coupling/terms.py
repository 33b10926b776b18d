"""Terms of the equations of motion at one state, computed by Pinocchio.

Frames: Pinocchio's coordinates, ``v = [v_0, omega_0 (LOCAL base frame), qdot]``; where a
function reports inertial quantities, its docstring says so.
"""

from __future__ import annotations

import numpy as np
import pinocchio as pin

from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import Robot
from fsjf.robot.state import base_rotation, check_state
from fsjf.validation import as_finite_array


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
