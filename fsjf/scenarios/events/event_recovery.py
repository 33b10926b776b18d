"""Recovery after a joint-mode event: re-plan the rest of the task from the moving state.

At the event time t_e the arm is moving and the partition has changed.  :func:`replan`:

- builds the model of the new partition: locked joints are removed at their lock angle
  (``load_robot(locked=...)``, the reduced model: exactly the full model with those rates
  and accelerations held at zero), free joints are passive;
- plans the remaining horizon T - t_e with the optimal-control planner from the moving
  state ``(q(t_e), v(t_e+))`` (:func:`fsjf.motion.ocp.plan_ocp` takes v0 != 0): the ee
  target at T and the free joints' targets where the task has them, rest at the end.
  The exact first-order planner is not used: it needs a zero generalized momentum on every
  passive joint and starts from rest, and a joint that has just been freed or braked
  carries momentum;
- executes the plan with its sampled Riccati feedback on fsjf's physics
  (:func:`fsjf.sim.ocp_execution.execute_ocp`) and maps the samples back to the full model's
  layout (a locked joint shows its constant angle, zero rate, and on its row the brake's
  constraint torque, :func:`fsjf.sim.brakes.constrained_acceleration`, so
  ``pin.rnea(q, v, a) = tau`` as in the event simulator).

:func:`stitch` joins the run up to the event and the recovery into one
:class:`~fsjf.sim.event_result.EventResult`.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.coupling.terms import mass_matrix
from fsjf.motion.ocp import OcpPlan, OcpTask, OcpWeights, plan_ocp
from fsjf.motion.reachability import check_ee_reachability
from fsjf.robot.joint_units import joint_units
from fsjf.robot.model import Robot, load_robot
from fsjf.scenarios.planners.ocp_task import DEFAULT_KNOTS, DEFAULT_MAX_ITERATIONS, DEFAULT_POSITION_BOUND_DEG
from fsjf.sim.brakes import constrained_acceleration
from fsjf.sim.event_result import EventResult
from fsjf.sim.ocp_execution import execute_ocp

#: The soft joint barrier [deg] of a re-plan that starts outside the default one: one turn
#: either way (without a barrier the solver spun joint 7 like a reaction wheel, -3610 deg,
#: and missed the ee target; a barrier the start violates stalled it at 300 iterations).
WIDE_BARRIER_DEG = 360.0
#: Wall-time budget [s] of the recovery's execution on the physics.
RECOVERY_EXECUTION_MAX_WALL_S = 300.0


@dataclass
class Recovery:
    """A re-plan at ``t_s`` and its execution (``t``, ``q``, ``v``, ``tau`` in the full layout,
    time from the run's start; ``tau_cmd`` the commands, the applied torques of the joints
    active in it and zero elsewhere); ``summary`` is JSON-ready."""

    t_s: float
    modes: dict
    plan: OcpPlan | None
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    tau: np.ndarray
    status: int
    message: str
    summary: dict = field(default_factory=dict)
    warnings: list = field(default_factory=list)
    tau_cmd: np.ndarray | None = None


def _model_for(robot: Robot, modes: dict, q: np.ndarray) -> Robot:
    locked = {k: float(q[robot.q_index(k)]) for k in robot.joint_numbers if modes[k] == "locked"}
    if not locked:
        return robot
    return load_robot(**{**robot.recipe, "locked": {**robot.locked, **locked}})


def _columns(robot: Robot, reduced: Robot) -> tuple[list[int], list[int]]:
    """Full-model (q, v) indices of the reduced model's coordinates, in its order."""
    q_cols = list(range(7)) + [robot.q_index(k) for k in reduced.joint_numbers]
    v_cols = list(range(6)) + [robot.v_index(k) for k in reduced.joint_numbers]
    return q_cols, v_cols


def _task_rows(scenario, free) -> int:
    """Rows of the scenario's task (eq 42): 3 per ee / base linear / angular, one per free joint for passive."""
    rows = scenario.plan.get("rows", ())
    return 3 * sum(r in ("ee_linear", "ee_angular", "base_linear", "base_angular") for r in rows) + (
        "passive" in rows
    ) * len(free)


