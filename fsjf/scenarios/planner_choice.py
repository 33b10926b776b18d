"""Which planner ``planner = "auto"`` runs, and why (issue 12)."""

from __future__ import annotations

from fsjf.coupling.first_order import first_order_coupling
from fsjf.coupling.partition import Partition
from fsjf.robot.model import Robot
from fsjf.scenarios.spec import Scenario

#: Every planner a scenario may be run with.
PLANNERS = ("auto", "ocp", "exact", "paper", "task-pd", "ocp+task-pd")


def choose_planner(
    robot: Robot, partition: Partition, scenario: Scenario, q0, tau_max=None
) -> tuple[str, str]:
    """``(planner, why)`` for ``planner = "auto"``.

    Args:
        robot, partition: the arm and its failure set.
        scenario: the task.
        q0: (nq,) the initial configuration.
        tau_max: a torque bound [N m] asked for on the command line, or ``None``.

    Returns:
        ``("exact", why)`` where every passive joint conserves its generalized momentum and
        the task is first-order (a ``plan`` task without a torque bound); ``("ocp", why)``
        otherwise; PD scenarios keep their PD law (``"exact"``, eq 56).

    ``task-pd`` is never chosen: it met regulate-passive (joints 1 and 4) but diverged at a
    dynamic singularity of its row stack on track-ee-and-regulate with joint 4 passive,
    where ``ocp`` meets the task (:mod:`fsjf.motion.task_pd`, "Where it fails").
    """
    if scenario.kind == "pd":
        return "exact", "a PD scenario: its task is the PD law of eq 82 (eq 56, exact)"
    if tau_max is not None or "tau_max_Nm" in scenario.ocp:
        return "ocp", "a torque bound is asked for, which a first-order plan cannot honour"
    check = first_order_coupling(robot, partition, q0, "exact")
    if check.exists:
        return (
            "exact",
            "every passive joint conserves its generalized momentum: the exact first-order relation holds",
        )
    return "ocp", f"no exact first-order plan ({check.reason})"
