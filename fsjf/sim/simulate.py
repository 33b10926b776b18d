"""Forward dynamics of the free-floating arm with zero base wrench and zero passive torques.

State and frames (DESIGN.md): Pinocchio's free-flyer layout, ``q = [r_0 (3) inertial
frame [m], quaternion x y z w (4), joint angles [rad]]`` and ``v = [v_0, omega_0 (LOCAL
base frame) [m/s, rad/s], joint rates [rad/s]]``.  Gravity is zero in every model.

Two modes:

- **torque-driven** (:func:`simulate_torque`): the active joints get ``tau_A(t, q, v)``;
  the base and the passive joints get zero; ``a = pin.aba(q, v, tau)``.
- **motion-driven** (:func:`simulate_motion`): the active joints follow a prescribed
  ``theta_A(t)``; base and passive accelerations come from eq 56 (exact form,
  :class:`fsjf.coupling.second_order.MotionDrivenAcceleration`), and the torques that motion needs
  come from ``pin.rnea`` (eq 57).  The active entries of the state are integrated too
  (their rates are the prescribed rates), but every right-hand side evaluation, every
  output sample and :meth:`SimulationResult.state_at` use the *prescribed* values;
  the largest difference between integrated and prescribed values is recorded in
  ``metadata["active_consistency"]`` as a check of the integration.

Integration: :func:`scipy.integrate.solve_ivp` (DOP853 by default) on
``y = [q (nq), v (nv)]`` with the exact kinematic relation ``qdot``
(:func:`configuration_rate`): ``rdot_0 = R_0 v_0``, ``quatdot = 1/2 quat (x) [omega_0, 0]``,
joint angle rates = joint rates.  The quaternion is integrated in R^4 and normalized
wherever it is used: on entry to every right-hand side evaluation and in every output
sample (so ``result.q[:, 3:7]`` has unit norm).  The flow of ``quatdot`` preserves the
norm, so the renormalization only removes the integrator's error.  The dense output is
kept: :meth:`SimulationResult.state_at` gives normalized ``(q, v)`` at any time in the span.

The pieces live in their own modules and are re-exported here: the state kinematics in
:mod:`fsjf.robot.free_flyer`, the argument checks in :mod:`fsjf.sim.setup`, the result
and its ``.npz`` files (:func:`save_result`, :func:`load_result`) in :mod:`fsjf.sim.results`,
and the momentum / energy / torque monitors (:func:`monitor`) in :mod:`fsjf.sim.monitors`.

Not thread-safe: the right-hand side uses ``robot.data`` as workspace.
"""

from __future__ import annotations

import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from fsjf.coupling.partition import Partition
from fsjf.coupling.second_order import MotionDrivenAcceleration
from fsjf.errors import InvalidArgumentError
from fsjf.robot.free_flyer import configuration_rate, normalize_configuration, state_rate
from fsjf.robot.model import Robot
from fsjf.sim.budget import BUDGET_STATUS, GUARD_STATUS, IntegrationWatch, ProgressHook, StateGuard
from fsjf.sim.monitors import monitor
from fsjf.sim.results import RESULT_KEYS, NoDenseOutputError, SimulationResult, load_result, save_result
from fsjf.sim.setup import (
    METHODS,
    MODES,
    SimulationSetup,
    active_torques,
    check_callable,
    check_vector,
    quiet_solve_ivp,
)
from fsjf.validation import as_finite_array

#: ``tau_active(t, q, v) -> (a,)`` active joint torques [N m].
TorqueFunction = Callable[[float, np.ndarray, np.ndarray], Any]
#: ``disturbance(t, q, v) -> (nv,)`` generalized force [N, N m] added to the controls.
DisturbanceFunction = Callable[[float, np.ndarray, np.ndarray], Any]
#: ``theta_A(t) -> (position (a,) [rad], velocity (a,) [rad/s], acceleration (a,) [rad/s^2])``.
MotionFunction = Callable[[float], tuple[Any, Any, Any]]


