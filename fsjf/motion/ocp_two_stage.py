"""The two-stage constrained solve of issue 23: a soft FDDP warm start, CSQP from it, and
the merit rescue.

:func:`plan_two_stage`:

1. a soft FDDP solve (:func:`fsjf.motion.ocp.plan_ocp`) with a joint-velocity cost of at
   least :data:`WARM_VELOCITY_WEIGHT` (without one, FDDP spins joint 7 like a reaction
   wheel: -4655 deg at 210 rad/s on track-ee-and-regulate); optionally a homotopy on the
   passive targets where it does not converge (:mod:`fsjf.motion.ocp_homotopy`);
2. CSQP from that plan, with the filter line search
   (:func:`fsjf.motion.ocp_constrained.plan_ocp_constrained`);
3. where that plan is infeasible, the **merit rescue**: CSQP again from the same soft plan,
   with the merit line search and a penalty of
   :data:`~fsjf.motion.ocp_constrained.MERIT_PENALTY` on the gaps and the constraint
   violations, for up to :data:`RESCUE_ITERATIONS` iterations.

Why the rescue (``python scripts/bench_csqp_line_search.py``, numbers in
``docs/planners.md``): on the cells it rescues, the filter accepts every full step while
each QP stops at its ADMM cap, and the gaps open; the merit search with a large penalty
closes them.  It is not the first solve: the filter is faster where it works (on the
paper's 5.1.3, joint 1 passive, 17 iterations against the merit search's 21-22), and the
cells it solves keep the solve they had.

State ``x = [q (nq), v (nv)]``; torques [N m]; times [s]; angles [rad].
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.ocp import OcpPlan, OcpTask, plan_ocp
from fsjf.motion.ocp_constrained import CsqpOptions, plan_ocp_constrained
from fsjf.motion.ocp_constraints import HardConstraints
from fsjf.motion.ocp_homotopy import HomotopyStart, passive_homotopy
from fsjf.motion.ocp_spec import HARD_STARTS
from fsjf.robot.model import Robot
from fsjf.validation import as_finite_array

#: Least joint-velocity weight of the soft warm start (issue 23's w_v).
WARM_VELOCITY_WEIGHT = 1e3
#: Least SQP iteration cap of the merit rescue: it took about 200 where it closed the gaps
#: at 50 knots, 120-300 at 100 knots.
RESCUE_ITERATIONS = 300


def rescue_iterations(options: CsqpOptions | None) -> int:
    """The merit rescue's SQP iteration cap: ``options.max_iterations`` or
    :data:`RESCUE_ITERATIONS`, the larger."""
    return max((CsqpOptions() if options is None else options).max_iterations, RESCUE_ITERATIONS)


@dataclass(frozen=True, eq=False)
class TwoStagePlan:
    """The two stages of :func:`plan_two_stage`: ``soft`` (FDDP: the warm start CSQP ran
    from) and ``plan`` (CSQP, the one to run); ``homotopy``: the hard start
    (:func:`~fsjf.motion.ocp_homotopy.passive_homotopy`) where one ran, and ``from_rest``
    the soft solve from rest that did not converge (``None`` where no homotopy ran);
    ``filter_plan`` and ``rescue_plan``: where the merit rescue ran, the filter line search's
    infeasible CSQP plan and the rescue's (``plan`` is one of them: the rescue's where it is
    feasible or its gap norm is finite and smaller, or the filter's is NaN after an abort)."""

    soft: OcpPlan
    plan: OcpPlan
    hard: HardConstraints
    homotopy: HomotopyStart | None = None
    from_rest: OcpPlan | None = None
    filter_plan: OcpPlan | None = None
    rescue_plan: OcpPlan | None = None

    def __post_init__(self) -> None:
        if (self.filter_plan is None) != (self.rescue_plan is None):
            raise InvalidArgumentError(
                "filter_plan / rescue_plan",
                (self.filter_plan, self.rescue_plan),
                "both given (a rescue ran) or neither",
            )
        if (self.homotopy is None) != (self.from_rest is None):
            raise InvalidArgumentError(
                "homotopy / from_rest",
                (self.homotopy, self.from_rest),
                "both given (a hard start ran) or neither",
            )

    @property
    def wall_s(self) -> float:
        """Every solve's wall time [s]: the soft solve from rest, the homotopy, CSQP (and its rescue)."""
        first = self.soft if self.from_rest is None else self.from_rest
        extra = 0.0 if self.homotopy is None else self.homotopy.wall_s
        csqp = [self.plan] if self.filter_plan is None else [self.filter_plan, self.rescue_plan]
        return first.status.wall_s + extra + sum(c.status.wall_s for c in csqp)

    def rescue(self) -> dict:
        """JSON-ready: whether the merit rescue ran, both CSQP solves' statuses where it did
        (``filter``, ``merit``), and which of the two is ``plan`` (``chosen``)."""
        if self.filter_plan is None:
            return {"ran": False}
        chosen = "filter" if self.plan is self.filter_plan else "merit"
        return {
            "ran": True,
            "filter": self.filter_plan.status.as_dict(),
            "merit": self.rescue_plan.status.as_dict(),
            "chosen": chosen,
        }

    @property
    def warm_start_from(self) -> str:
        """Which plan CSQP ran from: ``"homotopy"`` (the homotopy's) or ``"rest"`` (the soft solve from rest's)."""
        return "rest" if self.homotopy is None or self.soft is self.from_rest else "homotopy"

    def hard_start(self) -> dict:
        """JSON-ready: which warm start CSQP ran from (:attr:`warm_start_from`), the soft
        solve from rest and the homotopy's steps (where one ran)."""
        if self.homotopy is None:
            return {"warm_start_from": "rest"}
        return {
            "warm_start_from": self.warm_start_from,
            "from_rest": self.from_rest.status.as_dict(),
            "homotopy": self.homotopy.as_dict(),
        }

    def as_dict(self) -> dict:
        """JSON-ready facts of both stages (solver statuses), the hard start and the constraints."""
        return {
            "warm_start": self.soft.status.as_dict(),
            "hard_start": self.hard_start(),
            "csqp": self.plan.status.as_dict(),
            "rescue": self.rescue(),
            "constraints": self.hard.as_dict(),
            "wall_s": self.wall_s,
        }


