"""Torque-driven forward dynamics whose joints switch mode at events (:func:`simulate_with_events`).

The run is integrated piecewise between events with :func:`scipy.integrate.solve_ivp`
(condition events are solve_ivp event functions, terminal; each segment restarts exactly
at the event time from the state after the event).  The full model is kept throughout, so
q (nq,) and v (nv,) stay in Pinocchio's free-flyer layout and a locked joint shows a
constant angle.  In each segment: active joints get the controller's torque, free joints
and the base zero, locked joints their brake's constraint torque
(:func:`fsjf.sim.brakes.constrained_acceleration`).  At an event:

- to ``free``: no velocity jump; tau = 0 on the joint from then on;
- to ``locked``: the impulsive jump of :func:`fsjf.sim.brakes.lock_jump` (the impulse on the
  braked rows only; momentum conserved; kinetic energy does not rise);
- to ``active``: the controller takes the joint back; no jump.

The torques the controller COMMANDED are recorded beside those applied (``tau_cmd``).  By
default it commands only the joints active now, so the two are equal on those rows.  A
controller that has not yet noticed a failure (``believed_active``) keeps commanding the
joints it believes active: a free joint's command is recorded and not applied (tau = 0), a
locked joint's command is recorded beside its brake torque.  That difference is what fault
detection sees (:mod:`fsjf.diagnosis`).  A digital controller (``control_period_s``) is asked
at the knots ``t0 + k * period`` only and its torques are held until the next knot (the
integration restarts at every knot, so a step never falls inside a solver step).

Several events at one instant are applied in the schedule's order (timed: by time, then
joint; condition events after the timed ones).  Not thread-safe (``robot.data`` is the
workspace).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping
from types import MappingProxyType
from typing import Any

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.coupling.terms import mass_matrix
from fsjf.errors import InvalidArgumentError
from fsjf.robot.free_flyer import normalize_configuration, state_rate
from fsjf.robot.resolve import as_robot
from fsjf.sim.brakes import constrained_acceleration, lock_jump
from fsjf.sim.budget import IntegrationWatch, ProgressHook
from fsjf.sim.event_result import EventResult, ModeChange, piecewise_dense
from fsjf.sim.joint_modes import ModeSchedule
from fsjf.sim.setup import SimulationSetup, active_torques, check_callable, quiet_solve_ivp
from fsjf.validation import check_positive, per_joint_values

#: ``tau_active(t [s], q (nq,), v (nv,), modes {joint: mode}) -> {joint: N m} or (a,)``.
ModeTorqueFunction = Callable[[float, np.ndarray, np.ndarray, Mapping[int, str]], Any]


def _partition(robot, modes: Mapping[int, str]) -> Partition:
    """Passive: the joints not active (free or braked); active: the active ones."""
    active = [k for k in robot.joint_numbers if modes[k] == "active"]
    return Partition.for_robot(robot, [k for k in robot.joint_numbers if modes[k] != "active"], active)


def simulate_with_events(
    robot: Any,
    q0: Any,
    v0: Any,
    t_span: Any,
    schedule: ModeSchedule,
    tau_active: ModeTorqueFunction,
    *,
    t_eval: Any = None,
    rtol: float = 1e-10,
    atol: float = 1e-10,
    method: str = "DOP853",
    max_step: float = np.inf,
    max_wall_s: float | None = None,
    progress: ProgressHook | None = None,
    scenario: str | None = None,
    stop_after_event: bool = False,
    believed_active: Any = None,
    control_period_s: float | None = None,
) -> EventResult:
    """Zero-torque physics with joints that switch between active, free and locked.

    Args:
        robot: the arm (a :class:`~fsjf.robot.model.Robot`, a name or a URDF path).
        q0: (nq,) initial configuration (quaternion normalized).
        v0: (nv,) initial velocity (LOCAL base twist); zero at joints locked at the start.
        t_span: (t0, t1) [s]; every timed event of ``schedule`` must lie in it.
        schedule: the :class:`~fsjf.sim.joint_modes.ModeSchedule` (built for ``robot``'s joints).
        tau_active: ``tau_active(t, q, v, modes)`` with ``modes`` the current read-only
            ``{joint number: mode}``; returns the torques [N m] of the joints active now,
            as a ``{joint number: torque}`` mapping (active joints left out get 0; any other
            joint is a JointNumberError) or an array over the active joints in joint-number
            order.
        t_eval: (N,) output times, or ``None`` for the solver's steps (then every event time
            appears twice: the state before the event, then the state after).  A t_eval
            time equal to an event time gets the state after it.  An event at t1 itself is
            recorded in ``events`` but no sample follows it.
        rtol, atol, method, max_step, scenario: as in :func:`fsjf.sim.simulate.simulate_torque`.
        max_wall_s: wall-time budget [s] of the whole run, checked after every step
            (:class:`fsjf.sim.budget.IntegrationWatch`); past it the run stops cleanly with
            ``status == BUDGET_STATUS`` (-2) and the samples up to there.  ``None``: unbounded.
        progress: ``progress(t)`` with the simulated time [s] after every step, or ``None``.
        stop_after_event: stop at the first instant after t0 at which events fire (all the
            events of that instant applied and recorded; the last sample is the state just
            before them, ``events[-1].v_after`` the state after), e.g. to re-plan there.
        believed_active: joint numbers the controller believes active (``None``: the joints
            active now, the default).  ``tau_active`` may then return a mapping over any of
            them, also after one has gone free or locked; commands to a joint that is not
            active now are recorded in ``tau_cmd`` and not applied.  An array output still
            covers the joints active now.
        control_period_s: ask ``tau_active`` only at the knots ``t0 + k * period`` [s] > 0 and
            hold its torques until the next knot (sample and hold; a joint that leaves the
            active mode between knots stops getting its held torque at once).  ``None``
            (default): a continuous controller, asked at every evaluation.

    Returns:
        An :class:`~fsjf.sim.event_result.EventResult`: ``tau`` (N, nv) holds every
        generalized force acting (controller torques on active rows, 0 on base and free
        rows, the brake's constraint torque on locked rows), so ``pin.rnea(q, v, a) = tau``;
        ``tau_cmd`` (N, nv) the controller's commands (0 on the base rows and on joints it
        did not command);
        ``events`` the :class:`~fsjf.sim.event_result.ModeChange` records; ``modes`` the
        (N, n) mode of each model joint per sample.

    Raises:
        As :func:`~fsjf.sim.simulate.simulate_torque`; InvalidArgumentError for a schedule
        that does not fit ``robot`` or the span, or a nonzero initial rate of a locked joint.
    """
    robot = as_robot(robot)
    if not isinstance(schedule, ModeSchedule):
        raise InvalidArgumentError(
            "schedule", schedule, "a ModeSchedule (ModeSchedule.for_robot(robot, ...))"
        )
    if schedule.joint_numbers != robot.joint_numbers or schedule.n_joints != robot.n_joints:
        raise InvalidArgumentError(
            "schedule",
            f"<joints {list(schedule.joint_numbers)}>",
            f"a schedule of joints {list(robot.joint_numbers)}",
        )
    modes = dict(schedule.initial_modes)
    setup = SimulationSetup.check(
        robot, _partition(robot, modes), q0, v0, t_span, rtol, atol, method, t_eval, max_step, scenario
    )
    check_callable(
        "tau_active", tau_active, "a callable tau_active(t, q, v, modes) -> {joint: torque} or (a,)"
    )
    believed = _believed_joints(robot, believed_active)
    period = _control_period(control_period_s)
    events = schedule.events
    for i in schedule.timed_events:
        if not setup.t0 <= events[i].t_s <= setup.t1:
            raise InvalidArgumentError(
                f"events[{i}].t_s", events[i].t_s, f"a time in t_span [{setup.t0}, {setup.t1}] s"
            )
    watch = IntegrationWatch(max_wall_s, progress)
    nq, nv = robot.nq, robot.nv
    vi = {k: robot.v_index(k) for k in robot.joint_numbers}
    q, v = setup.q0, setup.v0
    for k in robot.joint_numbers:
        if modes[k] == "locked":
            if abs(v[vi[k]]) > 1e-12:
                raise InvalidArgumentError(f"v0[{vi[k]}] (joint {k}, locked)", float(v[vi[k]]), "0 rad/s")
            v[vi[k]] = 0.0
    t_eval_all = setup.t_eval
    pending = list(schedule.condition_events)
    timed = list(schedule.timed_events)
    # (t (k,), q (k, nq), v (k, nv), tau (k, nv), modes dict, tau_cmd (k, nv))
    samples: list[tuple] = []
    segments: list[tuple] = []  # (t_a, t_b, dense, modes)
    records: list[ModeChange] = []
    status, message = 0, "The solver successfully reached the end of the integration interval."
    nfev, t = 0, setup.t0
    watched = [e for e in (watch.events(),) if e is not None]
    n_eval_done = 0

    def rates(modes_now):
        part = _partition(robot, modes_now)
        act = part.active_indices
        locked = [vi[k] for k in robot.joint_numbers if modes_now[k] == "locked"]
        view = MappingProxyType(dict(modes_now))

        commanded_joints = tuple(sorted({*part.active, *believed}))
        commanded_rows = [vi[k] for k in commanded_joints]

        def command(tt, qq, vv):
            """(nv,) the controller's command at (tt, qq, vv), checked."""
            out = tau_active(tt, qq.copy(), vv.copy(), view)
            name = f"tau_active(t={tt:.6g})"
            cmd = np.zeros(nv)
            if believed and isinstance(out, Mapping):
                cmd[commanded_rows] = per_joint_values(
                    name, out, commanded_joints, robot.n_joints, what="joint the controller believes active"
                )
            else:
                cmd[act] = active_torques(robot, part, name, out)
            return cmd

        def tau_and_acc(tt, qq, vv):
            """(applied tau (nv,), a (nv,), commanded tau (nv,))."""
            cmd = command(tt, qq, vv) if period is None else hold["cmd"]
            tau = np.zeros(nv)
            tau[act] = cmd[act]
            a, lam = constrained_acceleration(robot, qq, vv, tau, locked)
            tau[locked] = lam
            return tau, a, cmd

        def rhs(tt, y):
            qq = normalize_configuration(y[:nq])
            vv = y[nq:]
            return state_rate(qq, vv, tau_and_acc(tt, qq, vv)[1])

        return rhs, tau_and_acc, command

    def fire(i, cause):
        nonlocal v
        event = events[i]
        joint, old = event.joint, modes[event.joint]
        locked = [vi[k] for k in robot.joint_numbers if modes[k] == "locked"]
        if event.becomes == "locked":
            jump = lock_jump(robot, q, v, vi[joint], locked)
            v_after = jump["v_after"]
            ke = (jump["kinetic_energy_before_J"], jump["kinetic_energy_after_J"])
            impulse = dict(zip([*locked, vi[joint]], jump["impulse_Nms"].tolist(), strict=True))
        else:
            v_after = v.copy()
            ke = (_kinetic_energy(robot, q, v),) * 2
            impulse = {}
        records.append(
            ModeChange(
                t_s=t, joint=joint, old_mode=old, new_mode=event.becomes, cause=cause, label=event.label,
                event_index=i, q=q.copy(), v_before=v.copy(), v_after=v_after.copy(),
                kinetic_energy_before_J=ke[0], kinetic_energy_after_J=ke[1],
                impulse_Nms={robot.joint_numbers[k - 6]: x for k, x in impulse.items()},
            )
        )  # fmt: skip
        v = v_after
        modes[joint] = event.becomes

    def apply_instant(first: bool):
        """Timed events due now, then condition events met when armed (at the first instant)."""
        while timed and events[timed[0]].t_s <= t:
            fire(timed.pop(0), "time")
        if first:
            for i in list(pending):
                if schedule.met_when_armed(i, robot.q_index, t, q, v):
                    pending.remove(i)
                    fire(i, "condition")

    apply_instant(True)
    hold = {"cmd": None, "until": -np.inf}  # the digital controller's held command
    while t < setup.t1:
        t_next = events[timed[0]].t_s if timed else setup.t1
        rhs, tau_and_acc, command = rates(modes)
        if period is not None:
            if t >= hold["until"] - 1e-9 * period:  # a knot: ask the controller
                hold["cmd"] = command(t, q, v)
                k = np.floor((t - setup.t0) / period + 1e-9) + 1.0
                hold["until"] = _on_grid(setup.t0 + k * period, t_eval_all, 1e-9 * period)
            t_next = min(t_next, hold["until"])
        triggers, owners = [], []
        for i in pending:
            for trig in schedule.triggers(i, robot.q_index):
                fn = _event_function(trig.function, nq)
                fn.terminal, fn.direction = True, trig.direction
                triggers.append(fn)
                owners.append(i)
        seg_eval = None
        if t_eval_all is not None:
            rest = t_eval_all[n_eval_done:]
            seg_eval = rest[rest < t_next] if t_next < setup.t1 else rest
        sol = quiet_solve_ivp(
            rhs, (t, t_next), np.concatenate([q, v]), method=setup.method, t_eval=seg_eval,
            dense_output=True, events=[*triggers, *watched] or None, rtol=setup.options["rtol"],
            atol=setup.options["atol"], max_step=setup.options["max_step"],
        )  # fmt: skip
        nfev += int(sol.nfev)
        seg_modes = dict(modes)
        ts = np.asarray(sol.t, float).reshape(-1)  # a segment without output time gives []
        ys = np.asarray(sol.y, float).reshape(nq + nv, ts.size)
        keep = np.isfinite(ys).all(axis=0)  # a failed segment keeps the samples it reached
        qs = np.array([normalize_configuration(y) for y in ys[:nq, keep].T]).reshape(-1, nq)
        vs = ys[nq:, keep].T.copy()
        both = [tau_and_acc(tt, qq, vv) for tt, qq, vv in zip(ts[keep], qs, vs, strict=True)]
        taus = np.array([x[0] for x in both]).reshape(-1, nv)
        cmds = np.array([x[2] for x in both]).reshape(-1, nv)
        samples.append((ts[keep].copy(), qs, vs, taus, seg_modes, cmds))
        if sol.status == -1:
            status, message = -1, str(sol.message)
            break
        n_eval_done += ts.size if seg_eval is not None else 0
        if watch.expired:
            t_end = watch.stopped_at
        elif sol.status == 1:
            hit = [k for k, te in enumerate(sol.t_events[: len(owners)]) if len(te)]
            t_end = min(float(sol.t_events[k][0]) for k in hit)
            y_end = next(sol.y_events[k][0] for k in hit if float(sol.t_events[k][0]) == t_end)
        else:
            t_end = t_next
            y_end = sol.y[:, -1] if seg_eval is None else sol.sol(t_next)
        segments.append((t, t_end, sol.sol, seg_modes))
        if watch.expired:
            status, message = watch.status, watch.message()
            break
        t, q, v = t_end, normalize_configuration(y_end[:nq]), np.array(y_end[nq:], float)
        if sol.status == 1:
            fired = sorted({owners[k] for k in hit if float(sol.t_events[k][0]) == t_end})
            for i in fired:
                pending.remove(i)
                fire(i, "condition")
        n_before = len(records)
        apply_instant(False)
        if stop_after_event and (sol.status == 1 or len(records) > n_before) and t < setup.t1:
            message = f"stopped after the events at t = {t:.6g} s (stop_after_event)"
            break
    result = EventResult.build(
        setup, robot, schedule, samples, segments, records, status, message, nfev,
        piecewise_dense(segments, nq),
    )  # fmt: skip
    result.metadata["max_wall_s"] = watch.max_wall_s
    return result