def _integrate(rhs, setup: SimulationSetup, watch: IntegrationWatch):
    """solve_ivp on ``y = [q0, v0]`` over the span, with dense output, watched by ``watch``.

    When the very first step fails (the right-hand side overflowed at t0, e.g. a controller
    built on an unusable model), solve_ivp returns no sample at all (``y`` an empty list); the
    run then keeps its initial state as its one sample, with solve_ivp's failed status and
    message, so that the failure is a result and not a crash (:func:`quiet_solve_ivp`)."""
    y0 = np.concatenate([setup.q0, setup.v0])
    sol = quiet_solve_ivp(
        rhs,
        (setup.t0, setup.t1),
        y0,
        method=setup.method,
        t_eval=setup.t_eval,
        dense_output=True,
        rtol=setup.options["rtol"],
        atol=setup.options["atol"],
        max_step=setup.options["max_step"],
        events=watch.events(),
    )
    if not isinstance(sol.y, np.ndarray) or sol.y.size == 0:
        sol.t, sol.y = np.array([setup.t0]), y0[:, None]
        sol.status = -1 if sol.status == 0 else sol.status
    return sol


def _result(
    setup: SimulationSetup, watch: IntegrationWatch, mode: str, sol, qs, vs, taus, dense, **extra
) -> SimulationResult:
    """Package the samples of ``sol``; ``extra`` entries are added to the metadata after ``nfev``."""
    meta = setup.metadata(mode)
    meta["nfev"] = int(sol.nfev)
    meta["max_wall_s"] = watch.max_wall_s
    meta.update(extra)
    return SimulationResult(
        t=np.asarray(sol.t, float).copy(),
        q=qs,
        v=vs,
        tau=taus,
        status=watch.status if watch.expired else int(sol.status),
        message=watch.message() if watch.expired else str(sol.message),
        metadata=meta,
        wall_s=time.perf_counter() - setup.start,
        dense=dense if sol.sol is not None else None,
        # torque mode applies what it commands; motion mode commands no torque
        tau_cmd=taus.copy() if mode == "torque" else None,
    )


