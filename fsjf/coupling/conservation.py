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
from fsjf.coupling.terms import StateTerms, mass_matrix
from fsjf.robot.model import Robot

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
    robot: Robot,
    partition: Partition,
    q,
    *,
    rtol: float = CONSERVATION_RTOL,
    step: float | None = None,
    terms: StateTerms | None = None,
) -> ConservationCheck:
    """Test each passive joint for momentum conservation on zero-momentum motions.

    A free-swinging joint's generalized momentum ``p_P = M[P, :] v`` changes at the rate
    ``1/2 v^T (dM/dtheta_P) v`` (other coordinates and v held fixed).  On zero-momentum
    motions ``v = N y`` this vanishes for every y exactly when ``N^T (dM/dtheta_P) N = 0``.

    Args:
        robot, partition: the robot and its failure set.
        q: (nq,) configuration (free-flyer layout).
        rtol: threshold on the residual ``||N^T dM N||_F / ||N^T M N||_F``.
        step: ``None`` (default): ``dM/dtheta_P`` is analytic (Pinocchio's Coriolis matrix,
            :class:`~fsjf.coupling.terms.StateTerms`), so a conserving joint's residual is
            rounding noise (~1e-15).  A step [rad] instead takes a central finite difference
            of M (truncation error ~ step^2; with 1e-5 a conserving joint reads ~1e-9), an
            independent route used by the tests.  A non-conserving joint reads O(1e-2) or
            more either way; ``rtol`` = 1e-6 separates the two.
        terms: the state's :class:`StateTerms` (with ``dM/dq`` of the passive joints), to
            reuse instead of recomputing; must be those of ``robot`` at ``q``.

    Returns:
        :class:`ConservationCheck`: per passive joint, the residual (dimensionless) and
        whether it is below ``rtol``.

    Note that M itself may depend on theta_P (joint 1 of SSRMS: through the base-frame
    rotation) for a conserving joint: that is why the test is on the projected derivative.
    """
    partition.check_robot(robot)
    if terms is None:
        joints = partition.passive if step is None else ()
        terms = StateTerms.compute(robot, q, mass_derivative_joints=joints)
    else:
        terms.check_for(robot, q)
    if step is None:
        return conservation_from_terms(terms, partition, rtol)
    residual = []
    for number in partition.passive:
        iq = robot.q_index(number)
        qp, qm = terms.q.copy(), terms.q.copy()
        qp[iq] += step
        qm[iq] -= step
        residual.append((mass_matrix(robot, qp) - mass_matrix(robot, qm)) / (2.0 * step))
    return _check(terms.M, partition.passive, residual, rtol)


def conservation_from_terms(
    terms: StateTerms, partition: Partition, rtol: float = CONSERVATION_RTOL
) -> ConservationCheck:
    """:func:`momentum_conservation` on precomputed terms (they must hold ``dM/dq`` of every
    passive joint: ``StateTerms.compute(..., mass_derivative_joints=partition.passive)``)."""
    derivatives = [terms.mass_derivative(number) for number in partition.passive]
    return _check(terms.M, partition.passive, derivatives, rtol)


def _check(m: np.ndarray, joints: tuple[int, ...], derivatives, rtol: float) -> ConservationCheck:
    null = _null_space(m[:6, :])
    scale = np.linalg.norm(null.T @ m @ null)
    residual = np.asarray([np.linalg.norm(null.T @ dm @ null) / scale for dm in derivatives])
    return ConservationCheck(joints, residual, residual < rtol, rtol)


def _null_space(matrix: np.ndarray) -> np.ndarray:
    """Orthonormal basis (cols) of the null space of a full-row-rank ``matrix``."""
    _, _, vt = np.linalg.svd(matrix)
    return vt[matrix.shape[0] :].T
