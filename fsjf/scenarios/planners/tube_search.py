"""The smallest feasible ee path tube: where the constrained OCP cannot meet the task's
path tolerance, how wide a tube it can meet.

When CSQP ends without a plan that meets every hard constraint
(:func:`fsjf.scenarios.planners.ocp_hard.plan_hard`) on a task with an ee path tube,
:func:`search_tube` solves it again with only the tube widened, to each of
:data:`TUBE_FACTORS` x the path tolerance in turn (2, 5 and 10 x), each from the same soft
FDDP warm start, and stops at the first that is feasible.  Every other constraint stays as
it was: the joint range, the rates, the torques, the terminal targets and rest.

How an operator reads the answer (``summary["ocp"]["smallest_feasible_tube_m"]``):

- a number, e.g. 0.05 m for a 1 cm tolerance: the arm can do the task inside its joint
  range and meet its terminal targets, but only if the ee may leave the path by up to that
  much (the tube is the ee box of :data:`~fsjf.motion.ocp_constraints.EE_BOX_FRACTION` x
  the tube, so the plan's own deviation is at most ``sqrt(3) x 0.55 = 0.95`` x it).  That
  plan is the one that runs; the physics still judges it against the task's own tolerance,
  so the run is ``task_met: false`` with the path target missed, by a measured amount.
  The tube holds at the knots: between them the executed ee drifts (about 5 % of the tube
  on 100 knots over 40 s; 47 % on 20 knots, measured 1.47 mm for a 1 mm tube), so the
  physics' deviation, in the verdict, is the number to quote for the executed run;
- ``None``: not even the widest tube gave a feasible plan; ``tube_search`` lists each
  attempt and ``constrained_failure`` says what failed (the warm start, the QP iteration
  cap, a constraint never met), or that the wall-time budget ran out first.

The factors are a ladder, not a bisection: each rung costs a CSQP solve (1-40 s at 50-100
knots), and the three rungs tell an operator the order of magnitude the task needs.  Each
rung has the whole SQP iteration cap: capped at 25, the 5 x rung of a 0.2 mm tube on 20
knots (feasible at 50 iterations) ended with gaps of 3.6.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.motion.ocp import OcpPlan, OcpTask, time_left_s
from fsjf.motion.ocp_constrained import CsqpOptions, plan_ocp_constrained
from fsjf.motion.ocp_constraints import HardConstraints
from fsjf.motion.ocp_two_stage import MIN_STAGE_WALL_S
from fsjf.robot.model import Robot

#: The tube widths tried, as multiples of the task's path tolerance, smallest first.
TUBE_FACTORS = (2.0, 5.0, 10.0)


@dataclass
class TubeSearch:
    """What :func:`search_tube` found.

    Attributes:
        tolerance_m: the task's own path tolerance [m].
        attempts: one dict per rung tried: ``factor``, ``tube_m`` [m], ``feasible``,
            ``iterations``, ``kkt``, ``wall_s`` [s] and the CSQP ``message``.
        plan: the feasible plan of the smallest tube (``None`` where none was feasible).
        hard: the constraints of that plan (the widened tube), or ``None``.
        stopped: why the search stopped before the widest rung without a feasible plan
            (the wall-time budget), else ``None``.
    """

    tolerance_m: float
    attempts: list = field(default_factory=list)
    plan: OcpPlan | None = None
    hard: HardConstraints | None = None
    stopped: str | None = None

    @property
    def smallest_feasible_tube_m(self) -> float | None:
        """The smallest tube [m] with a feasible plan, or ``None``."""
        return None if self.hard is None else float(self.hard.ee_path_tolerance_m)

    def as_dict(self) -> dict:
        """JSON-ready: ``smallest_feasible_tube_m``, the tolerance, the attempts and ``stopped``."""
        return {
            "smallest_feasible_tube_m": self.smallest_feasible_tube_m,
            "tube_tolerance_m": self.tolerance_m,
            "tube_search": list(self.attempts),
            "tube_search_stopped": self.stopped,
        }

    def summary_line(self) -> str:
        """One sentence for a warning: the smallest feasible tube, or that none was."""
        tried = ", ".join(f"{a['tube_m']:.3g} m" for a in self.attempts) or "no tube"
        if self.plan is not None:
            return (
                f"the smallest feasible ee path tube is {self.smallest_feasible_tube_m:.3g} m "
                f"({self.smallest_feasible_tube_m / self.tolerance_m:g} x the {self.tolerance_m:.3g} m tolerance; "
                f"tried {tried}); its plan runs, inside the joint range, and the physics judges it "
                "against the task's own tolerance"
            )
        why = f" ({self.stopped})" if self.stopped else ""
        return f"no widened ee path tube gave a feasible plan (tried {tried}){why}"


def search_tube(
    robot: Robot,
    partition: Partition,
    q0,
    task: OcpTask,
    hard: HardConstraints,
    warm_start: OcpPlan,
    *,
    options: CsqpOptions | None = None,
    deadline: float | None = None,
) -> TubeSearch:
    """Re-solve ``task`` by CSQP with ``hard``'s ee tube widened to each of
    :data:`TUBE_FACTORS` x ``hard.ee_path_tolerance_m`` (module docstring), from
    ``warm_start`` (the soft stage's plan), until one is feasible.

    ``q0`` (nq,): the start (at rest).  ``deadline``: a ``time.perf_counter()`` value after
    which no rung starts; each rung's CSQP gets what is left (at least
    :data:`~fsjf.motion.ocp_two_stage.MIN_STAGE_WALL_S`).  ``hard`` must have a path
    tolerance (a task with a path)."""
    tolerance = float(hard.ee_path_tolerance_m)
    search = TubeSearch(tolerance)
    options = CsqpOptions() if options is None else options
    v0 = np.zeros(robot.nv)
    for factor in TUBE_FACTORS:
        left = time_left_s(deadline, MIN_STAGE_WALL_S)
        if left == 0.0:
            search.stopped = f"the wall-time budget ran out before the {factor:g} x tube"
            break
        rung_options = options if left is None else dataclasses.replace(options, max_wall_s=left)
        widened = dataclasses.replace(hard, ee_path_tolerance_m=factor * tolerance)
        plan = plan_ocp_constrained(
            robot, partition, q0, v0, task, widened, warm_start=warm_start, options=rung_options
        )
        status = plan.status
        search.attempts.append({
            "factor": factor, "tube_m": factor * tolerance, "feasible": bool(status.feasible),
            "iterations": int(status.iterations), "kkt": float(status.kkt), "wall_s": float(status.wall_s),
            "message": status.message, "stopped_by_budget": bool(status.stopped_by_budget),
        })  # fmt: skip
        if status.feasible:
            search.plan, search.hard = plan, widened
            break
    return search


__all__ = ["TUBE_FACTORS", "TubeSearch", "search_tube"]
