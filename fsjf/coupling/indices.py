"""Coupling indices: manipulability of the coupling matrices (eqs 36-43, 50, 53, 61, 64).

The manipulability of an (r, c) matrix A is ``sqrt(det(A A^T))``, computed as the
product of its singular values (values near 1e-40 occur, so its log10 is kept too).
When r > c, ``A A^T`` is singular by shape and the manipulability is exactly 0.

The local index set at one state, for a :class:`~fsjf.coupling.partition.Partition`:

=========  ===================  ==========
name       matrix               order
=========  ===================  ==========
w_eA       J_eA (6, a)          first
w_pA       J_PA (p, a)          first
w_bA       J_bA (6, a)          first
eta_pA     M_PA (p, a)          second
eta_bA     M_bA (6, a)          second
eta_ptau   M_ptau (p, a)        second
eta_btau   M_btau (6, a)        second
eta_etau   M_etau (6, a)        second
=========  ===================  ==========

In ``form="exact"`` a first-order index is ``None`` where no exact first-order relation
exists (a passive joint that does not conserve its generalized momentum): it is never
replaced by the paper's value.  Indices are frame-independent (the base-row frame
change is orthogonal), so they are the same in the paper's and Pinocchio's conventions.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np

from fsjf.coupling.first_order import first_order_coupling
from fsjf.coupling.forms import check_form
from fsjf.coupling.partition import Partition
from fsjf.coupling.second_order import second_order_coupling
from fsjf.coupling.terms import StateTerms
from fsjf.robot.model import Robot

INDEX_NAMES = ("w_eA", "w_pA", "w_bA", "eta_pA", "eta_bA", "eta_ptau", "eta_btau", "eta_etau")
FIRST_ORDER = ("w_eA", "w_pA", "w_bA")


@dataclass(frozen=True)
class Manipulability:
    """Manipulability of one matrix and the numbers that go with it.

    Attributes:
        value: sqrt(det(A A^T)) = product of the singular values (0 when rows > cols).
        log10: log10 of ``value`` (``-inf`` when it is 0).
        min_singular: smallest of the min(rows, cols) singular values (0 when rows > cols).
        condition: largest / smallest singular value (``inf`` when rank-deficient).
        singular_values: all singular values, descending.
        shape: the matrix shape.
    """

    value: float
    log10: float
    min_singular: float
    condition: float
    singular_values: tuple[float, ...]
    shape: tuple[int, int]


def manipulability(matrix: np.ndarray) -> Manipulability:
    """:class:`Manipulability` of a 2-D ``matrix`` (see the module docstring)."""
    a = np.atleast_2d(np.asarray(matrix, dtype=float))
    rows, cols = a.shape
    sv = np.linalg.svd(a, compute_uv=False) if a.size else np.zeros(0)
    if rows > cols or sv.size == 0:
        return Manipulability(0.0, -math.inf, 0.0, math.inf, tuple(sv.tolist()), (rows, cols))
    smallest = float(sv[-1])
    log10 = float(np.sum(np.log10(sv))) if smallest > 0.0 else -math.inf
    condition = float(sv[0] / smallest) if smallest > 0.0 else math.inf
    return Manipulability(float(np.prod(sv)), log10, smallest, condition, tuple(sv.tolist()), (rows, cols))


@dataclass(frozen=True)
class LocalIndices:
    """The local index set at one state in one form.

    Attributes:
        form: ``"exact"`` or ``"paper"``.
        indices: ``{name: Manipulability or None}`` for every name in :data:`INDEX_NAMES`.
        reason: why first-order indices are ``None`` ('' when they are not).
        partition: the failure set (``partition.passive``, ``partition.active``: joint numbers).
        q: (nq,) the configuration (read-only).
    """

    form: str
    indices: dict
    reason: str = ""
    partition: Partition | None = None
    q: np.ndarray | None = field(default=None, repr=False)

    def values(self) -> dict:
        """``{name: float or None}``: the manipulability values."""
        return {k: (None if m is None else m.value) for k, m in self.indices.items()}

    def __getitem__(self, name: str) -> float | None:
        m = self.indices[name]
        return None if m is None else m.value


def index_terms(robot: Robot, partition: Partition, q) -> StateTerms:
    """The :class:`~fsjf.coupling.terms.StateTerms` every index at ``q`` (nq,) needs, in both
    forms: at rest (v = 0; the indices depend on q only), with ``dM/dq`` of the passive joints."""
    return StateTerms.compute(robot, q, np.zeros(robot.nv), mass_derivative_joints=partition.passive)


def local_indices(
    robot: Robot, partition: Partition, q, form: str = "exact", *, terms: StateTerms | None = None
) -> LocalIndices:
    """Every local index at configuration ``q`` (nq,).  The indices depend on q only.

    Args:
        robot, partition: the robot and its failure set.
        q: (nq,) configuration (free-flyer layout).
        form: ``"exact"`` (default) or ``"paper"``.
        terms: :func:`index_terms` of the state, to share between the two forms (one
            ``crba`` for both); by default computed here.

    Returns:
        :class:`LocalIndices`: ``indices[name]`` is a :class:`Manipulability` (value,
        singular values, condition number) for each of :data:`INDEX_NAMES`, or ``None``
        for a first-order index with no exact relation (``reason`` says why).
    """
    check_form(form)
    partition.check_robot(robot)
    terms = (
        index_terms(robot, partition, q) if terms is None else terms.check_for(robot, q, needs_velocity=True)
    )
    first = first_order_coupling(robot, partition, terms.q, form, terms=terms)
    second = second_order_coupling(robot, partition, terms.q, None, form, terms=terms)
    out: dict = {}
    if first.exists:
        out["w_eA"] = manipulability(first.J_eA)
        out["w_pA"] = manipulability(first.J_PA)
        out["w_bA"] = manipulability(first.J_bA)
    else:
        out.update(dict.fromkeys(FIRST_ORDER))
    out["eta_pA"] = manipulability(second.M_PA)
    out["eta_bA"] = manipulability(second.M_bA)
    out["eta_ptau"] = manipulability(second.M_ptau)
    out["eta_btau"] = manipulability(second.M_btau)
    out["eta_etau"] = manipulability(second.M_etau)
    return LocalIndices(form, {k: out[k] for k in INDEX_NAMES}, first.reason, partition, terms.q)


def task_index(
    robot: Robot, partition: Partition, q, rows: Sequence[str], form: str = "exact"
) -> Manipulability | None:
    """Eq 43: manipulability of the task Jacobian built from named ``rows`` (eq 42).

    ``None`` in the exact form where no exact first-order relation exists.
    """
    first = first_order_coupling(robot, partition, q, form)
    if not first.exists:
        return None
    return manipulability(first.task_jacobian(rows))