def simulate_torque(
    robot: Robot,
    partition: Partition,
    q0: Any,
    v0: Any,
    t_span: Any,
    tau_active: TorqueFunction,
    *,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    method: str = "DOP853",
    t_eval: Any = None,
    max_step: float = np.inf,
    scenario: str | None = None,
    max_wall_s: float | None = None,
    progress: ProgressHook | None = None,
    disturbance: DisturbanceFunction | None = None,
    stop: StateGuard | None = None,
) -> SimulationResult:
    """Torque-driven forward dynamics: tau_A on the active joints, zero elsewhere.

    Args:
        robot: the free-floating arm (gravity zero): a :class:`Robot`, a robot name or a
            URDF path.
        partition: a :class:`Partition` (passive / active / locked joints; must fit
            ``robot``), or the passive joint numbers (an int or a list; every other healthy
            joint is active).
        q0: (nq,) initial configuration (the quaternion is normalized).
        v0: (nv,) initial velocity, base twist in the LOCAL base frame.
        t_span: (t0, t1) [s], t1 > t0.
        tau_active: ``tau_active(t [s], q (nq,), v (nv,))`` returning the active torques
            [N m], either as a ``{joint number (1-based): torque}`` mapping (active joints
            left out get 0; a passive, locked or unknown joint is a
            :class:`~fsjf.errors.JointNumberError`) or as an (a,) array in the partition's
            active order ``partition.active`` (so with joint 1 passive, index 0 is joint 2).
            ``q`` has a unit quaternion.
        rtol, atol: solve_ivp tolerances (atol applies to every state component, SI).
            The momentum drift scales with them: for SSRMS with a 100 kg base and tens
            of N m for 40 s it is about 1e4 x tol (8e-7 at 1e-10, 8e-10 at 1e-13), so a
            1e-8 conservation budget needs about 1e-13.
        method: a solve_ivp method (default DOP853).
        t_eval: (N,) output times within t_span, or ``None`` for the solver's steps.
        max_step: largest step [s].
        scenario: a name stored in the metadata.
        max_wall_s: wall-time budget [s] of the integration, checked after every step
            (:mod:`fsjf.sim.budget`); past it the integration stops cleanly and the
            partial result has ``status == BUDGET_STATUS`` (-2, so ``success`` is False)
            and a message saying so.  ``None`` (default): unbounded, and results
            bit-identical to a run without the option.
        progress: ``progress(t)`` with the simulated time [s] after every step, or ``None``.
        disturbance: optional ``disturbance(t, q, v) -> (nv,)`` generalized force on every
            coordinate (base rows: a wrench in the LOCAL base frame at the base origin [N,
            N m]; joint rows [N m]), e.g. :mod:`fsjf.sim.disturbance`; it is added to the
            controls in ``pin.aba``'s tau and not recorded in ``tau``.  ``None`` (default):
            no disturbance, the same computation as without the argument.
        stop: optional state guard ``stop(t, q, v) -> reason or None``, asked after every
            step (:mod:`fsjf.sim.budget`; ``q`` as integrated, quaternion not normalized);
            a reason stops the run there with ``status == GUARD_STATUS`` (-3) and the reason
            in the message.  Deterministic, unlike the wall-time budget.

    Returns:
        A :class:`SimulationResult`; ``tau`` (the controls) is zero on the base and passive
        rows; ``metadata["disturbance"]`` is ``True`` when a disturbance acted (absent otherwise).

    Raises:
        TimeSpanError, NonFiniteError, ShapeError, InvalidArgumentError, PartitionError on
        bad inputs; ShapeError / NonFiniteError / JointNumberError naming ``tau_active``
        when the callback returns a bad value.

    Example::

        result = simulate_torque("ssrms", [1], q0, np.zeros(13), (0.0, 10.0), lambda t, q, v: {2: 1.0})
    """
    setup = SimulationSetup.check(
        robot, partition, q0, v0, t_span, rtol, atol, method, t_eval, max_step, scenario
    )
    robot, partition = setup.robot, setup.partition
    check_callable(
        "tau_active", tau_active, "a callable tau_active(t, q, v) -> (a,) or {joint number: torque}"
    )
    watch = IntegrationWatch(max_wall_s, progress, stop, robot.nq)
    if disturbance is not None:
        check_callable("disturbance", disturbance, "a callable disturbance(t, q, v) -> (nv,)")
    model, data = robot.model, robot.data
    nq, nv = robot.nq, robot.nv
    act = partition.active_indices

    def torques(t, q, v):
        tau_a = active_torques(robot, partition, f"tau_active(t={t:.6g})", tau_active(t, q.copy(), v.copy()))
        tau = np.zeros(nv)
        tau[act] = tau_a
        return tau

    def rhs(t, y):
        q = normalize_configuration(y[:nq])
        v = y[nq:]
        tau = torques(t, q, v)
        if disturbance is not None:
            tau = tau + check_vector(f"disturbance(t={t:.6g})", disturbance(t, q.copy(), v.copy()), nv)
        return state_rate(q, v, pin.aba(model, data, q, v, tau))

    sol = _integrate(rhs, setup, watch)
    qs = np.array([normalize_configuration(y) for y in sol.y[:nq].T]).reshape(-1, nq)
    vs = sol.y[nq:].T.copy()
    taus = np.array([torques(t, q, v) for t, q, v in zip(sol.t, qs, vs, strict=True)]).reshape(-1, nv)

    def dense(t):
        y = sol.sol(t)
        return normalize_configuration(y[:nq]), y[nq:].copy()

    extra = {} if disturbance is None else {"disturbance": True}
    return _result(setup, watch, "torque", sol, qs, vs, taus, dense, **extra)


