"""Second-order (dynamic) coupling: the partitioned Lagrange equations, eqs 29-30 and 45-78.

Everything starts from Pinocchio's ``M`` (CRBA) and ``c`` (``nonLinearEffects`` with zero
gravity) in its own coordinates (base twist in the LOCAL base frame), where the equations
of motion ``M a + c = [tau_b; tau_P; tau_A]`` hold exactly.  The exact elimination is the
same in any coordinates; the paper's pseudo-inverse elimination is not, so it is applied
in the paper's own coordinates (inertial base rates, :func:`paper_coordinates`).  The
results are reported in the paper's frames:

- base accelerations ``thetaddot_b`` are INERTIAL: ``R6 a_b + [R_0 (omega_l x v_l); 0]``
  with ``R6 = blockdiag(R_0, R_0)`` (the second term turns Pinocchio's spatial base
  acceleration into the classical acceleration of the base origin, which is C_0 for SSRMS);
- end-effector accelerations are the classical acceleration of the ``ee`` origin and the
  angular acceleration, in inertial axes (``LOCAL_WORLD_ALIGNED``).

Joint rows (passive, active) need no change.  All matrix blocks are for the
:class:`~fsjf.coupling.partition.Partition` given, with rows/columns in its sorted joint order.

Two forms (DESIGN.md):

- ``form="exact"`` (default): eq 56, the true elimination of base and passive
  accelerations; ``M_ptau``/``M_btau`` are then the passive/base rows, active columns of
  ``M^-1``, and ``M_etau`` is ``J_ee`` times the active columns of ``M^-1``.  These agree
  with ``pin.aba`` to machine precision.
- ``form="paper"``: eqs 49 and 52 as printed (pseudo-inverse elimination), and eqs 60 and
  63 built on them and on the paper's first-order ``J_eA``.  Eq 48 equates the true base
  acceleration with a minimum-norm solution, so these differ from physics unless the
  base is very heavy; with one passive joint eq 52 gives a rank-1 ``M_bA``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from fsjf.coupling.first_order import paper_ee_jacobian_and_rate  # first-order J_eA, eq 16
from fsjf.coupling.forms import check_form
from fsjf.coupling.labels import Labelled
from fsjf.coupling.partition import BASE_INDICES, Partition
from fsjf.coupling.terms import StateTerms, _base_drift_world, _bias_forces, _mass_matrix
from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import Robot
from fsjf.robot.state import base_rotation, base_twist_world_from_local, check_state
from fsjf.validation import as_finite_array


@dataclass(frozen=True)
class SecondOrderCoupling(Labelled):
    """The coupling matrices of Section 4.2 at one state, in one form.

    Accelerations are in the paper's frames (module docstring): base rows inertial,
    ``ee`` rows inertial axes.  Shapes: p passive, a active joints.

    Attributes:
        form: ``"exact"`` or ``"paper"``.
        M_PA, C_PA: (p, a), (p,): thetaddot_P = M_PA thetaddot_A + C_PA (eq 49 / 56).
        M_bA, C_bA: (6, a), (6,): thetaddot_b = M_bA thetaddot_A + C_bA (eq 52 / 56).
        M_tauA, C_tauA: (a, a), (a,): tau_A = M_tauA thetaddot_A + C_tauA (eqs 57-59).
        M_ptau, C_ptau: (p, a), (p,): thetaddot_P = M_ptau tau_A + C_ptau (eq 60).
        M_btau, C_btau: (6, a), (6,): thetaddot_b = M_btau tau_A + C_btau (eq 60).
        M_etau, C_etau: (6, a), (6,): [vdot_e; omegadot_e] = M_etau tau_A + C_etau (eq 63).
        partition: the failure set; ``rows(name)``/``cols(name)`` give the joint numbers
            (or base/ee axis names) of each quantity's rows and columns
            (:mod:`fsjf.coupling.labels`), e.g. ``rows("M_PA")`` are the passive joints.
        q, v: (nq,), (nv,) the state they were computed at (read-only).
    """

    form: str
    M_PA: np.ndarray
    C_PA: np.ndarray
    M_bA: np.ndarray
    C_bA: np.ndarray
    M_tauA: np.ndarray
    C_tauA: np.ndarray
    M_ptau: np.ndarray
    C_ptau: np.ndarray
    M_btau: np.ndarray
    C_btau: np.ndarray
    M_etau: np.ndarray
    C_etau: np.ndarray
    partition: Partition | None = None
    q: np.ndarray | None = field(default=None, repr=False)
    v: np.ndarray | None = field(default=None, repr=False)

    @property
    def M_bP(self) -> np.ndarray:
        """(6 + p, a) [M_bA; M_PA] (eq 75)."""
        return np.vstack([self.M_bA, self.M_PA])

    @property
    def C_bP(self) -> np.ndarray:
        """(6 + p,) [C_bA; C_PA] (eq 77)."""
        return np.concatenate([self.C_bA, self.C_PA])

    @property
    def M_ttau(self) -> np.ndarray:
        """(12 + p, a) [M_btau; M_ptau; M_etau] (eq 76)."""
        return np.vstack([self.M_btau, self.M_ptau, self.M_etau])

    @property
    def C_ttau(self) -> np.ndarray:
        """(12 + p,) [C_btau; C_ptau; C_etau] (eq 77)."""
        return np.concatenate([self.C_btau, self.C_ptau, self.C_etau])


def _paper_eliminations(blocks, bias) -> tuple[np.ndarray, ...]:
    """Eqs 49 and 52 as printed, in Pinocchio's coordinates: (M_PA, C_PA, M_bA_l, C_bA_l)."""
    pinv = np.linalg.pinv
    inv_bb = np.linalg.inv(blocks.bb)
    inv_pp = np.linalg.inv(blocks.PP)
    pinv_pb = pinv(blocks.Pb)  # M_mbP^+ (6, p)
    d = pinv(pinv_pb @ blocks.PP - inv_bb @ blocks.bP)  # (p, 6)
    m_pa = d @ (inv_bb @ blocks.bA - pinv_pb @ blocks.PA)
    c_pa = d @ (inv_bb @ bias.b - pinv_pb @ bias.P)
    pinv_bp = pinv(blocks.bP)  # M_bmP^+ (p, 6)
    e = pinv(inv_pp @ blocks.Pb - pinv_bp @ blocks.bb)  # (6, p)
    m_ba = e @ (pinv_bp @ blocks.bA - inv_pp @ blocks.PA)
    c_ba = e @ (pinv_bp @ bias.b - inv_pp @ bias.P)
    return m_pa, c_pa, m_ba, c_ba


