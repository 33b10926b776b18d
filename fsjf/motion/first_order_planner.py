"""First-order motion planning (Sections 4.1 and 5.1): active rates from task rates.

A task is a list of named row groups of the task Jacobian (eq 42; see
:meth:`fsjf.coupling.first_order.FirstOrderCoupling.task_jacobian`) and a desired task velocity::

    thetadot_A = J_task^+ v_task + (E - J_task^+ J_task) phidot      (eqs 34, 43, 44)

The base and passive rates then follow from the first-order relation of the chosen form
(paper: eq 14 with xi = 0; exact: the momentum-conserving relation), and the whole
configuration is integrated.  This is a *plan*: whether a free-swinging joint really
moves that way is decided by replaying it through the zero-torque dynamics
(:mod:`fsjf.sim.replay`).

Rows and frames: ``base_linear``/``base_angular`` are the base's inertial linear and
angular velocity [m/s, rad/s]; ``passive`` the passive joint rates [rad/s];
``ee_linear``/``ee_angular`` the ``ee`` origin velocity and angular velocity, inertial
axes.  The planned q, v are in Pinocchio's layout (v's base part in the LOCAL frame).

Integration: fixed-step classical RK4 on the configuration manifold, stage increments
applied with ``pin.integrate`` (a Runge-Kutta-Munthe-Kaas scheme without the dexp
correction: 4th order in the joints, 2nd order in the base attitude, whose rates are small).

Near singularities, ``damping`` > 0 replaces ``J^+`` by damped least squares
``J^T (J J^T + damping^2 E)^-1``; the plan records the damping and warns (in
``warnings``) whenever the task index falls below ``index_warning``.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin

from fsjf.coupling.first_order import first_order_coupling
from fsjf.coupling.forms import check_form
from fsjf.coupling.indices import manipulability
from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.joint_range import limit_weights
from fsjf.robot.model import Robot
from fsjf.robot.state import base_twist_world_from_local, check_state
from fsjf.validation import as_finite_array

#: Relative cut-off of the task pseudo-inverse: smaller singular values count as zero.
PINV_RCOND = 1e-10

TaskVelocity = Callable[[float, np.ndarray], np.ndarray]


@dataclass(frozen=True)
class Plan:
    """A first-order plan sampled on a uniform grid.

    Attributes:
        t: (N,) times [s].
        q: (N, nq) planned configurations (Pinocchio layout).
        v: (N, nv) planned velocities (Pinocchio layout, base twist local).
        active_rates: (N, a) thetadot_A [rad/s] commanded at each sample.
        task_index: (N,) manipulability of the task Jacobian at each sample.
        form: ``"paper"`` or ``"exact"`` first-order relation.
        rows: the task rows.
        damping: the damped-least-squares factor used (0 = plain pseudo-inverse).
        warnings: human-readable warnings (low task index, ...), never silenced.
        limit_weighting: whether the active rates are the joint-limit weighted least-norm
            solution (:mod:`fsjf.motion.joint_range`) rather than the plain one.
    """

    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    active_rates: np.ndarray
    task_index: np.ndarray
    form: str
    rows: tuple[str, ...]
    damping: float = 0.0
    warnings: list[str] = field(default_factory=list)
    limit_weighting: bool = False


def solve_task(
    jacobian: np.ndarray,
    task_velocity: np.ndarray,
    damping: float = 0.0,
    null_velocity: np.ndarray | None = None,
    weights: np.ndarray | None = None,
) -> np.ndarray:
    """(a,) thetadot_A from eq 44: ``J^+ v (+ (E - J^+ J) phidot)``; damped when ``damping`` > 0.

    ``J^+`` treats singular values below :data:`PINV_RCOND` times the largest as zero: a
    task row that the physics makes identically zero (e.g. the base rotation about an
    axis through C_0 of a momentum-conserving joint) then asks for nothing instead of
    amplifying rounding noise.

    ``weights`` (a,) > 0: the weighted least-norm inverse ``W^-1 J^T (J W^-1 J^T + damping^2
    E)^-1`` instead, with ``W = diag(weights)`` (it minimizes ``thetadot^T W thetadot`` among
    the solutions; :func:`fsjf.motion.joint_range.limit_weights` makes W).  Computed as the
    plain inverse of ``J W^-1/2`` mapped back by ``W^-1/2``, so rank handling is the same.
    """
    j = np.asarray(jacobian, dtype=float)
    scale = None if weights is None else 1.0 / np.sqrt(np.asarray(weights, dtype=float))
    js = j if scale is None else j * scale
    if damping > 0.0:
        inverse = js.T @ np.linalg.inv(js @ js.T + damping**2 * np.eye(js.shape[0]))
    else:  # singular values below 1e-10 sigma_max are rank deficiency, not motion
        inverse = np.linalg.pinv(js, rcond=PINV_RCOND)
    if scale is not None:
        inverse = scale[:, None] * inverse
    rates = inverse @ task_velocity
    if null_velocity is not None:
        rates = rates + (np.eye(j.shape[1]) - inverse @ j) @ null_velocity
    return rates


def velocity_from_active_rates(
    robot: Robot, partition: Partition, q, active_rates, form: str
) -> tuple[np.ndarray, object]:
    """Full Pinocchio v (nv,) implied by ``active_rates`` (a,) under the form's relation.

    Returns ``(v, coupling)``.  Raises :class:`~fsjf.coupling.first_order.NoExactFirstOrderRelation`
    in the exact form when no exact relation exists.
    """
    coupling = first_order_coupling(robot, partition, q, form)
    bp_rates = coupling.J_bPA @ active_rates  # base rows inertial
    v = np.zeros(robot.nv)
    v[:6] = base_twist_world_from_local(q).T @ bp_rates[:6]
    v[partition.passive_indices] = bp_rates[6:]
    v[partition.active_indices] = active_rates
    return v, coupling


def plan_first_order(
    robot: Robot,
    partition: Partition,
    q0,
    rows: Sequence[str],
    task_velocity: TaskVelocity,
    duration_s: float,
    *,
    form: str = "exact",
    steps: int = 1000,
    damping: float = 0.0,
    null_velocity: Callable[[float, np.ndarray], np.ndarray] | None = None,
    index_warning: float = 1e-4,
    limit_weighting: bool = False,
) -> Plan:
    """Integrate a first-order plan from ``q0`` (nq,) over ``[0, duration_s]``.

    ``task_velocity(t, q) -> (f,)`` is the desired task velocity in the frames of ``rows``
    (it may include feedback on the planned state ``q``).  ``null_velocity(t, q) -> (a,)``
    is eq 44's secondary-task rate.  ``steps`` RK4 steps of ``duration_s / steps``.
    ``limit_weighting``: solve for the joint-limit weighted least-norm rates (Chan and Dubey;
    :func:`fsjf.motion.joint_range.limit_weights` from the robot's position limits of the
    active joints) instead of the plain least-norm ones; the task rows are met the same way,
    the redundant motion moves away from the joints near their limits.
    """
    check_form(form)
    partition.check_robot(robot)
    (q0, _) = check_state(robot, q0)
    if not np.isfinite(duration_s) or duration_s <= 0:
        raise InvalidArgumentError("duration_s", duration_s, "a duration > 0 s")
    if isinstance(steps, bool) or not isinstance(steps, (int, np.integer)) or steps < 1:
        raise InvalidArgumentError("steps", steps, "an integer >= 1")
    if not isinstance(damping, (int, float, np.floating)) or not np.isfinite(damping) or damping < 0:
        raise InvalidArgumentError("damping", damping, "a damping factor >= 0")
    if not isinstance(limit_weighting, (bool, np.bool_)):
        raise InvalidArgumentError("limit_weighting", limit_weighting, "True or False")
    rows = tuple(rows)
    active_q = [robot.q_index(j) for j in partition.active]
    ranges = [robot.limits.position_range_rad(j) for j in partition.active]
    lower, upper = np.array([r[0] for r in ranges]), np.array([r[1] for r in ranges])
    dt = duration_s / steps
    t_grid = np.linspace(0.0, duration_s, steps + 1)

    def rates_at(t: float, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        coupling = first_order_coupling(robot, partition, q, form)
        jac = coupling.task_jacobian(rows)
        phidot = None if null_velocity is None else null_velocity(t, q)
        wanted = as_finite_array(f"task_velocity(t={t:.6g})", task_velocity(t, q), (jac.shape[0],))
        if phidot is not None:
            phidot = as_finite_array(f"null_velocity(t={t:.6g})", phidot, (jac.shape[1],))
        weights = limit_weights(q[active_q], lower, upper) if limit_weighting else None
        rates = solve_task(jac, wanted, damping, phidot, weights)
        v, _ = velocity_from_active_rates(robot, partition, q, rates, form)
        return v, rates, manipulability(jac).value

    qs = np.empty((steps + 1, robot.nq))
    vs = np.empty((steps + 1, robot.nv))
    rates_all = np.empty((steps + 1, len(partition.active)))
    index = np.empty(steps + 1)
    q = q0.copy()
    warned = False
    warnings: list[str] = []
    for k, t in enumerate(t_grid):
        v, rates, w = rates_at(t, q)
        qs[k], vs[k], rates_all[k], index[k] = q, v, rates, w
        if w < index_warning and not warned:
            warnings.append(
                f"task index {w:.3g} < {index_warning:g} at t = {t:.3f} s: the task Jacobian "
                f"({', '.join(rows)}) is near-singular" + ("" if damping > 0 else "; consider damping > 0")
            )
            warned = True
        if k == steps:
            break
        k1 = v
        k2 = rates_at(t + dt / 2, pin.integrate(robot.model, q, k1 * dt / 2))[0]
        k3 = rates_at(t + dt / 2, pin.integrate(robot.model, q, k2 * dt / 2))[0]
        k4 = rates_at(t + dt, pin.integrate(robot.model, q, k3 * dt))[0]
        q = pin.integrate(robot.model, q, (k1 + 2 * k2 + 2 * k3 + k4) * dt / 6)
    if index.min() < index_warning:
        warnings.append(f"minimum task index along the plan: {index.min():.3g}")
    return Plan(t_grid, qs, vs, rates_all, index, form, rows, float(damping), warnings, bool(limit_weighting))