def replan(
    robot: Robot, scenario, t_s: float, q: np.ndarray, v: np.ndarray, modes: dict, ee_target_m, passive_targets_si,
    *, t_eval: np.ndarray, overrides: dict | None = None, rtol: float = 1e-12, atol: float = 1e-12,
) -> Recovery:  # fmt: skip
    """Re-plan and execute from ``(q (nq,), v (nv,))`` at ``t_s`` under ``modes`` (module docstring).

    Args:
        ee_target_m: (3,) ee target at the end [m, inertial] or ``None``.
        passive_targets_si: ``{joint: rad | m}`` final values of joints (kept where the joint is free).
        t_eval: (N,) output times in [t_s, T] [s].
        overrides: ``knots``, ``max_iterations``, ``tau_max_Nm`` (``[recovery]`` / CLI).
    """
    overrides = {k: x for k, x in (overrides or {}).items() if x is not None}
    horizon = scenario.duration_s - t_s
    reduced = _model_for(robot, modes, q)
    q_cols, v_cols = _columns(robot, reduced)
    q_r, v_r = q[q_cols], v[v_cols]
    free = [k for k in reduced.joint_numbers if modes[k] == "free"]
    active = [k for k in reduced.joint_numbers if modes[k] == "active"]
    partition = Partition.for_robot(reduced, free)
    targets = {k: float(a) for k, a in (passive_targets_si or {}).items() if k in free}
    rows = (3 if ee_target_m is not None else 0) + len(targets)
    summary = {
        "t_s": float(t_s), "modes": {str(k): m for k, m in modes.items()}, "free_joints": free,
        "locked_joints": sorted(set(robot.joint_numbers) - set(reduced.joint_numbers)), "active_joints": active,
        "planner": "ocp", "ee_target_m": None if ee_target_m is None else list(ee_target_m),
        "passive_targets": {
            str(k): {"value": joint_units(robot, k).to_display(a), "unit": joint_units(robot, k).position}
            for k, a in targets.items()
        },
        "why": "the arm is moving at the event: the exact first-order relation needs zero generalized "
        "momentum on every passive joint (see free_joint_generalized_momentum_Nms: a joint freed or braked "
        "mid-run carries some) and a start from rest, so the rest of the task is re-planned by "
        "optimal control from the moving state (Crocoddyl, the new partition's zero-torque dynamics)",
        "model": "reduced model with the locked joints at their lock angles" if reduced is not robot else "full model",
    }  # fmt: skip
    momenta = mass_matrix(robot, q) @ v  # generalized momenta at the event (zero at rest)
    summary["free_joint_generalized_momentum_Nms"] = {str(k): float(momenta[robot.v_index(k)]) for k in free}
    warnings = []
    task_rows = _task_rows(scenario, free)
    if scenario.kind == "plan" and len(active) < task_rows:
        warnings.append(
            f"after the event at t = {t_s:g} s only {len(active)} joints are active for the task's {task_rows} "
            f"rows ({', '.join(scenario.plan['rows'])}): the recovery plans the ee position at the end, "
            "so the orientation and path targets cannot be held"
        )
    elif "ee_target_rpy_deg" in scenario.plan:
        warnings.append(
            "the recovery plans the ee position only: the ee orientation target is not planned for"
        )
    if len(active) < rows:
        warnings.append(
            f"after the event at t = {t_s:g} s only {len(active)} joints are active for {rows} task rows "
            "(ee position and the free joints' targets): the targets cannot all be met"
        )
    if ee_target_m is not None:
        reach = check_ee_reachability(reduced, q_r, v_r, horizon, ee_target_m, targets)
        summary["reachability"] = {"feasible": reach.feasible, "reason": reach.reason}
        if not reach.feasible:
            warnings.append(f"recovery: {reach.reason}")
    settings = {**scenario.ocp, **overrides}
    position_deg = settings.get("position_bound_deg", DEFAULT_POSITION_BOUND_DEG)
    outside = {k: math.degrees(q[robot.q_index(k)]) for k in reduced.joint_numbers}
    outside = {k: a for k, a in outside.items() if abs(a) > position_deg}
    if outside:  # a barrier the start violates blocks the solver (measured: 300 iterations, 0.2 m off)
        worst = max(outside, key=lambda k: abs(outside[k]))
        summary["position_barrier"] = (
            f"widened to +-{WIDE_BARRIER_DEG:g} deg: at the event joint {worst} is already at "
            f"{outside[worst]:.1f} deg, outside the +-{position_deg:g} deg barrier (the plan before the "
            "event left the range); the limits verdict still judges the range"
        )
        position_deg = WIDE_BARRIER_DEG
    task = OcpTask(
        duration_s=horizon, knots=int(settings.get("knots", DEFAULT_KNOTS)), integrator=settings.get("integrator", "rk4"),
        ee_target_m=ee_target_m, ee_path=None, passive_targets_rad=targets, hold_base_attitude=False,
        rest_at_end=True, weights=OcpWeights(**settings.get("weights", {})), tau_max_Nm=settings.get("tau_max_Nm"),
        position_bound_rad=math.radians(position_deg),
        use_robot_limits="position_bound_deg" not in settings and not outside,
        velocity_bound_rad_s=settings.get("velocity_bound_rad_s"),
        max_iterations=int(settings.get("max_iterations", DEFAULT_MAX_ITERATIONS)),
        max_wall_s=settings.get("max_wall_s", 120.0),
    )  # fmt: skip
    plan = plan_ocp(reduced, partition, q_r, v_r, task)
    summary["ocp"] = {**plan.status.as_dict(), "knots": int(task.knots), "horizon_s": horizon}
    if not plan.status.converged:
        warnings.append(f"recovery: the OCP solve did not converge: {plan.status.message}")
    run = execute_ocp(
        reduced, partition, plan, feedback=True, q0=q_r, v0=v_r, t_eval=np.asarray(t_eval) - t_s,
        rtol=rtol, atol=atol, scenario=scenario.name, max_wall_s=RECOVERY_EXECUTION_MAX_WALL_S,
    )  # fmt: skip
    n = len(run.t)
    q_full = np.tile(q, (n, 1))
    v_full = np.zeros((n, robot.nv))
    tau_full = np.zeros((n, robot.nv))
    q_full[:, q_cols], v_full[:, v_cols], tau_full[:, v_cols] = run.q, run.v, run.tau
    commanded = tau_full.copy()  # the re-plan commands the joints active in it, no other
    locked_idx = [robot.v_index(k) for k in robot.joint_numbers if modes[k] == "locked"]
    if locked_idx:
        for i in range(n):
            tau_full[i, locked_idx] = constrained_acceleration(
                robot, q_full[i], v_full[i], tau_full[i], locked_idx
            )[1]
    summary["peak_applied_torque_Nm"] = float(np.abs(run.tau).max()) if run.tau.size else 0.0
    return Recovery(t_s, dict(modes), plan, run.t + t_s, q_full, v_full, tau_full, int(run.status),
                    str(run.message), summary, warnings, commanded)  # fmt: skip


