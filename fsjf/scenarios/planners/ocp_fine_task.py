"""``[ocp] fine_knots`` / ``fsjf run --fine-knots N``: the constrained plan solved again at
finer knots where its own knots do not conserve momentum (:mod:`fsjf.motion.ocp_fine`).

Opt-in, and after the two-stage solve of :mod:`fsjf.scenarios.planners.ocp_hard`: where the
plan that would run (CSQP's, its nearly feasible last iterate, or the smallest feasible
tube's; else CSQP's last iterate) is
coarse for its motion (:attr:`fsjf.sim.knot_defects.KnotDefects.coarse`: a joint defect
above 0.1 deg, or the plan's CoM more than 1 cm off the line the physics keeps it on),
:func:`~fsjf.motion.ocp_fine.plan_fine` solves the task at ``fine_knots`` knots from it in
what is left of the budget.  The finer plan runs where it is not coarse itself, whether or
not it meets every constraint to fsjf's rule (a warning then gives its violations): the
physics judges it, target by target, as any plan.  Measured on track-ee-and-regulate with
joint 2 passive (``fsjf run track-ee-and-regulate --passive 2 --knots 50 --fine-knots 200
--max-wall-s 400``, the run's own budget given room): met, where the 50-knot plan missed the
path by 30 cm.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.motion.ocp import OcpPlan
from fsjf.motion.ocp_fine import MIN_FINE_STAGE_S, FinePlan, plan_fine
from fsjf.robot.model import Robot
from fsjf.scenarios.planners.ocp_hard import HardPlan
from fsjf.sim.knot_defects import KnotDefects, knot_defects


@dataclass(frozen=True)
class FineStage:
    """What ``fine_knots`` did.

    Attributes:
        knots: the finer knot count asked for.
        coarse_defects: the knot defects of the plan it started from.
        fine: the :class:`~fsjf.motion.ocp_fine.FinePlan`, or ``None`` where it did not run.
        fine_defects: the finer plan's knot defects, or ``None``.
        chosen: whether the finer plan runs.
        reason: why it runs or does not, in words.
        started_from: the plan it starts from, in words (the constrained plan that would run,
            or CSQP's infeasible last iterate where none would).
    """

    knots: int
    coarse_defects: KnotDefects
    fine: FinePlan | None
    fine_defects: KnotDefects | None
    chosen: bool
    reason: str
    started_from: str = ""

    @property
    def plan(self) -> OcpPlan | None:
        """The finer plan where it runs, else ``None``."""
        return self.fine.plan if self.chosen and self.fine is not None else None

    def as_dict(self) -> dict:
        """JSON-ready: ``summary["ocp"]["fine"]``."""
        return {
            "knots": self.knots,
            "ran": self.fine is not None,
            "chosen": self.chosen,
            "reason": self.reason,
            "started_from": self.started_from,
            "coarse_max_com_drift_m": self.coarse_defects.max_com_drift_m,
            "fine_max_com_drift_m": None if self.fine_defects is None else self.fine_defects.max_com_drift_m,
            **({} if self.fine is None else self.fine.as_dict()),
        }


def fine_stage(
    robot: Robot,
    partition: Partition,
    q0: np.ndarray,
    hard: HardPlan,
    knots: int,
    max_wall_s: float | None,
) -> FineStage:
    """The module docstring's stage after ``hard`` (:func:`~fsjf.scenarios.planners.ocp_hard.
    plan_hard`), within ``max_wall_s`` [s] (``None``: no budget)."""
    start = hard.runnable_plan or hard.stages.plan
    origin = "the constrained plan" if hard.runnable_plan is not None else "CSQP's last iterate (infeasible)"
    otherwise = (
        f"the {start.task.knots}-knot plan runs"
        if hard.runnable_plan is not None
        else "the soft-only plan runs"
    )
    defects = knot_defects(robot, partition, start)
    if not defects.coarse:
        return FineStage(
            knots, defects, None, None, False, "the plan's knots are not coarse for its motion", origin
        )
    if knots <= start.task.knots:
        why = f"{knots} fine knots are not more than the plan's {start.task.knots}"
        return FineStage(knots, defects, None, None, False, why, origin)
    if max_wall_s is not None and max_wall_s < MIN_FINE_STAGE_S:
        why = f"the OCP's wall-time budget ran out before the {knots}-knot stage: {otherwise}"
        return FineStage(knots, defects, None, None, False, why, origin)
    fine = plan_fine(
        robot, partition, q0, np.zeros(robot.nv), start, hard.stages.hard, knots, max_wall_s=max_wall_s
    )
    if fine.plan is None:
        return FineStage(
            knots, defects, fine, None, False, f"{fine.stopped or 'no finer plan'}: {otherwise}", origin
        )
    fine_defects = knot_defects(robot, partition, fine.plan)
    drift = (100.0 * defects.max_com_drift_m, 100.0 * fine_defects.max_com_drift_m)
    if fine_defects.coarse:
        why = (
            f"the {knots}-knot plan is coarse too (CoM {drift[1]:.3g} cm off its line, largest joint defect "
            f"{fine_defects.max_angle_deg:.3g} deg): {otherwise}"
        )
        return FineStage(knots, defects, fine, fine_defects, False, why, origin)
    status = fine.plan.status
    why = (
        f"{origin} at {start.task.knots} knots is coarse for its motion (CoM {drift[0]:.3g} cm off the line the "
        f"physics keeps it on, largest joint defect {defects.max_angle_deg:.3g} deg), so the {knots}-knot plan "
        f"runs (CoM {drift[1]:.3g} cm off; CSQP {status.iterations} iterations, {status.wall_s:.1f} s"
    )
    if not status.feasible:
        worst = max(
            ((v, k) for k, v in status.violations.items() if k != "ee_path_norm_m"), default=(0.0, None)
        )
        broken = f"{worst[1]} by {worst[0]:.3g}, " if worst[1] is not None and worst[0] > 0.0 else ""
        why += (
            f"; it does not meet every constraint to fsjf's rule: {broken}gap norm {status.gap_norm:.2g}; "
            "the physics judges it"
        )
    return FineStage(knots, defects, fine, fine_defects, True, why + ")", origin)


__all__ = ["FineStage", "fine_stage"]
