"""A ``kind = "plan"`` scenario with ``planner = "exact"`` or ``"paper"``: the first-order
plan (:func:`fsjf.motion.first_order_planner.plan_first_order`) and its physics replay, or,
where the exact planner finds no first-order relation (a passive joint that does not
conserve its generalized momentum), the second-order PD fallback (eq 82 along the same
passive reference, closed loop), said so in ``notes``.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from fsjf.coupling.first_order import NoExactFirstOrderRelation, first_order_coupling
from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.first_order_planner import Plan
from fsjf.robot.model import Robot
from fsjf.scenarios.headline import plan_deviation
from fsjf.scenarios.planners.task_reference import build_task, scenario_first_order_plan
from fsjf.sim.replay import ReplayReport, replay_plan
from fsjf.sim.results import SimulationResult


@dataclass
class FirstOrderRun:
    """What the branch produced: the physics, the plan and replay (``None`` for the PD
    fallback), the passive reference and ee trajectory, ``method``, the ``plan_deviation``
    block (:func:`fsjf.scenarios.headline.plan_deviation`), the plan's (or reference's) final
    passive values (p,) [rad | m], the largest passive effort the plan needs [N m | N],
    notes and warnings."""

    physics: SimulationResult
    plan: Plan | None
    replay: ReplayReport | None
    reference: object
    trajectory: object
    method: str
    plan_deviation: dict
    plan_final_si: np.ndarray
    plan_passive_effort_max: float
    notes: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)


def run_first_order(
    robot: Robot,
    partition: Partition,
    scenario,
    q0,
    planner: str,
    *,
    run_pd,
    sim_options: dict,
    tol: float,
    plan: Plan | None = None,
) -> FirstOrderRun:
    """Plan and replay (or fall back to PD) ``scenario`` with ``planner`` (``exact``/``paper``).

    ``run_pd(robot, partition, q0, duration, reference, kp, kd, form, name, null_damping)``
    runs the fallback (the runner's); ``sim_options`` (``max_wall_s``, ``progress``) and
    ``tol`` (rtol = atol) go to the replay.  ``plan``: the scenario's first-order plan in
    ``planner``'s form when the caller already has it (``auto`` makes the exact one), else
    it is planned here (:func:`~fsjf.scenarios.planners.task_reference.scenario_first_order_plan`).
    """
    rows, task_velocity, reference, trajectory = build_task(robot, partition, scenario, q0)
    duration = scenario.duration_s
    passive_q = [robot.q_index(j) for j in partition.passive]
    notes: list[str] = []
    warnings: list[str] = []
    fallback = replay = None
    if plan is None and planner == "exact":
        check = first_order_coupling(robot, partition, q0, "exact")
        if not check.exists:
            fallback = check.reason
    if plan is None and fallback is None:
        try:
            plan = scenario_first_order_plan(robot, partition, scenario, q0, rows, task_velocity, planner)
        except NoExactFirstOrderRelation as exc:  # lost conservation along the way
            fallback = str(exc)
    if fallback is not None:
        if reference is None:
            raise InvalidArgumentError(
                f"scenario {scenario.name}",
                planner,
                "a task with a passive reference for the second-order fallback",
            )
        kp = scenario.fallback.get("kp", 1.0)
        kd = scenario.fallback.get("kd", 2.0)
        null_damping = scenario.fallback.get("null_space_damping", 0.0)
        notes.append(f"no exact first-order plan: {fallback}")
        notes.append(
            f"switched to second-order control: PD (eq 82, exact) along the same reference, "
            f"K_P = {kp}, K_D = {kd}, eq 78 null-space term zeta = -{null_damping} thetadot_A"
        )
        physics = run_pd(
            robot, partition, q0, duration, reference, kp, kd, "exact", scenario.name, null_damping
        )
        ref = np.array([reference(t)[0] for t in physics.t])
        error = np.abs(physics.q[:, passive_q] - ref).max(axis=0)
        deviation = plan_deviation(robot, partition, error, None, "max over time of |physics - reference|")
        return FirstOrderRun(
            physics, None, None, reference, trajectory, "second-order PD fallback (eq 82, exact)",
            deviation, ref[-1], 0.0, notes, warnings,
        )  # fmt: skip
    warnings.extend(plan.warnings)
    replay = replay_plan(robot, partition, plan, scenario=scenario.name, rtol=tol, atol=tol, **sim_options)
    ee_error = replay.ee_error_m if "ee_linear" in rows else None
    deviation = plan_deviation(
        robot, partition, replay.passive_error, ee_error, "max over time of |physics - plan|"
    )
    deviation["plan_base_attitude_change_deg"] = replay.plan_base_attitude_change_deg
    relation = "exact relation" if planner == "exact" else "eq 14-16, paper"
    if plan.limit_weighting:
        relation += ", joint-limit weighted least-norm rates"
    method = f"first-order plan ({relation}) + physics replay"
    return FirstOrderRun(
        replay.result, plan, replay, reference, trajectory, method, deviation,
        plan.q[-1, passive_q], replay.passive_torque_required_max_Nm, notes, warnings,
    )  # fmt: skip


__all__ = ["FirstOrderRun", "run_first_order"]
