"""First-order (kinematic) coupling from momentum conservation: eqs 6-16, 31 and 42.

Frames: the momentum matrix is taken in Pinocchio's coordinates, ``H = M[0:6, :]``
(spatial momentum of the whole system at the base origin, LOCAL base axes, columns in
Pinocchio's v).  The paper's H of eq 9 (momentum about the inertial origin, inertial axes,
inertial base rates) differs from it by an invertible map on the rows and an orthogonal
map on the base columns; ``J_bPA = -H_bP^+ H_A`` is invariant under both (H_bP has full
row rank), so the two give the same matrices once the base rows are rotated to the
inertial frame.  Every matrix returned here has its base rows in the INERTIAL frame
(the paper's thetadot_b = [v_0; omega_0]) and ``ee`` rows in inertial axes.

Forms (DESIGN.md):

- ``form="paper"``: eq 14 with xi = 0, the minimum-norm choice ``J_bPA = -H_bP^+ H_A``.
  That is a choice, not physics: 6 momentum equations for 6 + p unknowns.
- ``form="exact"`` (default): a free-swinging joint obeys tau_P = 0.  Where every
  passive joint is *momentum-conserving* (:mod:`fsjf.coupling.conservation`) and starts at
  rest, its generalized momentum ``M[P, :] v`` stays zero and
  ``[thetadot_b; thetadot_P] = -[H_bP; M_P,bP]^-1 [H_A; M_P,A] thetadot_A`` is exact.
  Where one is not, no first-order relation exists; the result says so
  (``exists=False``) and never falls back to the paper's.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from fsjf.coupling.conservation import CONSERVATION_RTOL, ConservationCheck, conservation_from_terms
from fsjf.coupling.forms import check_form
from fsjf.coupling.labels import Labelled
from fsjf.coupling.partition import Partition
from fsjf.coupling.terms import StateTerms, ee_jacobian, momentum_matrix
from fsjf.errors import InvalidArgumentError, NoExactFirstOrderRelation
from fsjf.robot.model import Robot
from fsjf.robot.state import base_twist_world_from_local, check_state
from fsjf.validation import as_finite_array

TASK_ROWS = ("base_linear", "base_angular", "passive", "ee_linear", "ee_angular")


@dataclass(frozen=True)
class FirstOrderCoupling(Labelled):
    """First-order coupling at one configuration, in one form (see the module docstring).

    Shapes: p passive, a active joints.  Base rows inertial, ``ee`` rows inertial axes.

    Attributes:
        form: ``"paper"`` or ``"exact"``.
        exists: False when ``form="exact"`` and a passive joint is not momentum-conserving;
            every matrix property then raises :class:`NoExactFirstOrderRelation` with
            :attr:`reason` (never a fallback to the paper's relation).
        J_bPA: (6 + p, a) [thetadot_b; thetadot_P] = J_bPA thetadot_A (eq 14 / exact).
        J_eA: (6, a) [v_e; omega_e] = J_eA thetadot_A (eq 16).
        conservation: the momentum-conservation check of the passive joints.
        reason: why the exact relation does not exist ('' when it does).
        partition: the failure set; ``rows(name)``/``cols(name)`` give the joint numbers
            (or base/ee axis names) of each matrix's rows and columns
            (:mod:`fsjf.coupling.labels`), e.g. ``cols("J_PA")`` are the active joints.
        q: (nq,) the configuration they were computed at (read-only).
    """

    form: str
    exists: bool
    bpa: np.ndarray | None = field(default=None, repr=False)
    ea: np.ndarray | None = field(default=None, repr=False)
    conservation: ConservationCheck | None = None
    reason: str = ""
    partition: Partition | None = None
    q: np.ndarray | None = field(default=None, repr=False)

    def _need(self) -> None:
        if not self.exists:
            raise NoExactFirstOrderRelation(self.reason)

    @property
    def J_bPA(self) -> np.ndarray:
        """(6 + p, a) [thetadot_b (inertial); thetadot_P] = J_bPA thetadot_A."""
        self._need()
        return self.bpa

    @property
    def J_eA(self) -> np.ndarray:
        """(6, a) [v_e; omega_e] (inertial axes) = J_eA thetadot_A (eq 16)."""
        self._need()
        return self.ea

    @property
    def J_bA(self) -> np.ndarray:
        """(6, a) thetadot_b = J_bA thetadot_A (eq 15), inertial frame."""
        self._need()
        return self.J_bPA[:6]

    @property
    def J_PA(self) -> np.ndarray:
        """(p, a) thetadot_P = J_PA thetadot_A (eq 15)."""
        self._need()
        return self.J_bPA[6:]

    @property
    def J_t(self) -> np.ndarray:
        """(12 + p, a) [J_bA; J_PA; J_eA] (eq 31)."""
        self._need()
        return np.vstack([self.J_bPA, self.J_eA])

    def task_jacobian(self, rows: Sequence[str]) -> np.ndarray:
        """(f, a) eq 42 from named row groups, in the order given.

        ``rows`` from ``base_linear``, ``base_angular``, ``passive``, ``ee_linear``,
        ``ee_angular`` (e.g. eq 40 is ``["ee_linear", "passive"]``, eq 41 is
        ``["passive", "base_angular"]``).
        """
        self._need()
        groups = {
            "base_linear": self.J_bPA[0:3],
            "base_angular": self.J_bPA[3:6],
            "passive": self.J_bPA[6:],
            "ee_linear": self.J_eA[0:3],
            "ee_angular": self.J_eA[3:6],
        }
        if not rows:
            raise InvalidArgumentError("rows", list(rows), f"a non-empty list from {TASK_ROWS}")
        for name in rows:
            if name not in groups:
                raise InvalidArgumentError("rows", name, f"one of {', '.join(TASK_ROWS)}")
        return np.vstack([groups[name] for name in rows])


def _to_inertial_rows(q, j_bpa_local: np.ndarray) -> np.ndarray:
    out = j_bpa_local.copy()
    out[:6] = base_twist_world_from_local(q) @ j_bpa_local[:6]
    return out


def _ee_from_bpa(jac: np.ndarray, partition: Partition, j_bpa_local: np.ndarray) -> np.ndarray:
    """Eq 16: J_eA = J_bP J_bPA + J_mA, all in Pinocchio's columns (``jac`` (6, nv): the ee Jacobian)."""
    return jac[:, partition.base_passive_indices] @ j_bpa_local + jac[:, partition.active_indices]


def _paper_j_bpa_local(h: np.ndarray, partition: Partition) -> np.ndarray:
    """Eq 14 with xi = 0 from the momentum matrix ``h`` (6, nv), Pinocchio's columns."""
    cols = partition.split_columns(h)
    h_bp = np.hstack([cols.b, cols.P])
    return -np.linalg.pinv(h_bp) @ cols.A


def first_order_coupling(
    robot: Robot,
    partition: Partition,
    q,
    form: str = "exact",
    *,
    rtol: float = CONSERVATION_RTOL,
    terms: StateTerms | None = None,
) -> FirstOrderCoupling:
    """First-order coupling matrices at configuration ``q`` (nq,) for ``partition``.

    Args:
        robot, partition: the robot and its failure set.
        q: (nq,) configuration (free-flyer layout, unit base quaternion).
        form: ``"paper"``: eq 14 with xi = 0.  ``"exact"`` (default): the exact relation
            when every passive joint is momentum-conserving.
        rtol: the conservation threshold (see
            :func:`~fsjf.coupling.conservation.momentum_conservation`).
        terms: the state's :class:`~fsjf.coupling.terms.StateTerms` to reuse (the exact form
            needs ``dM/dq`` of the passive joints in it); by default computed here.

    Returns:
        :class:`FirstOrderCoupling`: J_bPA (6 + p, a) with base rows [m/s, rad/s] per
        [rad/s] in the inertial frame, J_eA (6, a), ...; in the exact form with no exact
        relation, ``exists=False`` and the reason (its matrices then raise).

    Example::

        first = first_order_coupling(robot, Partition.for_robot(robot, passive=1), q)
        first.J_PA, first.cols("J_PA")  # (1, 6) and the active joints (2, ..., 7)
    """
    check_form(form)
    partition.check_robot(robot)
    if terms is None:
        joints = partition.passive if form == "exact" else ()
        terms = StateTerms.compute(robot, q, mass_derivative_joints=joints)
    else:
        terms.check_for(robot, q)
    q = terms.q
    if form == "paper":
        j_local = _paper_j_bpa_local(terms.H, partition)
        return FirstOrderCoupling(
            form, True, _to_inertial_rows(q, j_local), _ee_from_bpa(terms.J_ee, partition, j_local)
        )
    check = conservation_from_terms(terms, partition, rtol)
    if not check.all_conserving:
        bad = [j for j, ok in zip(check.joints, check.conserving, strict=True) if not ok]
        reason = (
            f"passive joint(s) {bad} do not conserve their generalized momentum "
            f"(residual {[float(f'{r:.3g}') for r in check.residual]} >= {rtol:g}): "
            "no exact first-order relation exists; use second-order control or replay "
            "the plan through the zero-torque dynamics"
        )
        return FirstOrderCoupling(form, False, None, None, check, reason, partition, q)
    m = terms.M
    bp, act = partition.base_passive_indices, partition.active_indices
    j_local = -np.linalg.solve(m[np.ix_(bp, bp)], m[np.ix_(bp, act)])
    bpa, ea = _to_inertial_rows(q, j_local), _ee_from_bpa(terms.J_ee, partition, j_local)
    return FirstOrderCoupling(form, True, bpa, ea, check, partition=partition, q=q)


def paper_base_passive_velocity(robot: Robot, partition: Partition, q, active_rates, xi=None) -> np.ndarray:
    """(6 + p,) eq 14: [thetadot_b (inertial); thetadot_P] = J_bPA thetadot_A + (E - H_bP^+ H_bP) xi.

    ``active_rates`` (a,) [rad/s]; ``xi`` (6 + p,) an arbitrary vector in the same
    (inertial) coordinates as the result, default zero.
    """
    partition.check_robot(robot)
    (q, _) = check_state(robot, q)
    rates = as_finite_array("active_rates", active_rates, (len(partition.active),))
    h = momentum_matrix(robot, q)
    j_local = _paper_j_bpa_local(h, partition)
    out = _to_inertial_rows(q, j_local) @ rates
    if xi is not None:
        xi = as_finite_array("xi", xi, (6 + len(partition.passive),))
        bp = partition.base_passive_indices
        h_bp = h[:, bp]
        rot = np.eye(len(bp))
        rot[:6, :6] = base_twist_world_from_local(q)
        projector_local = np.eye(len(bp)) - np.linalg.pinv(h_bp) @ h_bp
        out = out + rot @ projector_local @ rot.T @ xi
    return out


def paper_ee_jacobian_and_rate(
    robot: Robot, partition: Partition, q, v, step: float = 1e-6, *, terms: StateTerms | None = None
):
    """The paper's J_eA (6, a) at q (nq,), and ``Jdot_eA thetadot_A`` (6,) along v (nv,) (eq 62).

    The rate is a central difference of J_eA along ``pin.integrate(q, +-step v)``; its
    error is O(step^2).  Where the active rates are zero the rate is exactly zero and no
    difference is taken.  Used by the paper form of eq 63.  ``terms``: the state's
    :class:`~fsjf.coupling.terms.StateTerms` to reuse for J_eA at q.
    """
    partition.check_robot(robot)
    if terms is None:
        terms = StateTerms.compute(robot, q)
    else:
        terms.check_for(robot, q)
    q = terms.q
    (_, v) = check_state(robot, q, v)

    def j_ea(h: np.ndarray, jac: np.ndarray) -> np.ndarray:
        return _ee_from_bpa(jac, partition, _paper_j_bpa_local(h, partition))

    def j_ea_at(qq: np.ndarray) -> np.ndarray:
        return j_ea(momentum_matrix(robot, qq), ee_jacobian(robot, qq))

    rates = v[partition.active_indices]
    if not np.any(rates):
        return j_ea(terms.H, terms.J_ee), np.zeros(6)
    qp = pin.integrate(robot.model, q, v * step)
    qm = pin.integrate(robot.model, q, -v * step)
    rate = (j_ea_at(qp) - j_ea_at(qm)) @ rates / (2.0 * step)
    return j_ea(terms.H, terms.J_ee), rate
