"""Momentum conservation of free-swinging joints (DESIGN.md, "First order").

A free-swinging joint obeys tau_P = 0, so its generalized momentum ``p_P = M[P, :] v``
changes at the rate ``1/2 v^T (dM/dtheta_P) v``.  :func:`momentum_conservation` tests
numerically whether that rate vanishes on every zero-momentum motion;
:mod:`fsjf.coupling.structural_conservation` gives the structural (exact) test.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.coupling.terms import mass_matrix
from fsjf.robot.model import Robot
from fsjf.robot.state import check_state

#: Relative threshold of :func:`momentum_conservation` (see its docstring).
CONSERVATION_RTOL = 1e-6


@dataclass(frozen=True)
class ConservationCheck:
    """Whether each passive joint conserves its generalized momentum at a state.

    Attributes:
        joints: the passive joint numbers.
        residual: (p,) ``||N^T (dM/dtheta_P) N||_F / ||N^T M N||_F`` for each; N spans
            the zero-momentum velocities (null space of ``M[0:6, :]``).
        conserving: (p,) ``residual < rtol``.
        rtol: the threshold used.
    """

    joints: tuple[int, ...]
    residual: np.ndarray
    conserving: np.ndarray
    rtol: float

    @property
    def all_conserving(self) -> bool:
        return bool(np.all(self.conserving))


def momentum_conservation(
    robot: Robot, partition: Partition, q, *, rtol: float = CONSERVATION_RTOL, step: float = 1e-5
) -> ConservationCheck:
    """Test each passive joint for momentum conservation on zero-momentum motions.

    A free-swinging joint's generalized momentum ``p_P = M[P, :] v`` changes at the rate
    ``1/2 v^T (dM/dtheta_P) v`` (other coordinates and v held fixed).  On zero-momentum
    motions ``v = N y`` this vanishes for every y exactly when ``N^T (dM/dtheta_P) N = 0``.

    ``dM/dtheta_P`` is a central finite difference with ``step`` [rad] (truncation error
    ~ step^2 ~ 1e-10 relative), so the residual of a conserving joint is ~1e-9 and that of
    a non-conserving one O(1e-2) or more; ``rtol`` = 1e-6 separates the two.  Note that M
    itself may depend on theta_P (joint 1 of SSRMS: through the base-frame rotation) for a
    conserving joint: that is why the test is on the projected derivative.
    """
    partition.check_robot(robot)
    (q, _) = check_state(robot, q)
    m = mass_matrix(robot, q)
    null = _null_space(m[:6, :])
    scale = np.linalg.norm(null.T @ m @ null)
    residual = []
    for number in partition.passive:
        iq = robot.q_index(number)
        qp, qm = q.copy(), q.copy()
        qp[iq] += step
        qm[iq] -= step
        dm = (mass_matrix(robot, qp) - mass_matrix(robot, qm)) / (2.0 * step)
        residual.append(np.linalg.norm(null.T @ dm @ null) / scale)
    residual = np.asarray(residual)
    return ConservationCheck(partition.passive, residual, residual < rtol, rtol)


def _null_space(matrix: np.ndarray) -> np.ndarray:
    """Orthonormal basis (cols) of the null space of a full-row-rank ``matrix``."""
    _, _, vt = np.linalg.svd(matrix)
    return vt[matrix.shape[0] :].T