@dataclass(frozen=True)
class ActiveElimination:
    """Eqs 49/52 (or 56) and 57-59 at one state: what a controller needs, nothing more.

    Attributes (p passive, a active; base rows in Pinocchio's LOCAL frame, spatial):
        M_PA, C_PA: (p, a), (p,).
        M_bA_local, C_bA_local: (6, a), (6,).
        M_tauA, C_tauA: (a, a), (a,) (eq 58 is exact in both forms).
    """

    M_PA: np.ndarray
    C_PA: np.ndarray
    M_bA_local: np.ndarray
    C_bA_local: np.ndarray
    M_tauA: np.ndarray
    C_tauA: np.ndarray


def paper_coordinates(q, v, m: np.ndarray, c: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """M and c in the paper's coordinates, base rates INERTIAL: ``(T M T^T, T (c - M[:, :3] (omega_l x v_l)))``.

    With ``T = blockdiag(R_0, R_0, E)``, Pinocchio's ``v_l = T^T v_w``; differentiating,
    ``a_l = T^T a_w - [omega_l x v_l; 0; 0]``, so ``M a_l + c = tau`` becomes
    ``(T M T^T) a_w + T (c - M[:, :3] (omega_l x v_l)) = T tau``, in which ``a_w``'s base
    part is the paper's thetaddot_b (the classical acceleration of the base origin).
    """
    rot = base_rotation(q)
    t = np.eye(len(c))
    t[:3, :3] = rot
    t[3:6, 3:6] = rot
    v = np.asarray(v, float)
    return t @ m @ t.T, t @ (c - m[:, :3] @ np.cross(v[3:6], v[:3]))


def _eliminate(
    partition: Partition, m: np.ndarray, c: np.ndarray, form: str, q=None, v=None
) -> ActiveElimination:
    """Eq 56 (exact) or eqs 49/52 (paper), and eqs 57-59.  The paper form is applied in the
    paper's own coordinates (:func:`paper_coordinates`, needs ``q`` and ``v``): its
    pseudo-inverse elimination is not invariant under the change of base coordinates,
    so its C terms depend on where it is applied.  Base rows are returned in Pinocchio's
    local spatial form either way."""
    bp = partition.base_passive_indices
    act = partition.active_indices
    # Eq 56 (exact): [a_b; a_P] = -M_bP,bP^-1 (M_bP,A a_A + c_bP), local coordinates.
    solve_bp = np.linalg.solve(m[np.ix_(bp, bp)], np.column_stack([m[np.ix_(bp, act)], c[bp]]))
    exact_m_bp = -solve_bp[:, :-1]
    exact_c_bp = -solve_bp[:, -1]
    # Eqs 58-59: tau_A = M_tauA a_A + C_tauA.
    m_tau = m[np.ix_(act, act)] + m[np.ix_(act, bp)] @ exact_m_bp
    c_tau = c[act] + m[np.ix_(act, bp)] @ exact_c_bp
    if form == "exact":
        return ActiveElimination(exact_m_bp[6:], exact_c_bp[6:], exact_m_bp[:6], exact_c_bp[:6], m_tau, c_tau)
    m_w, c_w = paper_coordinates(q, v, m, c)
    m_pa, c_pa, m_ba_w, c_ba_w = _paper_eliminations(partition.split_mass(m_w), partition.split_bias(c_w))
    rot6_t = base_twist_world_from_local(q).T  # inertial thetaddot_b -> local spatial a_b
    m_ba = rot6_t @ m_ba_w
    c_ba = rot6_t @ (c_ba_w - _base_drift_world(q, v))
    return ActiveElimination(m_pa, c_pa, m_ba, c_ba, m_tau, c_tau)


def active_elimination(robot: Robot, partition: Partition, q, v, form: str = "exact") -> ActiveElimination:
    """The passive/base elimination and eqs 57-59 at (q (nq,), v (nv,)), without the rest
    of :func:`second_order_coupling` (no ee terms, no frame change): for controllers."""
    check_form(form)
    partition.check_robot(robot)
    q, v = check_state(robot, q, v)
    return _eliminate(partition, _mass_matrix(robot, q), _bias_forces(robot, q, v), form, q, v)


def second_order_coupling(
    robot: Robot, partition: Partition, q, v=None, form: str = "exact", *, terms: StateTerms | None = None
) -> SecondOrderCoupling:
    """All second-order coupling matrices at state (q (nq,), v (nv,)) for ``partition``.

    Args:
        robot, partition: the robot and its failure set.
        q: (nq,) configuration (free-flyer layout).
        v: (nv,) velocity (base twist in the LOCAL base frame) [m/s, rad/s]; the M
            matrices do not depend on it, the C terms do.  ``None``: at rest (zero v).
        form: ``"exact"`` (default) or ``"paper"``; see the module docstring for frames.
        terms: the state's :class:`~fsjf.coupling.terms.StateTerms` (computed with a
            velocity) to reuse instead of recomputing M, c and the ee Jacobian.

    Returns:
        :class:`SecondOrderCoupling`: M_PA (p, a), M_bA (6, a), M_tauA (a, a), M_ptau,
        M_btau, M_etau and their C terms; ``rows(name)``/``cols(name)`` name their axes.

    Raises :class:`InvalidArgumentError` on a bad ``form`` and
    :class:`~fsjf.errors.PartitionError` when the partition does not fit the robot.
    """
    check_form(form)
    partition.check_robot(robot)
    if terms is None:
        terms = StateTerms.compute(robot, q, np.zeros(robot.nv) if v is None else v)
    else:
        terms.check_for(robot, q, needs_velocity=True)
        if v is not None and not np.array_equal(np.asarray(v, dtype=float), terms.v):
            raise InvalidArgumentError(
                "terms", "<terms at another velocity>", "StateTerms computed at this v"
            )
    q, v, m, c = terms.q, terms.v, terms.M, terms.c
    act = partition.active_indices
    p = len(partition.passive)
    elim = _eliminate(partition, m, c, form, q, v)
    m_pa, c_pa, m_tau, c_tau = elim.M_PA, elim.C_PA, elim.M_tauA, elim.C_tauA
    rot6 = base_twist_world_from_local(q)
    m_ba = rot6 @ elim.M_bA_local
    c_ba = rot6 @ elim.C_bA_local + _base_drift_world(q, v)

    # Eq 60: the tau_A maps.  With the exact M_PA these equal the rows of M^-1.
    inv_tau = np.linalg.inv(m_tau)
    m_ptau = m_pa @ inv_tau
    c_ptau = c_pa - m_ptau @ c_tau
    m_btau = m_ba @ inv_tau
    c_btau = c_ba - m_btau @ c_tau

    if form == "exact":
        jac = terms.J_ee
        m_inv_cols = np.linalg.solve(m, np.eye(robot.nv)[:, act])  # active columns of M^-1
        m_etau = jac @ m_inv_cols
        c_etau = terms.ee_drift - jac @ np.linalg.solve(m, c)
    else:
        j_ea, j_ea_dot_rate = paper_ee_jacobian_and_rate(robot, partition, q, v, terms=terms)
        m_etau = j_ea @ inv_tau
        c_etau = j_ea_dot_rate - m_etau @ c_tau

    assert m_pa.shape == (p, len(act))
    return SecondOrderCoupling(
        form=form,
        M_PA=m_pa,
        C_PA=c_pa,
        M_bA=m_ba,
        C_bA=c_ba,
        M_tauA=m_tau,
        C_tauA=c_tau,
        M_ptau=m_ptau,
        C_ptau=c_ptau,
        M_btau=m_btau,
        C_btau=c_btau,
        M_etau=m_etau,
        C_etau=c_etau,
        partition=partition,
        q=q,
        v=v,
    )


def base_passive_acceleration(robot: Robot, partition: Partition, q, v, active_acceleration) -> np.ndarray:
    """(nv,) Pinocchio acceleration ``a`` when the active joints accelerate as given.

    Eq 56 (exact): base and passive accelerations follow from ``tau_b = 0`` and
    ``tau_P = 0``; ``a`` is in Pinocchio's coordinates (local base frame), ready for
    ``pin.integrate``-style use.  ``active_acceleration`` is (a,) [rad/s^2].
    """
    partition.check_robot(robot)
    q, v = check_state(robot, q, v)
    act = partition.active_indices
    acc_a = as_finite_array("active_acceleration", active_acceleration, (len(act),))
    m = _mass_matrix(robot, q)
    c = _bias_forces(robot, q, v)
    bp = partition.base_passive_indices
    a = np.zeros(robot.nv)
    a[act] = acc_a
    a[bp] = -np.linalg.solve(m[np.ix_(bp, bp)], m[np.ix_(bp, act)] @ acc_a + c[bp])
    return a


class MotionDrivenAcceleration:
    """Eq 56 as a fast callable for integrators: ``(q, v, active_acceleration) -> a (nv,)``.

    The same result as :func:`base_passive_acceleration`, with the index grids built once
    and no input validation per call (the caller validates its initial state and the
    prescribed motion).  Uses ``robot.data`` as workspace.
    """

    def __init__(self, robot: Robot, partition: Partition):
        partition.check_robot(robot)
        self.model, self.data = robot.model, robot.data
        self.nv = robot.nv
        self.active = partition.active_indices
        bp = partition.base_passive_indices
        self.bp = bp
        self.grid_bpbp = np.ix_(bp, bp)
        self.grid_bpa = np.ix_(bp, self.active)
        self.lower = np.tril_indices(robot.nv, -1)

    def __call__(self, q: np.ndarray, v: np.ndarray, active_acceleration: np.ndarray) -> np.ndarray:
        m = pin.crba(self.model, self.data, q)
        m[self.lower] = m.T[self.lower]  # CRBA fills the upper triangle only
        c = pin.nonLinearEffects(self.model, self.data, q, v)
        a = np.zeros(self.nv)
        a[self.active] = active_acceleration
        a[self.bp] = -np.linalg.solve(m[self.grid_bpbp], m[self.grid_bpa] @ active_acceleration + c[self.bp])
        return a


@dataclass(frozen=True)
class TorqueMapTerms:
    """Eqs 57-60 and 63 at one state, exact form, in the paper's frames (module docstring).

    Attributes (a active, p passive): M_tauA (a, a), C_tauA (a,); M_ptau (p, a), C_ptau (p,);
    M_btau (6, a), C_btau (6,) (base rows inertial: linear then angular); M_etau (6, a),
    C_etau (6,) (ee classical linear and angular acceleration, inertial axes); J_ee (6, nv)
    (``LOCAL_WORLD_ALIGNED``); ee_rotation (3, 3), ee_position (3,) inertial.
    """

    M_tauA: np.ndarray
    C_tauA: np.ndarray
    M_ptau: np.ndarray
    C_ptau: np.ndarray
    M_btau: np.ndarray
    C_btau: np.ndarray
    M_etau: np.ndarray
    C_etau: np.ndarray
    J_ee: np.ndarray
    ee_rotation: np.ndarray
    ee_position: np.ndarray


class TorqueMaps:
    """The exact ``tau_A`` maps of :func:`second_order_coupling` as a fast callable for
    controllers: ``(q, v) -> TorqueMapTerms``, with one ``M^-1`` (the exact M_ptau, M_btau
    are the passive and base rows, active columns of ``M^-1``; ``M_tauA`` is the inverse of
    its active block, eq 58) and no input validation per call.  Uses ``robot.data``."""

    def __init__(self, robot: Robot, partition: Partition):
        partition.check_robot(robot)
        self.model, self.data, self.frame = robot.model, robot.data, robot.ee_frame_id
        self.active = partition.active_indices
        self.passive = partition.passive_indices
        self.grid_aa = np.ix_(self.active, self.active)
        self.eye = np.eye(robot.nv)
        self.zero = np.zeros(robot.nv)

    def __call__(self, q: np.ndarray, v: np.ndarray) -> TorqueMapTerms:
        model, data, act = self.model, self.data, self.active
        m = pin.crba(model, data, q)
        m = np.triu(m) + np.triu(m, 1).T
        c = pin.nonLinearEffects(model, data, q, v)
        m_inv = np.linalg.solve(m, self.eye)
        m_inv_c = m_inv @ c
        jac = pin.computeFrameJacobian(model, data, q, self.frame, pin.LOCAL_WORLD_ALIGNED)
        pin.forwardKinematics(model, data, q, v, self.zero)
        pose = pin.updateFramePlacement(model, data, self.frame)
        drift = pin.getFrameClassicalAcceleration(model, data, self.frame, pin.LOCAL_WORLD_ALIGNED).vector
        m_tau = np.linalg.inv(m_inv[self.grid_aa])
        rot6 = base_twist_world_from_local(q)
        return TorqueMapTerms(
            M_tauA=m_tau,
            C_tauA=m_tau @ m_inv_c[act],
            M_ptau=m_inv[np.ix_(self.passive, act)],
            C_ptau=-m_inv_c[self.passive],
            M_btau=rot6 @ m_inv[:6, act],
            C_btau=-(rot6 @ m_inv_c[:6]) + _base_drift_world(q, v),
            M_etau=jac @ m_inv[:, act],
            C_etau=drift - jac @ m_inv_c,
            J_ee=jac,
            ee_rotation=pose.rotation.copy(),
            ee_position=pose.translation.copy(),
        )


__all__ = [
    "BASE_INDICES",
    "ActiveElimination",
    "MotionDrivenAcceleration",
    "SecondOrderCoupling",
    "TorqueMapTerms",
    "TorqueMaps",
    "active_elimination",
    "base_passive_acceleration",
    "second_order_coupling",
]