def simulate_motion(
    robot: Robot,
    partition: Partition,
    q0: Any,
    v0: Any,
    t_span: Any,
    theta_active: MotionFunction,
    *,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    method: str = "DOP853",
    t_eval: Any = None,
    max_step: float = np.inf,
    scenario: str | None = None,
    consistency_tol: float = 1e-9,
    max_wall_s: float | None = None,
    progress: ProgressHook | None = None,
) -> SimulationResult:
    """Motion-driven forward dynamics: active joints follow ``theta_active``, eq 56 for the rest.

    Args:
        robot, partition, t_span, rtol, atol, method, t_eval, max_step, scenario,
            max_wall_s, progress: as in :func:`simulate_torque`.
        q0: (nq,) initial configuration; its active entries must equal the prescribed
            positions at t0 (within ``consistency_tol``).
        v0: (nv,) initial velocity (LOCAL base twist); its active entries must equal the
            prescribed rates at t0.
        theta_active: ``theta_active(t) -> (pos (a,) [rad], vel (a,) [rad/s], acc (a,)
            [rad/s^2])`` for the active joints, in the partition's active order.
        consistency_tol: allowed mismatch of q0/v0 with the prescribed motion at t0.

    Returns:
        A :class:`SimulationResult`; ``tau`` is ``pin.rnea(q, v, a)``: its active rows
        are the torques tau_A the motion needs (eq 57), its base and passive rows the
        residual (~0).  ``metadata["active_consistency"]`` holds the largest difference
        between the integrated and the prescribed active positions [rad] and rates [rad/s].

    Raises:
        As :func:`simulate_torque`, plus InvalidArgumentError when q0/v0 disagree with
        the prescribed motion at t0.
    """
    setup = SimulationSetup.check(
        robot, partition, q0, v0, t_span, rtol, atol, method, t_eval, max_step, scenario
    )
    robot, partition = setup.robot, setup.partition
    check_callable("theta_active", theta_active, "a callable theta_active(t) -> (pos, vel, acc)")
    watch = IntegrationWatch(max_wall_s, progress)
    q0, v0 = setup.q0, setup.v0
    model, data = robot.model, robot.data
    nq, nv = robot.nq, robot.nv
    act = partition.active_indices
    base_passive_acceleration = MotionDrivenAcceleration(robot, partition)  # eq 56
    act_q = act + 1  # 1-DOF joints: q index = v index + 1 (the quaternion has 4 coordinates)
    n_act = len(act)

    def prescribed(t):
        out = theta_active(t)
        try:
            pos, vel, acc = out
        except (TypeError, ValueError) as exc:
            raise InvalidArgumentError(
                f"theta_active(t={t:.6g})", type(out).__name__, "a (pos, vel, acc) tuple"
            ) from exc
        name = f"theta_active(t={t:.6g})"
        return (
            check_vector(f"{name} position", pos, n_act),
            check_vector(f"{name} velocity", vel, n_act),
            check_vector(f"{name} acceleration", acc, n_act),
        )

    def state(t, y):
        pos, vel, acc = prescribed(t)
        q = normalize_configuration(y[:nq])
        v = np.array(y[nq:], dtype=float)
        q[act_q] = pos
        v[act] = vel
        return q, v, acc

    pos0, vel0, _ = prescribed(setup.t0)
    tol = float(as_finite_array("consistency_tol", consistency_tol, ()))
    mismatch = max(np.max(np.abs(q0[act_q] - pos0)), np.max(np.abs(v0[act] - vel0)))
    if mismatch > tol:
        raise InvalidArgumentError(
            "q0/v0",
            f"<active entries off by {mismatch:.3g}>",
            f"active positions and rates equal to theta_active(t0) within {tol:g}",
        )

    def rhs(t, y):
        q, v, acc = state(t, y)
        return state_rate(q, v, base_passive_acceleration(q, v, acc))

    sol = _integrate(rhs, setup, watch)
    n = len(sol.t)
    qs, vs, taus = np.empty((n, nq)), np.empty((n, nv)), np.empty((n, nv))
    for i, (t, y) in enumerate(zip(sol.t, sol.y.T, strict=True)):
        q, v, acc = state(t, y)
        a = base_passive_acceleration(q, v, acc)
        qs[i], vs[i] = q, v
        taus[i] = pin.rnea(model, data, q, v, a)
    raw_q, raw_v = sol.y[:nq].T, sol.y[nq:].T

    def dense(t):
        q, v, _ = state(t, sol.sol(t))
        return q, v

    consistency = {
        "position_rad": float(np.max(np.abs(raw_q[:, act_q] - qs[:, act_q]))) if n else 0.0,
        "velocity_rad_s": float(np.max(np.abs(raw_v[:, act] - vs[:, act]))) if n else 0.0,
    }
    return _result(setup, watch, "motion", sol, qs, vs, taus, dense, active_consistency=consistency)


__all__ = [
    "BUDGET_STATUS",
    "GUARD_STATUS",
    "METHODS",
    "MODES",
    "RESULT_KEYS",
    "DisturbanceFunction",
    "MotionFunction",
    "NoDenseOutputError",
    "SimulationResult",
    "TorqueFunction",
    "configuration_rate",
    "load_result",
    "monitor",
    "normalize_configuration",
    "save_result",
    "simulate_motion",
    "simulate_torque",
]