def stitch(before: EventResult, recovery: Recovery) -> EventResult:
    """The run up to the event (``before``, stopped with ``stop_after_event``) followed by
    the recovery, as one :class:`EventResult` (modes after the event on the recovery's samples)."""
    modes = recovery.modes
    row = np.array([[modes[k] for k in before.joint_numbers]], dtype="<U6")
    segments = (*before.mode_segments, (recovery.t_s, float(recovery.t[-1]), dict(modes)))
    meta = dict(before.metadata)
    meta["mode_segments"] = [[a, b, {str(k): x for k, x in m.items()}] for a, b, m in segments]
    meta["recovery"] = recovery.summary
    return dataclasses.replace(
        before,
        t=np.concatenate([before.t, recovery.t]),
        q=np.concatenate([before.q, recovery.q]),
        v=np.concatenate([before.v, recovery.v]),
        tau=np.concatenate([before.tau, recovery.tau]),
        tau_cmd=None
        if before.tau_cmd is None or recovery.tau_cmd is None
        else np.concatenate([before.tau_cmd, recovery.tau_cmd]),
        modes=np.concatenate([before.modes, np.repeat(row, len(recovery.t), axis=0)]),
        mode_segments=segments,
        status=recovery.status,
        message=recovery.message,
        metadata=meta,
        dense=None,
    )


__all__ = ["Recovery", "replan", "stitch"]
