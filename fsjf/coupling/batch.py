"""Batched local coupling indices: the whole index set, both forms, for N states at once.

Pinocchio is called once per state: ``crba`` for ``M`` (upper triangle, mirrored) and the
``ee`` frame Jacobian (``LOCAL_WORLD_ALIGNED``).  The exact form's momentum-conservation
test adds one ``computeCoriolisMatrix`` per state and tested passive joint (it also leaves
the joint Jacobians in ``data``, so the frame Jacobian is then only read out).
``nonLinearEffects`` is not called: the indices depend on ``M`` and ``J_ee`` only.
Everything else is numpy over stacks of small matrices (:mod:`fsjf.coupling.stacked_linalg`); there
is no per-state pseudo-inverse or SVD in a Python loop.

Notation (Pinocchio coordinates, DESIGN.md): ``W = M_bb^-1 M_b,joints`` (6, n) and
``M* = M_joints,joints - M_joints,b W`` (n, n), the joint-space inertia of the free-floating
arm (Schur complement of the base block).  With ``Sigma = M*_PP``:

- exact: ``X_P = Sigma^-1 M*_PA``, ``X_b = W_A - W_P X_P``, so ``[X_b; X_P] =
  M_bP,bP^-1 M_bP,A`` and ``J_bPA = M_bP = -[X_b; X_P]`` (so exact ``w_pA = eta_pA`` and
  ``w_bA = eta_bA`` where the first-order relation exists);
  ``M_tauA = M*_AA - M*_AP X_P`` (eq 58); ``M_ptau = M_PA M_tauA^-1`` etc., and
  ``M_etau = J_ee (M^-1)[:, A] = J_eA M_tauA^-1`` (block inverse of M);
- paper first order (eq 14, xi = 0): the minimum-norm solution of ``H_bP x = -H_A``,
  ``x = x0 - N (N^T N)^-1 N^T x0`` with the particular solution ``x0 = [-W_A; 0]`` and the
  null-space basis ``N = [-W_P; E_p]`` of ``H_bP``.  These normal equations,
  ``N^T N = E + W_P^T W_P >= E``, are never singular, so this equals ``-pinv(H_bP) H_A``
  without a rank guard;
- paper second order: eqs 49 and 52 as :func:`fsjf.coupling.second_order._paper_eliminations`; their
  pseudo-inverses are :func:`fsjf.coupling.stacked_linalg.pinv_full_rank` (normal equations of the
  row-normalized matrix, with a rank guard: near-singular states -- only those -- use
  ``np.linalg.pinv``, as the single-state path does).
  With p passive joints eq 52's ``M_bA`` has rank <= p, so for p < 6 ``eta_bA`` and
  ``eta_btau`` are exactly 0 here (the single-state path returns rounding noise, ~1e-97);
- the momentum-conservation residual of :func:`fsjf.coupling.first_order.momentum_conservation`,
  ``||N^T dM N||_F / ||N^T M N||_F`` with N orthonormal, is basis-independent; it is
  computed with ``B = [-W; E]`` and ``G = B^T B``:
  ``||N^T X N||_F^2 = tr(G^-1 B^T X B G^-1 B^T X B)``.  ``dM/dq_k = C(q, e_k) + C(q, e_k)^T``
  is analytic (Coriolis matrix), where the single-state path uses central differences;
  the residual of a conserving joint is then ~1e-15 instead of ~1e-9, that of a
  non-conserving one agrees to ~1e-5 relative, and the decision (threshold 1e-6) is the
  same.  Joints that :func:`fsjf.coupling.structural_conservation.structurally_conserving` proves
  conserving at every state (SSRMS joint 1 with an isotropic base, joint 7) are not tested
  per state (residual 0).

Manipulability: :func:`fsjf.coupling.stacked_linalg.manipulability_batch` (no SVD, backward stable),
and ``manip(A M_tauA^-1) = |det A| / det M_tauA`` for square A.

Agreement with :func:`fsjf.coupling.indices.local_indices` (:func:`fsjf.coupling.batch_check.compare_with_single_path`, used by
tests/test_batch.py and scripts/bench.py):
``|b - s| <= 1e-10 |s| + 1e-12 sigma_max^k`` (k = rows of the matrix).  Genuine values
agree to ~1e-14 typically, and at worst ~1e-10 relative for matrices with condition ~1e4
and more (both paths carry errors ~eps cond there).  The absolute term covers values that
are rounding noise of rank-deficient matrices (e.g. the exact ``w_bA`` with joint 1
passive, ~1e-21): both paths compute noise there, differently.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fsjf.coupling.conservation import CONSERVATION_RTOL
from fsjf.coupling.forms import FORMS, check_form
from fsjf.coupling.indices import FIRST_ORDER, INDEX_NAMES
from fsjf.coupling.partition import Partition
from fsjf.coupling.stacked_linalg import (
    inv,
    manipulability_batch,
    pinv_full_rank,
    solve,
    symmetrize_upper,
    transpose,
)
from fsjf.coupling.structural_conservation import structurally_conserving
from fsjf.errors import InvalidArgumentError, ShapeError
from fsjf.robot.model import Robot

#: States per internal block (bounds memory, keeps stacks in cache).
BLOCK_SIZE = 1024
#: Agreement with the single-state path: ``|b - s| <= RTOL |s| + NOISE sigma_max^k``.
AGREEMENT_RTOL = 1e-10
AGREEMENT_NOISE = 1e-12


@dataclass(frozen=True)
class BatchIndices:
    """The local index set at N states, in one or both forms.

    Attributes:
        forms: the forms computed (``"exact"``, ``"paper"``).
        values: ``{form: {name: (N,) float array}}`` for every name in
            :data:`fsjf.coupling.indices.INDEX_NAMES`; NaN where the index does not exist (exact
            first-order indices where :attr:`first_order_exists` is False).
        first_order_exists: (N,) bool, the exact first-order relation exists (every
            passive joint momentum-conserving).  All True when only ``"paper"`` is asked.
        conservation_residual: (N, p) residual of each passive joint (see
            :func:`fsjf.coupling.first_order.momentum_conservation`; analytic ``dM``, and 0 for joints
            :func:`~fsjf.coupling.structural_conservation.structurally_conserving` proves
            conserving), or ``None`` without ``"exact"``.
        passive: the passive joint numbers (columns of the residual).
    """

    forms: tuple[str, ...]
    values: dict
    first_order_exists: np.ndarray
    conservation_residual: np.ndarray | None
    passive: tuple[int, ...]

    @property
    def n_states(self) -> int:
        return int(self.first_order_exists.shape[0])

    def exists(self, form: str, name: str) -> np.ndarray:
        """(N,) bool: where index ``name`` of ``form`` is defined."""
        if form == "exact" and name in FIRST_ORDER:
            return self.first_order_exists.copy()
        return np.ones(self.n_states, dtype=bool)

    def at(self, i: int, form: str) -> dict:
        """``{name: float or None}`` at state ``i``, like :meth:`LocalIndices.values`."""
        out = {}
        for name in INDEX_NAMES:
            value = self.values[form][name][i]
            out[name] = None if np.isnan(value) else float(value)
        return out


# -- Pinocchio, once per state ----------------------------------------------------------
def _check_configurations(robot: Robot, qs) -> np.ndarray:
    qs = np.ascontiguousarray(qs, dtype=float)
    if qs.ndim != 2 or qs.shape[1] != robot.nq:
        raise ShapeError("qs", qs.shape, f"(N, {robot.nq}): one configuration q per row")
    if not np.all(np.isfinite(qs)):
        raise InvalidArgumentError("qs", "<non-finite entries>", "finite configurations")
    return qs


def stack_mass_and_jacobian(robot: Robot, qs) -> tuple[np.ndarray, np.ndarray]:
    """``M`` (N, nv, nv), symmetric, and ``J_ee`` (N, 6, nv) at configurations ``qs`` (N, nq).

    Same conventions as :func:`fsjf.coupling.second_order.mass_matrix` and
    :func:`fsjf.coupling.second_order.ee_jacobian` (Pinocchio coordinates, ``ee`` rows in inertial axes).
    Uses ``robot.data`` as the workspace (one robot per thread).
    """
    qs = _check_configurations(robot, qs)
    m, jac, _ = _stack(robot, qs, ())
    return symmetrize_upper(m), jac


def _stack(robot: Robot, qs: np.ndarray, v_indices):
    """``M`` (N, nv, nv) (upper triangles only, as CRBA fills them), ``J_ee`` (N, 6, nv) and
    ``[dM/dq_k (N, nv, nv)]`` (symmetric) for each v index.

    One pass over the states.  ``dM/dq_k`` is analytic (:func:`fsjf.coupling.terms.mass_derivative`); the
    Coriolis pass also leaves the joint Jacobians in ``data``, so the frame Jacobian is then
    read with ``getFrameJacobian`` instead of recomputed.
    """
    model, data = robot.model, robot.data
    crba, coriolis = pin.crba, pin.computeCoriolisMatrix
    frame, lwa = robot.ee_frame_id, pin.LOCAL_WORLD_ALIGNED
    rows = list(qs)
    ms, js = [], []
    if v_indices:
        units = []
        for k in v_indices:
            e = np.zeros(robot.nv)
            e[k] = 1.0
            units.append(e)
        cs: list[list] = [[] for _ in units]
        get_jacobian = pin.getFrameJacobian
        for q in rows:
            ms.append(crba(model, data, q))
            for e, out in zip(units, cs, strict=True):
                out.append(coriolis(model, data, q, e))
            js.append(get_jacobian(model, data, frame, lwa))
        dms = []
        for out in cs:
            c = np.array(out)
            dms.append(c + transpose(c))
    else:
        jacobian = pin.computeFrameJacobian
        for q in rows:
            ms.append(crba(model, data, q))
            js.append(jacobian(model, data, q, frame, lwa))
        dms = []
    return np.array(ms), np.array(js), dms


# -- the index set on one block ---------------------------------------------------------
@dataclass(frozen=True)
class _Layout:
    """Index arrays of a partition, computed once per batch."""

    p: np.ndarray  # (p,) passive indices into v
    a: np.ndarray  # (a,) active indices into v
    pc: np.ndarray  # the same, into the joint block (v index - 6)
    ac: np.ndarray

    @classmethod
    def of(cls, partition: Partition) -> _Layout:
        p, a = partition.passive_indices, partition.active_indices
        return cls(p, a, p - 6, a - 6)


def _times_inv_tau(a: np.ndarray, manip_a: np.ndarray, inv_tau, det_tau) -> np.ndarray:
    """Manipulability of ``a @ M_tauA^-1``.  Square: ``|det a| / det M_tauA`` (no product)."""
    if a.shape[-2] == a.shape[-1]:
        return manip_a / det_tau
    return manipulability_batch(a @ inv_tau)


def _block(m, jac, dms, tested, lay: _Layout, forms, rtol) -> tuple[dict, np.ndarray, np.ndarray | None]:
    n = m.shape[0]
    m_bb = symmetrize_upper(m[:, :6, :6])
    h_m = m[:, :6, 6:]  # (N, 6, n), in CRBA's upper triangle
    m_jj = symmetrize_upper(m[:, 6:, 6:])
    w = np.linalg.solve(m_bb, h_m)  # (N, 6, n) = M_bb^-1 M_b,joints
    m_star = m_jj - transpose(h_m) @ w  # (N, n, n)
    s_p = m_star[:, lay.pc]
    s_pp, s_pa = s_p[:, :, lay.pc], s_p[:, :, lay.ac]
    s_aa = m_star[:, lay.ac][:, :, lay.ac]
    w_p, w_a = w[:, :, lay.pc], w[:, :, lay.ac]
    x_p = solve(s_pp, s_pa)  # (N, p, a)
    x_b = w_a - w_p @ x_p  # (N, 6, a)
    m_tau = s_aa - transpose(s_pa) @ x_p  # eq 58
    inv_tau = np.linalg.inv(m_tau)
    det_tau = np.linalg.det(m_tau)
    j_b, j_p, j_a = jac[:, :, :6], jac[:, :, lay.p], jac[:, :, lay.a]

    values: dict = {}
    residual = None
    exists = np.ones(n, dtype=bool)
    if "exact" in forms:
        j_ea = j_a - j_b @ x_b - j_p @ x_p
        w_pa = manipulability_batch(x_p)  # J_PA = M_PA = -X_P
        w_ba = manipulability_batch(x_b)  # J_bA = M_bA = -X_b (up to the base rotation)
        w_ea = manipulability_batch(j_ea)
        residual = np.zeros((n, lay.p.size))  # structurally conserving joints: 0
        residual[:, tested] = _conservation(m_star, w, dms)
        exists = np.all(residual < rtol, axis=1)
        values["exact"] = {
            "w_eA": np.where(exists, w_ea, np.nan),
            "w_pA": np.where(exists, w_pa, np.nan),
            "w_bA": np.where(exists, w_ba, np.nan),
            "eta_pA": w_pa,
            "eta_bA": w_ba,
            "eta_ptau": _times_inv_tau(x_p, w_pa, inv_tau, det_tau),
            "eta_btau": _times_inv_tau(x_b, w_ba, inv_tau, det_tau),
            "eta_etau": _times_inv_tau(j_ea, w_ea, inv_tau, det_tau),  # J_ee (M^-1)[:, A]
        }
    if "paper" in forms:
        # First order: minimum-norm solution of H_bP x = -H_A (module docstring).
        gram = np.eye(lay.p.size) + transpose(w_p) @ w_p
        coef = solve(gram, transpose(w_p) @ w_a)  # (N, p, a)
        xb_paper = w_p @ coef - w_a
        j_ea_paper = j_a + j_b @ xb_paper - j_p @ coef
        m_pa, m_ba = _paper_second_order(m_bb, h_m, m_jj, w_p, w_a, lay)
        w_ea_paper = manipulability_batch(j_ea_paper)
        eta_pa = manipulability_batch(m_pa)
        # Eq 52's M_bA = E (.) with E (6, p): rank <= p, so with p < 6 its manipulability
        # (6 rows) is exactly 0 (the single-state path returns rounding noise, ~1e-97).
        eta_ba = np.zeros(n) if lay.p.size < 6 else manipulability_batch(m_ba)
        values["paper"] = {
            "w_eA": w_ea_paper,
            "w_pA": manipulability_batch(coef),  # J_PA = -coef
            "w_bA": manipulability_batch(xb_paper),
            "eta_pA": eta_pa,
            "eta_bA": eta_ba,
            "eta_ptau": _times_inv_tau(m_pa, eta_pa, inv_tau, det_tau),
            "eta_btau": _times_inv_tau(m_ba, eta_ba, inv_tau, det_tau),
            "eta_etau": _times_inv_tau(j_ea_paper, w_ea_paper, inv_tau, det_tau),
        }
    return values, exists, residual


def _paper_second_order(m_bb, h_m, m_jj, w_p, w_a, lay: _Layout) -> tuple[np.ndarray, np.ndarray]:
    """Eqs 49 and 52 as :func:`fsjf.coupling.second_order._paper_eliminations`: (M_PA, M_bA_local).

    ``m_bb`` (N, 6, 6), ``h_m`` (N, 6, n) and ``m_jj`` (N, n, n) are the base, base-joint
    and joint blocks of M; ``W_P``, ``W_A`` as in the module docstring.
    """
    m_bp = h_m[:, :, lay.pc]  # M_bmP (N, 6, p)
    m_pb = transpose(m_bp)
    m_p = m_jj[:, lay.pc]
    m_pp, m_pa = m_p[:, :, lay.pc], m_p[:, :, lay.ac]
    m_ba = h_m[:, :, lay.ac]
    inv_pp = inv(m_pp)
    pinv_pb = pinv_full_rank(m_pb)  # M_mbP^+ (N, 6, p)
    d = pinv_full_rank(pinv_pb @ m_pp - w_p)  # inv_bb @ bP = W_P; (N, p, 6)
    out_pa = d @ (w_a - pinv_pb @ m_pa)  # inv_bb @ bA = W_A
    pinv_bp = pinv_full_rank(m_bp)  # M_bmP^+ (N, p, 6)
    e = pinv_full_rank(inv_pp @ m_pb - pinv_bp @ m_bb)  # (N, 6, p)
    out_ba = e @ (pinv_bp @ m_ba - inv_pp @ m_pa)
    return out_pa, out_ba


def _conservation(m_star, w, dms) -> np.ndarray:
    """(N, p) ``||N^T dM N||_F / ||N^T M N||_F`` with N orthonormal (module docstring).

    With ``B = [-W; E]`` (``B^T M B = M*``) and ``G = B^T B``:
    ``||N^T X N||_F^2 = tr(G^-1 B^T X B G^-1 B^T X B)``.
    """
    n, nj = m_star.shape[0], m_star.shape[-1]
    if not dms:
        return np.zeros((n, 0))
    w_t = transpose(w)
    g_inv = np.linalg.inv(np.eye(nj) + w_t @ w)
    z = g_inv @ m_star
    denom = np.sqrt(np.einsum("nij,nji->n", z, z))
    out = np.empty((n, len(dms)))
    for k, dm in enumerate(dms):
        cross = w_t @ dm[:, :6, 6:]
        y = dm[:, 6:, 6:] - cross - transpose(cross) + w_t @ dm[:, :6, :6] @ w  # B^T dM B
        z = g_inv @ y
        out[:, k] = np.sqrt(np.abs(np.einsum("nij,nji->n", z, z))) / denom
    return out


def batch_indices(
    robot: Robot,
    partition: Partition,
    qs,
    forms: tuple[str, ...] | list[str] = FORMS,
    *,
    rtol: float = CONSERVATION_RTOL,
    block_size: int = BLOCK_SIZE,
    structural: bool = True,
) -> BatchIndices:
    """The local index set of :func:`fsjf.coupling.indices.local_indices` at every row of ``qs``.

    Args:
        robot: the robot (its ``data`` is the workspace; not thread-safe).
        partition: passive / active / locked sets; at least one passive joint.
        qs: (N, nq) Pinocchio configurations (free-flyer layout).
        forms: any of ``"exact"``, ``"paper"``.
        rtol: threshold of the exact form's momentum-conservation test, as
            :func:`fsjf.coupling.first_order.momentum_conservation`.
        block_size: states per internal block (bounds memory; results do not depend on it).
        structural: skip the per-state conservation test of passive joints that
            :func:`~fsjf.coupling.structural_conservation.structurally_conserving` proves
            conserving (their residual is reported as 0); ``False`` tests every passive
            joint at every state.

    Returns:
        :class:`BatchIndices`.  Indices depend on the joint angles only (not on the base
        pose), as in the single-state path.
    """
    forms = tuple(check_form(f) for f in dict.fromkeys(forms))
    if not forms:
        raise InvalidArgumentError("forms", forms, "at least one of 'exact', 'paper'")
    partition.check_robot(robot)
    if not partition.passive:
        raise InvalidArgumentError("passive", [], "at least one passive (free-swinging) joint")
    if isinstance(block_size, bool) or not isinstance(block_size, (int, np.integer)) or block_size < 1:
        raise InvalidArgumentError("block_size", block_size, "an integer >= 1")
    qs = _check_configurations(robot, qs)
    lay = _Layout.of(partition)
    tested: list[int] = []  # columns of the passive joints tested state by state
    if "exact" in forms:
        tested = [
            col
            for col, k in enumerate(partition.passive)
            if not (structural and structurally_conserving(robot, k))
        ]
    v_shift = [int(lay.p[col]) for col in tested]
    n = qs.shape[0]
    values = {f: {name: np.empty(n) for name in INDEX_NAMES} for f in forms}
    exists = np.ones(n, dtype=bool)
    residual = np.zeros((n, len(partition.passive))) if "exact" in forms else None
    for start in range(0, n, block_size):
        stop = min(start + block_size, n)
        m, jac, dms = _stack(robot, qs[start:stop], v_shift)
        block_values, block_exists, block_residual = _block(m, jac, dms, tested, lay, forms, rtol)
        for f in forms:
            for name in INDEX_NAMES:
                values[f][name][start:stop] = block_values[f][name]
        exists[start:stop] = block_exists
        if residual is not None:
            residual[start:stop] = block_residual
    return BatchIndices(forms, values, exists, residual, partition.passive)


__all__ = [
    "AGREEMENT_NOISE",
    "AGREEMENT_RTOL",
    "BLOCK_SIZE",
    "BatchIndices",
    "batch_indices",
    "manipulability_batch",
    "stack_mass_and_jacobian",
    "structurally_conserving",
]
