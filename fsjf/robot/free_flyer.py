"""Pinocchio's free-flyer configuration as the state of an ODE: quaternion normalization and ``dq/dt``.

Layout (DESIGN.md): ``q = [r_0 (3) inertial frame [m], quaternion x y z w (4), joint
angles [rad]]`` and ``v = [v_0, omega_0 (LOCAL base frame) [m/s, rad/s], joint rates
[rad/s]]``.  An integrator on ``y = [q, v]`` uses the exact kinematic relation
(:func:`configuration_rate`) and integrates the quaternion in R^4; the flow of
``quatdot`` preserves the norm, so :func:`normalize_configuration` only removes the
integrator's error.
"""

from __future__ import annotations

import numpy as np

from fsjf.errors import InvalidArgumentError


def normalize_configuration(q: np.ndarray) -> np.ndarray:
    """Copy of ``q`` (nq,) with its base quaternion ``q[3:7]`` scaled to unit norm."""
    out = np.array(q, dtype=float)
    norm = np.sqrt(out[3] ** 2 + out[4] ** 2 + out[5] ** 2 + out[6] ** 2)
    if not norm > 1e-12:
        raise InvalidArgumentError("q[3:7]", out[3:7].tolist(), "a nonzero base quaternion (x y z w)")
    out[3:7] /= norm
    return out


def configuration_rate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """(nq,) ``dq/dt`` for the free-flyer layout; ``q`` (nq,) with a unit quaternion, ``v`` (nv,).

    ``rdot_0 = R_0 v[0:3]`` (inertial frame [m/s]); ``quatdot = 1/2 quat (x) [omega, 0]``
    with ``omega = v[3:6]`` in the local base frame (Hamilton product, x y z w order);
    ``d q_k / dt = v_k`` for the 1-DOF arm joints.
    """
    x, y, z, w = q[3], q[4], q[5], q[6]
    wx, wy, wz = v[3], v[4], v[5]
    vx, vy, vz = v[0], v[1], v[2]
    # R_0 v_lin, with R_0 from the unit quaternion
    rdot = (
        (1 - 2 * (y * y + z * z)) * vx + 2 * (x * y - z * w) * vy + 2 * (x * z + y * w) * vz,
        2 * (x * y + z * w) * vx + (1 - 2 * (x * x + z * z)) * vy + 2 * (y * z - x * w) * vz,
        2 * (x * z - y * w) * vx + 2 * (y * z + x * w) * vy + (1 - 2 * (x * x + y * y)) * vz,
    )
    quatdot = (
        0.5 * (w * wx + y * wz - z * wy),
        0.5 * (w * wy + z * wx - x * wz),
        0.5 * (w * wz + x * wy - y * wx),
        -0.5 * (x * wx + y * wy + z * wz),
    )
    out = np.empty(len(q))
    out[0:3] = rdot
    out[3:7] = quatdot
    out[7:] = v[6:]
    return out


def state_rate(q: np.ndarray, v: np.ndarray, a: np.ndarray) -> np.ndarray:
    """(nq + nv,) ``dy/dt`` of the integrators' state ``y = [q, v]``: ``[configuration_rate(q, v); a]``.

    ``q`` (nq,) with a unit quaternion, ``v`` (nv,) (base twist in the LOCAL base frame),
    ``a`` (nv,) the acceleration [m/s^2, rad/s^2] in the same coordinates.
    """
    out = np.empty(len(q) + len(v))
    out[: len(q)] = configuration_rate(q, v)
    out[len(q) :] = a
    return out


__all__ = ["configuration_rate", "normalize_configuration", "state_rate"]
