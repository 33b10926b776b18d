"""Sampled-data (sample-and-hold) torque control on the zero-torque physics.

A digital controller measures the state at knot ``t_k``, computes the active torques
``tau_A = control(k, q_k, v_k)`` and holds them until ``t_{k+1}``.  :func:`simulate_sampled`
integrates exactly that: one ``solve_ivp`` segment per knot interval with the held torque
(so the torque steps fall on segment boundaries, never inside an integrator step), with
the conventions of :func:`fsjf.sim.simulate.simulate_torque`: ``a = pin.aba(q, v, tau)``,
``tau`` zero on the base and passive rows, DOP853 by default, the quaternion integrated in
R^4 and normalized wherever it is used.

State and frames (DESIGN.md): ``q = [r_0 (3) inertial [m], quaternion x y z w (4), joint
angles [rad]]``, ``v = [v_0, omega_0 (LOCAL base frame), joint rates]``.

Not thread-safe: the right-hand side uses ``robot.data`` as workspace.
"""

from __future__ import annotations

import bisect
import time
from collections.abc import Callable
from typing import Any

import numpy as np
import pinocchio as pin

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.robot.free_flyer import normalize_configuration, state_rate
from fsjf.robot.model import Robot
from fsjf.sim.budget import GUARD_STATUS, IntegrationWatch
from fsjf.sim.results import SimulationResult
from fsjf.sim.setup import SimulationSetup, check_callable, check_vector, quiet_solve_ivp
from fsjf.validation import as_finite_array

#: ``control(k, q_k, v_k) -> (a,)`` active torques [N m] held over knot interval k.
SampledControl = Callable[[int, np.ndarray, np.ndarray], Any]
#: ``stop(k, q_k, v_k) -> reason or None``: a caller's guard, asked at every knot k >= 1.
SampledGuard = Callable[[int, np.ndarray, np.ndarray], "str | None"]


def check_knot_times(knot_times: Any) -> np.ndarray:
    """(K + 1,) strictly increasing finite knot times [s], K >= 1."""
    knots = as_finite_array("knot_times", knot_times, (-1,))
    if knots.size < 2 or np.any(np.diff(knots) <= 0.0):
        raise InvalidArgumentError(
            "knot_times", f"<array of {knots.size} times>", "at least 2 strictly increasing times [s]"
        )
    return knots.copy()


