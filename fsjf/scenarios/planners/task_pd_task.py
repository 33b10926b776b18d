"""A scenario run by the task-space PD (:class:`fsjf.motion.task_pd.TaskPD`), closed loop on
the zero-torque physics: ``--planner task-pd`` and ``--planner ocp+task-pd``.

- ``task-pd``: the rows are the scenario's ``[plan] rows`` (``base_angular`` holds the
  initial base attitude) and the references its own (:func:`fsjf.scenarios.planners.task_reference.build_task`):
  the ee path with its speed profile, the passive profile to the targets.  Eq 78's
  null-space term damps the self-motion, pulls the active joints back to their initial
  angles and pushes them back from the ends of the [-179, 179] deg range
  (``null_space_damping``, ``posture_gain``, ``limit_gain``).
- ``ocp+task-pd``: an optimal-control plan (:func:`fsjf.scenarios.planners.ocp_task.plan_scenario_ocp`)
  supplies the references: the ee positions, passive and active angles of its knots,
  interpolated by cubic Hermite splines in (value, rate) (:func:`plan_reference`); the ee
  orientation, which the OCP does not plan, stays the scenario's.  The null-space term
  then follows the plan's active joints, so task-pd is the feedback around the plan.

Gains and settings: the scenario's ``[task_pd]`` table over :data:`DEFAULTS`.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import pinocchio as pin
from scipy.interpolate import CubicHermiteSpline

from fsjf.coupling.partition import Partition
from fsjf.motion.reachability import check_ee_reachability
from fsjf.motion.task_pd import TaskPD, TaskReference, task_blocks
from fsjf.motion.trajectories import TrajectoryPoint
from fsjf.robot.model import Robot
from fsjf.robot.state import base_rotation
from fsjf.scenarios.joint_inputs import passive_targets_si
from fsjf.scenarios.planners.ocp_task import plan_scenario_ocp
from fsjf.scenarios.planners.task_reference import build_task
from fsjf.sim.ocp_execution import plan_metadata
from fsjf.sim.results import SimulationResult
from fsjf.sim.simulate import simulate_torque

#: Settings of a scenario run unless ``[task_pd]`` says otherwise: critically damped rows
#: with a 1 s time constant, the damping rule below sigma = 1e-3 (units of W A), and a
#: critically damped null-space term (d = 2 /s, k_q = 1 /s^2) that also pushes joints back
#: from within 20 deg of +-179 deg (k_l = 2 /s^2).
DEFAULTS = {
    "kp": 1.0,
    "kd": 2.0,
    "weights": 1.0,
    "damping": 0.0,
    "singular_threshold": 1e-3,
    "max_damping": 1e-2,
    "null_space_damping": 2.0,
    "posture_gain": 1.0,
    "metric": "acceleration",
    "limit_gain": 2.0,
}


@dataclass
class TaskPdRun:
    """A task-pd run: ``physics``, the ``controller``, ``summary`` (``summary["task_pd"]``),
    ``method``, the scenario's ee ``trajectory`` and passive ``reference`` (or ``None``), the
    OCP ``plan`` it tracked and its ``summary["ocp"]`` (or ``None``), notes and warnings."""

    physics: SimulationResult
    controller: TaskPD
    summary: dict
    method: str
    trajectory: object = None
    reference: object = None
    plan: object = None
    ocp_summary: dict | None = None
    notes: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def _hermite(t: np.ndarray, values: np.ndarray, rates: np.ndarray):
    """``t -> (value, rate, acceleration)`` of the cubic Hermite spline through the knots."""
    spline = CubicHermiteSpline(t, values, rates, axis=0)
    rate, acc = spline.derivative(), spline.derivative(2)
    end = float(t[-1])
    return lambda s: (spline(min(s, end)), rate(min(s, end)), acc(min(s, end)))


def plan_reference(robot: Robot, partition: Partition, plan, ee_orientation=None) -> TaskReference:
    """The :class:`TaskReference` of an OCP plan (knot times ``plan.t`` [s], ``plan.q``,
    ``plan.v``): ee positions (inertial) and velocities (``LOCAL_WORLD_ALIGNED``), passive
    and active angles and rates, each interpolated by a cubic Hermite spline; past the
    last knot the reference holds it.  ``ee_orientation``: ``t -> point`` with ``rotation``,
    ``angular_velocity``, ``angular_acceleration`` for ``ee_angular`` rows (or ``None``)."""
    model, data, frame = robot.model, robot.data, robot.ee_frame_id
    pos, vel = [], []
    for q, v in zip(plan.q, plan.v, strict=True):
        jac = pin.computeFrameJacobian(model, data, q, frame, pin.LOCAL_WORLD_ALIGNED)
        pin.updateFramePlacement(model, data, frame)
        pos.append(data.oMf[frame].translation.copy())
        vel.append(jac[:3] @ v)
    ee = _hermite(plan.t, np.array(pos), np.array(vel))
    end = float(plan.t[-1])
    passive_q = [robot.q_index(j) for j in partition.passive]
    active_q = [robot.q_index(j) for j in partition.active]
    passive = _hermite(plan.t, plan.q[:, passive_q], plan.v[:, partition.passive_indices])
    active = _hermite(plan.t, plan.q[:, active_q], plan.v[:, partition.active_indices])

    def ee_point(t: float):
        p, dp, ddp = ee(t)
        extra = {}
        if ee_orientation is not None:
            o = ee_orientation(t)
            extra = {
                "rotation": o.rotation,
                "angular_velocity": o.angular_velocity,
                "angular_acceleration": o.angular_acceleration,
            }
        return TrajectoryPoint(t, min(t / end, 1.0), p, dp, ddp, **extra)

    return TaskReference(ee=ee_point, passive=passive, base_rotation=base_rotation(plan.q[0]), active=active)


def settings_of(scenario) -> dict:
    """:data:`DEFAULTS` updated with the scenario's ``[task_pd]`` table."""
    return {**DEFAULTS, **getattr(scenario, "task_pd", {})}


