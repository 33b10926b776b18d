"""Which planner ``planner = "auto"`` runs, and why (issue 12)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from fsjf.coupling.first_order import NoExactFirstOrderRelation, first_order_coupling
from fsjf.coupling.partition import Partition
from fsjf.motion.first_order_planner import Plan
from fsjf.robot.model import Robot
from fsjf.scenarios.planners.pd_task import AUTO_PD_REASON
from fsjf.scenarios.planners.task_reference import build_task, sample_trajectory, scenario_first_order_plan
from fsjf.scenarios.spec import Scenario
from fsjf.scenarios.targets import judge_task, scenario_targets

#: Every planner a scenario may be run with.
PLANNERS = ("auto", "ocp", "exact", "paper", "task-pd", "ocp+task-pd")


def plan_leaves_joint_range(robot: Robot, plan, label: str = "the exact first-order plan") -> str | None:
    """Why the first-order ``plan`` leaves a joint's position range, or ``None``.

    ``plan.q`` (N, nq) is checked against ``robot.limits`` for every chain joint; the reason
    (``label`` names the plan) names the first joint found, its planned extreme and its
    range [deg]."""
    for joint in robot.joint_numbers:
        lower, upper = robot.limits.position_range_rad(joint)
        angles = np.asarray(plan.q)[:, robot.q_index(joint)]
        low, high = float(angles.min()), float(angles.max())
        if low < lower or high > upper:
            reached = low if low < lower else high
            return (
                f"{label} takes joint {joint} to {math.degrees(reached):.1f} deg, "
                f"outside its range [{math.degrees(lower):g}, {math.degrees(upper):g}] deg"
            )
    return None


def planned_misses(robot: Robot, partition: Partition, scenario: Scenario, plan, trajectory) -> list[str]:
    """The names of the scenario's targets that the first-order ``plan`` itself misses, judged
    on its planned samples (``plan.t``, ``plan.q``) as :func:`~fsjf.scenarios.targets.judge_task`
    judges the physics; ``trajectory`` is the scenario's ee trajectory or ``None``."""
    desired, rotations = sample_trajectory(trajectory, plan.t)
    entries = judge_task(plan, robot, partition, scenario_targets(scenario), desired, rotations)
    return [entry["name"] for entry in entries if not entry["met"]]


def unique_motion_note(
    robot: Robot, partition: Partition, scenario: Scenario, q0, rows, task_velocity
) -> str | None:
    """Why no planner can track a *square* task (as many task rows as active joints) that
    the damped exact plan misses: the rows fix the active rates (eq 44 has one solution
    where its Jacobian is regular), so the undamped exact plan is the only motion that
    tracks the task exactly; its peak joint rate [rad/s] and smallest task index say how
    far out of reach that motion is.  ``None`` for a non-square task or an undamped
    scenario (whose plan is that motion already)."""
    if np.asarray(task_velocity(0.0, q0)).size != len(partition.active) or not scenario.plan["damping"]:
        return None
    undamped = dataclasses.replace(scenario, plan={**scenario.plan, "damping": 0.0})
    try:
        plan = scenario_first_order_plan(robot, partition, undamped, q0, rows, task_velocity, "exact")
    except NoExactFirstOrderRelation as exc:
        return f"the undamped exact plan, the only motion that tracks the task exactly, is lost ({exc})"
    rates = np.abs(plan.active_rates).max(axis=1)
    k, worst = int(np.argmax(rates)), int(np.argmin(plan.task_index))
    return (
        f"the task has as many rows as active joints ({len(partition.active)}), so the undamped exact plan is "
        f"the only motion that tracks it exactly: it needs joint rates up to {rates[k]:.3g} rad/s "
        f"(t = {plan.t[k]:.3g} s) and passes a task index of {plan.task_index[worst]:.2g} "
        f"(t = {plan.t[worst]:.3g} s; {plan.task_index[0]:.2g} at the start)"
    )