def simulate_sampled(
    robot: Robot,
    partition: Partition,
    q0: Any,
    v0: Any,
    knot_times: Any,
    control: SampledControl,
    *,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    method: str = "DOP853",
    t_eval: Any = None,
    max_step: float = np.inf,
    scenario: str | None = None,
    max_wall_s: float | None = None,
    stop: SampledGuard | None = None,
) -> SimulationResult:
    """Torque-driven forward dynamics with ``control`` sampled at the knots and held.

    Args:
        robot, partition, q0, v0, rtol, atol, method, max_step, scenario: as in
            :func:`fsjf.sim.simulate.simulate_torque`.
        knot_times: (K + 1,) strictly increasing sample times [s]; the span is
            ``(knot_times[0], knot_times[-1])``.
        control: ``control(k, q_k, v_k) -> (a,)`` active torques [N m] (partition's
            active order) for interval k, from the state at ``knot_times[k]`` (unit
            quaternion).
        t_eval: (N,) output times in the span, or ``None`` for the solver's steps.
        max_wall_s: wall-time budget [s], also inside an interval (:mod:`fsjf.sim.budget`:
            checked after every integrator step, so a stiff interval cannot overrun it);
            past it the run stops with ``status = BUDGET_STATUS`` (-2) and the samples up to
            there.  ``None``: no budget (and the integration is what it was without one).
        stop: ``stop(k, q_k, v_k)`` asked at each knot ``k >= 1`` before its control; a
            reason (str) ends the run there with ``status = GUARD_STATUS`` (-3) and that
            reason in the message (e.g. :func:`fsjf.sim.ocp_execution.execute_ocp`'s
            departure from the plan).  Deterministic, unlike a wall-time budget.

    Returns:
        One continuous :class:`SimulationResult` (dense output over all intervals); a
        sample at time t records the torque held then (interval k covers ``[t_k,
        t_{k+1})``, the last one includes its end): active rows the held ``tau_A``, base
        and passive rows exactly zero.  ``metadata`` adds ``knots`` (K), ``nfev`` and
        ``torque_hold = "sample-and-hold"``.

    Raises:
        As ``simulate_torque``; InvalidArgumentError for bad ``knot_times``; ShapeError /
        NonFiniteError naming ``control`` when it returns a bad value.
    """
    knots = check_knot_times(knot_times)
    setup = SimulationSetup.check(
        robot, partition, q0, v0, (knots[0], knots[-1]), rtol, atol, method, t_eval, max_step, scenario
    )
    check_callable("control", control, "a callable control(k, q, v) -> (a,)")
    budget = None if max_wall_s is None else float(as_finite_array("max_wall_s", max_wall_s, ()))
    if stop is not None:
        check_callable("stop", stop, "a callable stop(k, q, v) -> reason or None")
    watch = IntegrationWatch(budget)
    events = watch.events()
    model, data = robot.model, robot.data
    nq, nv = robot.nq, robot.nv
    act = partition.active_indices
    opts = setup.options
    n_int = knots.size - 1
    y = np.concatenate([setup.q0, setup.v0])
    ts, ys, taus, pieces = [], [], [], []
    nfev, status, message = 0, 0, "The solver successfully reached the end of the integration interval."
    for k in range(n_int):
        q_k, v_k = normalize_configuration(y[:nq]), y[nq:].copy()
        reason = None if stop is None or k == 0 else stop(k, q_k.copy(), v_k.copy())
        if reason is not None:
            status, message = GUARD_STATUS, f"stopped at t = {knots[k]:.6g} s: {reason}"
            break
        tau = np.zeros(nv)
        tau[act] = check_vector(f"control(k={k})", control(k, q_k.copy(), v_k.copy()), act.size)

        def rhs(t, yy, tau=tau):
            q = normalize_configuration(yy[:nq])
            return state_rate(q, yy[nq:], pin.aba(model, data, q, yy[nq:], tau))

        t0, t1 = knots[k], knots[k + 1]
        last = k == n_int - 1
        keep_end = setup.t_eval is None and last
        seg_eval = None
        if setup.t_eval is not None:  # the requested times of [t0, t1), and t1 for the next state
            te = setup.t_eval
            seg_eval = te[(te >= t0) & (te < t1)]
            keep_end = last and te[-1] >= t1
            seg_eval = np.append(seg_eval, t1)
        sol = quiet_solve_ivp(
            rhs, (t0, t1), np.concatenate([q_k, v_k]), method=method, t_eval=seg_eval,
            dense_output=True, rtol=opts["rtol"], atol=opts["atol"], max_step=opts["max_step"],
            events=events,
        )  # fmt: skip
        nfev += int(sol.nfev)
        seg_t, seg_y = np.asarray(sol.t, float), sol.y
        if sol.status == 0 and not keep_end:
            seg_t, seg_y = seg_t[:-1], seg_y[:, :-1]  # t1 belongs to the next interval
        if watch.expired and seg_t.size and seg_t[-1] > watch.stopped_at:
            seg_t, seg_y = seg_t[seg_t <= watch.stopped_at], seg_y[:, seg_t <= watch.stopped_at]
        ts.append(seg_t)
        ys.append(seg_y.T)
        taus.append(np.tile(tau, (seg_t.size, 1)))
        if sol.sol is not None:
            pieces.append((t0, t1, sol.sol))
        if watch.expired:
            status, message = watch.status, watch.message()
            break
        if sol.status != 0:
            status, message = int(sol.status), f"interval {k} [{t0:.6g}, {t1:.6g}] s: {sol.message}"
            break
        y = sol.y[:, -1]
    t_all = np.concatenate(ts) if ts else np.zeros(0)
    y_all = np.vstack(ys) if ys else np.zeros((0, nq + nv))
    qs = np.array([normalize_configuration(row[:nq]) for row in y_all]).reshape(-1, nq)
    vs = y_all[:, nq:].copy()
    starts = [p[0] for p in pieces]

    def dense(t):
        i = max(0, min(bisect.bisect_right(starts, t) - 1, len(pieces) - 1))
        yy = pieces[i][2](t)
        return normalize_configuration(yy[:nq]), yy[nq:].copy()

    applied = np.vstack(taus).reshape(-1, nv) if taus else np.zeros((0, nv))
    meta = setup.metadata("torque")
    meta.update({"nfev": nfev, "knots": n_int, "torque_hold": "sample-and-hold"})
    return SimulationResult(
        t=t_all,
        q=qs,
        v=vs,
        tau=applied,
        status=status,
        message=message,
        metadata=meta,
        wall_s=time.perf_counter() - setup.start,
        dense=dense if pieces else None,
        tau_cmd=applied.copy(),  # every joint it commands is active: commanded = applied
    )


__all__ = ["SampledControl", "SampledGuard", "check_knot_times", "simulate_sampled"]