def task_rows_and_references(robot: Robot, partition: Partition, scenario, q0: np.ndarray):
    """``(rows, passive reference, ee trajectory)`` of a ``kind = "plan"`` scenario for the
    task controllers: the row blocks (:func:`~fsjf.motion.task_pd.task_blocks`) and the
    scenario's references (:func:`fsjf.scenarios.planners.task_reference.build_task`)."""
    rows, _, passive_ref, trajectory = build_task(robot, partition, scenario, q0)
    return task_blocks(rows), passive_ref, trajectory


def scenario_task_reference(robot: Robot, partition: Partition, scenario, q0: np.ndarray):
    """``(rows, TaskReference, ee trajectory)``: what ``--planner task-pd`` tracks (the
    scenario's reference, the initial base attitude held)."""
    rows, passive_ref, trajectory = task_rows_and_references(robot, partition, scenario, q0)
    return (
        rows,
        TaskReference(ee=trajectory, passive=passive_ref, base_rotation=base_rotation(q0)),
        trajectory,
    )


def run_task_pd(
    robot: Robot,
    partition: Partition,
    scenario,
    q0: np.ndarray,
    *,
    with_ocp: bool = False,
    ocp_overrides: dict | None = None,
    t_eval=None,
    rtol: float = 1e-12,
    atol: float = 1e-12,
    sim_options=None,
) -> TaskPdRun:
    """Run ``scenario`` (``kind = "plan"``) with task-pd, or with ``with_ocp`` the OCP plan
    tracked by task-pd (module docstring), in :func:`fsjf.sim.simulate.simulate_torque`.
    ``sim_options``: ``() -> {"max_wall_s", "progress"}`` for the simulation, called once
    the OCP (if any) is solved.  The ee target is checked against the fixed-CoM
    reachability (:mod:`fsjf.motion.reachability`): an infeasible one is a warning with the
    reason, and the run goes on so that the physics judges it.

    Raises :class:`~fsjf.errors.InvalidArgumentError` when the rows outnumber the active
    joints ("fewer active joints than task rows") or a setting is bad.
    """
    rows, passive_ref, trajectory = task_rows_and_references(robot, partition, scenario, q0)
    settings = settings_of(scenario)
    notes, warnings = [], []
    plan = ocp_summary = None
    if with_ocp:
        ocp = plan_scenario_ocp(robot, partition, scenario, q0, overrides=ocp_overrides, constrained=False)
        plan, ocp_summary = ocp.plan, {**plan_metadata(ocp.plan), **ocp.summary}
        notes.extend(ocp.notes)
        warnings.extend(ocp.warnings)
        orientation = trajectory if "ee_angular" in rows else None
        reference = plan_reference(robot, partition, plan, orientation)
        notes.append("task-pd tracks the OCP plan (ee, passive and, in the null space, active joints)")
    else:
        reference = TaskReference(ee=trajectory, passive=passive_ref, base_rotation=base_rotation(q0))
        if "ee_target_m" in scenario.plan:
            given = passive_targets_si(robot, scenario)
            targets = {} if given is None else dict(zip(partition.passive, given, strict=True))
            reach = check_ee_reachability(
                robot, q0, np.zeros(robot.nv), scenario.duration_s, scenario.plan["ee_target_m"], targets
            )
            (notes if reach.feasible else warnings).append(f"reachability: {reach.reason}")
    controller = TaskPD(robot, partition, rows, reference, **settings)
    physics = simulate_torque(
        robot, partition, q0, np.zeros(robot.nv), (0.0, scenario.duration_s), controller,
        t_eval=t_eval, rtol=rtol, atol=atol, scenario=scenario.name, **(sim_options() if sim_options else {}),
    )  # fmt: skip
    summary = controller.summary()
    summary["peak_active_torque_Nm"] = float(np.abs(physics.tau[:, partition.active_indices]).max())
    summary["peak_commanded_torque_Nm"] = controller.monitor.peak_torque_Nm  # rejected trial steps too
    summary["reference"] = "the OCP plan" if with_ocp else "the scenario's"
    if summary["near_singularity"]:
        times = summary["singular_times_s"]
        warnings.append(
            f"task-pd: near a dynamic singularity: sigma_min of the task matrix fell to "
            f"{summary['sigma_min']:.3g} (threshold {controller.singular_threshold:g}) in "
            f"{summary['singular_calls']} of {summary['calls']} calls, first at t = {times[0]:.3g} s; "
            f"damped there (lambda up to {controller.max_damping:g}), at the price of task error"
        )
    method = (
        f"task-space PD ({', '.join(rows)} through the exact eq 60/63 maps, eq 78 null space) tracking "
        + ("the OCP plan (Crocoddyl " + ("converged" if plan.status.converged else "NOT converged")
           + f" in {plan.status.iterations} iterations, {plan.status.wall_s:.2f} s)" if with_ocp else "the scenario's reference")
        + ", closed loop on the zero-torque physics"
    )  # fmt: skip
    return TaskPdRun(
        physics, controller, summary, method, trajectory, passive_ref, plan, ocp_summary, notes, warnings
    )


__all__ = [
    "DEFAULTS",
    "TaskPdRun",
    "plan_reference",
    "run_task_pd",
    "scenario_task_reference",
    "settings_of",
    "task_rows_and_references",
]