#: The least wall time [s] the CSQP stage gets when the soft stage used up the budget (one
#: iteration at 100 knots takes about 0.5-2 s here): it then stops at once, with its status.
MIN_STAGE_WALL_S = 1.0


def plan_two_stage(
    robot: Robot,
    partition: Partition,
    q0,
    v0,
    task: OcpTask,
    hard: HardConstraints,
    *,
    warm_velocity_weight: float = WARM_VELOCITY_WEIGHT,
    options: CsqpOptions | None = None,
    hard_start: str = "rest",
    rescue: bool = True,
) -> TwoStagePlan:
    """Soft FDDP on ``task`` with its velocity weight raised to at least
    ``warm_velocity_weight``, then CSQP from that plan on the same costs plus ``hard``
    (module docstring).  Measured on track-ee-and-regulate (50 knots), keeping the velocity
    cost in the CSQP stage gave a path 0.957 cm off under the physics and joint 1 at
    -0.007 deg; CSQP on the task's own velocity weight (1e-2), 0.981 cm, and its KKT stalled.

    ``hard_start`` (one of :data:`~fsjf.motion.ocp_spec.HARD_STARTS`): ``"rest"``
    (default) starts CSQP from the soft solve from rest, converged or not; ``"homotopy"``
    runs, where that solve did not converge and the task has passive targets, the homotopy
    on those targets (:func:`fsjf.motion.ocp_homotopy.passive_homotopy`), and CSQP starts
    from its plan where that converged (else from the one from rest).  It is not the
    default because it bought no feasible plan where it was measured (the module docstring
    of :mod:`fsjf.motion.ocp_homotopy`), and it spends the budget CSQP and the tube search
    would use.

    ``rescue`` (default on): where CSQP with the filter line search ends infeasible, run it
    again from the same soft plan with the merit line search (module docstring).

    The CSQP stage runs even when the soft stage did not converge (its status says so);
    ``result.plan.status.converged`` is the verdict on the plan.  ``options.max_wall_s`` is
    the budget of every stage: the homotopy and CSQP get what the earlier ones left (CSQP at
    least :data:`MIN_STAGE_WALL_S`; the rescue runs only where that much is left).
    """
    w = float(as_finite_array("warm_velocity_weight", warm_velocity_weight, ()))
    if not w >= 0.0:
        raise InvalidArgumentError("warm_velocity_weight", warm_velocity_weight, "a weight >= 0")
    if not isinstance(hard, HardConstraints):
        raise InvalidArgumentError("hard", hard, "a HardConstraints")
    if hard_start not in HARD_STARTS:
        raise InvalidArgumentError("hard_start", hard_start, f"one of {', '.join(HARD_STARTS)}")
    budget = None if options is None else options.max_wall_s
    weights = dataclasses.replace(task.weights, velocity=max(task.weights.velocity, w))
    warm_task = dataclasses.replace(task, weights=weights)
    if budget is not None:  # the soft solve from rest gets at most the whole budget
        own = budget if task.max_wall_s is None else min(budget, task.max_wall_s)
        warm_task = dataclasses.replace(warm_task, max_wall_s=own)
    soft = plan_ocp(robot, partition, q0, v0, warm_task)
    spent = soft.status.wall_s
    homotopy, from_rest = None, None
    if hard_start == "homotopy" and not soft.status.converged and task.passive_targets_rad:
        deadline = None if budget is None else time.perf_counter() + float(budget) - spent
        homotopy, from_rest = passive_homotopy(robot, partition, q0, v0, warm_task, deadline=deadline), soft
        spent += homotopy.wall_s
        if homotopy.converged:
            soft = homotopy.plan
    if budget is not None:  # CSQP gets what the earlier solves left
        options = dataclasses.replace(options, max_wall_s=max(float(budget) - spent, MIN_STAGE_WALL_S))
    plan = plan_ocp_constrained(robot, partition, q0, v0, warm_task, hard, warm_start=soft, options=options)
    filter_plan = merit = None
    if rescue and not plan.status.feasible and (options is None or options.filter_line_search):
        left = None if budget is None else float(budget) - spent - plan.status.wall_s
        if left is None or left >= MIN_STAGE_WALL_S:
            filter_plan, merit = (
                plan,
                _merit_rescue((robot, partition, q0, v0, warm_task, hard), soft, options, left),
            )
            gap, filter_gap = merit.status.gap_norm, filter_plan.status.gap_norm
            if merit.status.feasible or (math.isfinite(gap) and not filter_gap <= gap):
                plan = merit
    return TwoStagePlan(soft, plan, hard, homotopy, from_rest, filter_plan, merit)


def _merit_rescue(problem_args: tuple, soft: OcpPlan, options, max_wall_s) -> OcpPlan:
    """CSQP on ``problem_args`` = (robot, partition, q0, v0, task, hard) from the ``soft``
    plan with the merit line search (``options.merit_penalty``, :func:`rescue_iterations`,
    ``max_wall_s`` [s] or ``None``)."""
    merit_options = dataclasses.replace(
        CsqpOptions() if options is None else options,
        filter_line_search=False,
        max_iterations=rescue_iterations(options),
        max_wall_s=max_wall_s,
    )
    return plan_ocp_constrained(*problem_args, warm_start=soft, options=merit_options)


__all__ = [
    "MIN_STAGE_WALL_S",
    "RESCUE_ITERATIONS",
    "WARM_VELOCITY_WEIGHT",
    "TwoStagePlan",
    "plan_two_stage",
    "rescue_iterations",
]