def choose_planner(
    robot: Robot, partition: Partition, scenario: Scenario, q0, tau_max=None, *, check_limits: bool = True
) -> tuple[str, str]:
    """``(planner, why)`` for ``planner = "auto"``.

    Args:
        robot, partition: the arm and its failure set.
        scenario: the task.
        q0: (nq,) the initial configuration.
        tau_max: a torque bound [N m] asked for on the command line, or ``None``.
        check_limits: plan the exact first-order plan (about a second) and pick ``ocp``
            when it leaves a joint's position range (the OCP's barrier keeps joints inside);
            ``False`` skips that (event runs, whose nominal run must be first-order).

    Returns:
        ``("exact", why)`` where every passive joint conserves its generalized momentum, the
        task is first-order (a ``plan`` task without a torque bound) and the exact plan, as
        planned, stays inside every joint's range and meets every target
        (:func:`planned_misses`), or else does so with joint-limit weighted least-norm
        rates (:mod:`fsjf.motion.joint_range`; the weighted plan is then the one run);
        or leaves it on a task with ee orientation rows (measured on track-ee, joint 1, auto
        at 100 knots: CSQP ends infeasible, gap norm 16, and its soft-only fallback leaves
        the path by 1.5 m and the orientation path by 92 deg, against 0.54 m and 21.9 deg
        for the exact plan); ``("ocp", why)`` otherwise: the constrained optimal-control
        plan (hard joint range, ee tube and terminal targets,
        :mod:`fsjf.scenarios.planners.ocp_hard`).
        PD scenarios keep their PD law (``"exact"``, eq 56), with eq 78's joint-range
        null-space term (:mod:`fsjf.scenarios.planners.pd_task`).

    ``task-pd`` is never chosen: it met regulate-passive (joints 1 and 4) but diverged at a
    dynamic singularity of its row stack on track-ee-and-regulate with joint 4 passive
    (:mod:`fsjf.motion.task_pd`, "Where it fails").
    """
    return choose_planner_with_plan(robot, partition, scenario, q0, tau_max, check_limits=check_limits)[:2]


def choose_planner_with_plan(
    robot: Robot, partition: Partition, scenario: Scenario, q0, tau_max=None, *, check_limits: bool = True
) -> tuple[str, str, Plan | None]:
    """:func:`choose_planner`'s ``(planner, why)`` and the exact first-order plan it made to
    check the joint ranges (``None`` where it made none; the joint-limit weighted one where
    that is the plan chosen), so the caller need not plan again."""
    if scenario.kind == "pd":
        return "exact", AUTO_PD_REASON, None
    if tau_max is not None or "tau_max_Nm" in scenario.ocp:
        return "ocp", "a torque bound is asked for, which a first-order plan cannot honour", None
    check = first_order_coupling(robot, partition, q0, "exact")
    if not check.exists:
        return "ocp", f"no exact first-order plan ({check.reason})", None
    why = "every passive joint conserves its generalized momentum: the exact first-order relation holds"
    if not check_limits:
        return "exact", why, None
    rows, task_velocity, _, trajectory = build_task(robot, partition, scenario, q0)
    try:
        plan = scenario_first_order_plan(robot, partition, scenario, q0, rows, task_velocity, "exact")
    except NoExactFirstOrderRelation as exc:
        return "ocp", f"the exact first-order relation is lost along the plan ({exc})", None
    outside = plan_leaves_joint_range(robot, plan)
    misses = planned_misses(robot, partition, scenario, plan, trajectory)
    if outside is None and not misses:
        return "exact", why + ", and its plan stays inside every joint's range and meets every target", plan
    if outside is None:
        outside = f"the exact first-order plan stays inside every joint's range, but misses {', '.join(misses)} as planned"
    if not plan.limit_weighting:  # the redundancy may keep the joints inside: weighted least norm
        weighted = scenario_first_order_plan(
            robot, partition, scenario, q0, rows, task_velocity, "exact", limit_weighting=True
        )
        weighted_outside = plan_leaves_joint_range(robot, weighted, "the joint-limit weighted plan")
        misses = planned_misses(robot, partition, scenario, weighted, trajectory)
        if weighted_outside is None and not misses:
            return (
                "exact",
                (
                    f"{why}; {outside}, but with joint-limit weighted least-norm rates (Chan and Dubey "
                    "1995, fsjf.motion.joint_range) it stays inside every joint's range and, as planned, "
                    "meets every target"
                ),
                weighted,
            )
        if weighted_outside is None:
            weighted_outside = (
                f"the joint-limit weighted plan stays inside, but misses {', '.join(misses)} as planned"
            )
        outside += f" ({weighted_outside})"
    if "ee_angular" in scenario.plan["rows"]:
        unique = unique_motion_note(robot, partition, scenario, q0, rows, task_velocity)
        return (
            "exact",
            (
                f"{why}; {outside}, but on a task with ee orientation rows the constrained optimal-control "
                "plan finds no feasible plan (measured on track-ee: CSQP gap norm 16) and its soft fallback "
                "strays further from the path, so the exact plan runs and the limits verdict judges it"
                + ("" if unique is None else f"; {unique}")
            ),
            plan,
        )
    return (
        "ocp",
        f"{outside}; the constrained optimal-control planner holds the joint range and the targets as hard constraints",
        plan,
    )
