"""Locked joints in the full model: the constrained acceleration and the impulsive lock.

A locked (braked) joint keeps its place in Pinocchio's q (nq,) and v (nv,); its brake adds
a generalized force on its own row of ``M a + c = tau`` only.  With ``E`` (nv, l) the
columns of the identity at the locked joints' v indices:

- **Acceleration** (:func:`constrained_acceleration`): ``a0 = aba(q, v, tau)``,
  ``U = M^-1 E`` (``pin.aba(q, 0, e_j)`` per locked joint: gravity is zero and
  ``c(q, 0) = 0``), ``lambda = -(E^T U)^-1 E^T a0`` (the brake torques [N m]) and
  ``a = a0 + U lambda``, so that ``E^T a = 0`` exactly and ``M a + c = tau + E lambda``.
- **Lock** (:func:`lock_jump`): see its docstring.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import pinocchio as pin

from fsjf.coupling.terms import mass_matrix
from fsjf.robot.model import Robot


def constrained_acceleration(
    robot: Robot, q: np.ndarray, v: np.ndarray, tau: np.ndarray, locked: Sequence[int]
) -> tuple[np.ndarray, np.ndarray]:
    """``(a (nv,), lambda (l,))``: the accelerations with the joints at v indices ``locked``
    held rigid, and their brake torques [N m].

    ``q`` (nq,) unit quaternion, ``v`` (nv,) with zero rates at ``locked``, ``tau`` (nv,)
    the other generalized forces (base rows [N, N m] LOCAL frame, joint rows [N m]).
    ``a[locked]`` is set to exactly 0.0.  Uses ``robot.data`` as workspace.
    """
    model, data = robot.model, robot.data
    a0 = pin.aba(model, data, q, v, tau).copy()
    if not len(locked):
        return a0, np.zeros(0)
    zero = np.zeros(robot.nv)
    columns = []
    for k in locked:
        unit = np.zeros(robot.nv)
        unit[k] = 1.0
        columns.append(pin.aba(model, data, q, zero, unit).copy())
    U = np.array(columns).T  # (nv, l) = M^-1 E
    lam = -np.linalg.solve(U[locked, :], a0[locked])
    a = a0 + U @ lam
    a[list(locked)] = 0.0
    return a, lam


def lock_jump(
    robot: Robot, q: np.ndarray, v_before: np.ndarray, joint_index: int, locked: Sequence[int] = ()
) -> dict:
    """The impulsive, momentum-conserving velocity jump when the joint at v index
    ``joint_index`` locks, with the joints at v indices ``locked`` already locked.

    Closed form (no other joint locked)::

        v+ = v- - M^-1 e_j (e_j^T v-) / (e_j^T M^-1 e_j),
        T- - T+ = (e_j^T v-)^2 / (2 e_j^T M^-1 e_j) >= 0.

    Derivation: the brake's impulse acts on row j only, ``M (v+ - v-) = e_j lambda``,
    so ``v+ = v- + M^-1 e_j lambda``; the lock ``e_j^T v+ = 0`` gives
    ``lambda = -(e_j^T v-) / (e_j^T M^-1 e_j)`` [N m s].  Every other generalized momentum
    ``(M v)_i, i != j`` (the base rows: the total momentum) is unchanged.

    With joints L already locked their brakes react too: the impulse space is
    ``E = [e_L, e_j]`` and ``lambda = (E^T M^-1 E)^-1 E^T v-`` with ``v+ = v- - M^-1 E lambda``
    (the same two lines with E for e_j), and ``T- - T+ = 1/2 (E^T v-)^T (E^T M^-1 E)^-1
    (E^T v-) >= 0``.  The one-row formula alone would set the locked joints moving.

    Args:
        robot: the arm (full model, the joint in it).
        q: (nq,) configuration, unit quaternion.
        v_before: (nv,) velocity before the lock, zero at ``locked``.
        joint_index: the locking joint's index into v.
        locked: v indices of the joints locked before.

    Returns:
        ``{"v_after" (nv,) (exactly 0.0 at the locked joints), "impulse_Nms" (l+1,) brake
        impulses on rows ``[*locked, joint_index]``, "kinetic_energy_before_J",
        "kinetic_energy_after_J"}``.
    """
    rows = [*locked, joint_index]
    M = mass_matrix(robot, q)
    U = np.linalg.solve(M, np.eye(robot.nv)[:, rows])  # M^-1 E
    lam = np.linalg.solve(U[rows, :], v_before[rows])
    v_after = v_before - U @ lam
    v_after[rows] = 0.0
    return {
        "v_after": v_after,
        "impulse_Nms": -lam,
        "kinetic_energy_before_J": float(0.5 * v_before @ M @ v_before),
        "kinetic_energy_after_J": float(0.5 * v_after @ M @ v_after),
    }


__all__ = ["constrained_acceleration", "lock_jump"]