def _believed_joints(robot, believed_active) -> tuple[int, ...]:
    """The joint numbers of ``believed_active`` (``()`` for ``None``), each a joint of ``robot``."""
    if believed_active is None:
        return ()
    if isinstance(believed_active, (str, bytes, Mapping)) or not hasattr(believed_active, "__iter__"):
        raise InvalidArgumentError(
            "believed_active", believed_active, f"None or joint numbers among {list(robot.joint_numbers)}"
        )
    joints = tuple(believed_active)
    for k in joints:
        if isinstance(k, bool) or not isinstance(k, (int, np.integer)) or int(k) not in robot.joint_numbers:
            raise InvalidArgumentError(
                "believed_active", list(joints), f"joint numbers among {list(robot.joint_numbers)}"
            )
    return tuple(sorted({int(k) for k in joints}))


def _on_grid(knot: float, t_eval, tol: float) -> float:
    """``knot`` [s], or the output time within ``tol`` of it: a sample at a knot must start
    the knot's interval and record its command (``k * 0.01`` and ``k / 100`` differ in the
    last bit for some k)."""
    if t_eval is None or not len(t_eval):
        return knot
    i = int(np.searchsorted(t_eval, knot))
    near = [t_eval[j] for j in (i - 1, i) if 0 <= j < len(t_eval) and abs(t_eval[j] - knot) <= tol]
    return float(near[0]) if near else knot


def _control_period(value) -> float | None:
    """``None`` or a finite period [s] > 0."""
    if value is None:
        return None
    return check_positive("control_period_s", value, "None or a finite period > 0 s")


def _event_function(function, nq):
    def g(t, y):
        return float(function(t, normalize_configuration(y[:nq]), y[nq:].copy()))

    return g


def _kinetic_energy(robot, q, v) -> float:
    return float(0.5 * v @ mass_matrix(robot, q) @ v)


__all__ = ["ModeTorqueFunction", "simulate_with_events"]
