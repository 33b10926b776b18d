"""Crocoddyl actuation of a free-floating arm with free-swinging joints: a selection matrix.

``tau (nv,) = S u``: ``u (a,)`` are the active joints' torques [N m] in the partition's
active order (v order), and ``S (nv, a)`` has a single 1 per column, on the active
joint's v row.  The base rows (0:6, the base wrench) and the passive rows are identically
zero, so ``tau_b = tau_P = 0`` hold exactly in every plan built on this model: the
optimizer cannot push the base or a free-swinging joint.

``S`` is constant: ``dtau/du = S``, ``dtau/dx = 0``; the inverse map is ``u = tau[active]``
(``S^T``).  State ``x = [q (nq), v (nv)]`` in Pinocchio's free-flyer layout.
"""

from __future__ import annotations

import crocoddyl
import numpy as np

from fsjf.errors import InvalidArgumentError


def selection_matrix(nv: int, active_v) -> np.ndarray:
    """(nv, a) ``S`` with ``S[active_v[i], i] = 1`` and zeros elsewhere."""
    active_v = np.asarray(active_v, dtype=int).reshape(-1)
    if active_v.size == 0:
        raise InvalidArgumentError("active_v", [], "at least one active joint (nothing can be actuated)")
    if active_v.min() < 6 or active_v.max() >= nv or len(set(active_v.tolist())) != active_v.size:
        raise InvalidArgumentError("active_v", active_v.tolist(), f"distinct joint v indices in 6..{nv - 1}")
    selection = np.zeros((nv, active_v.size))
    selection[active_v, np.arange(active_v.size)] = 1.0
    return selection


class SelectionActuation(crocoddyl.ActuationModelAbstract):
    """``tau = S u`` on a ``crocoddyl.StateMultibody`` (see the module docstring).

    Args:
        state: the multibody state of the free-floating model.
        active_v: (a,) v indices of the active joints (``Partition.active_indices``).
    """

    def __init__(self, state: crocoddyl.StateMultibody, active_v):
        self.selection = selection_matrix(state.nv, active_v)
        self.active_v = np.asarray(active_v, dtype=int).reshape(-1)
        crocoddyl.ActuationModelAbstract.__init__(self, state, int(self.active_v.size))

    # calc and calcDiff run from C++ at every RK4 stage of every knot (tens of thousands of
    # calls per solve), so they do the least: the rows of tau that are not active and
    # dtau/du are set once, by createData, and nothing else writes them (Crocoddyl reads
    # them only).  Measured on track-ee-and-regulate (50 knots, 92 FDDP iterations): the
    # soft solve takes 2.1 s against 2.5 s with tau zeroed and dtau_du copied per call, and
    # its plan is bit-identical.
    def calc(self, data, x, u):
        data.tau[self.active_v] = u

    def calcDiff(self, data, x, u):
        pass  # dtau/du = S, constant: written by createData

    def commands(self, data, x, tau):
        data.u[:] = np.asarray(tau)[self.active_v]

    def torqueTransform(self, data, x, u):
        data.Mtau[:, :] = self.selection.T  # pinv(S) = S^T for a selection

    def createData(self):
        data = crocoddyl.ActuationDataAbstract(self)
        data.tau[:] = 0.0  # the base and passive rows stay zero: calc writes the active ones only
        data.dtau_du[:, :] = self.selection
        data.Mtau[:, :] = self.selection.T
        return data


__all__ = ["SelectionActuation", "selection_matrix"]
