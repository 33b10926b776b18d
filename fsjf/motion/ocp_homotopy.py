"""A hard start for the soft warm start: a homotopy (continuation) on the passive targets.

Where the soft FDDP stage of :func:`fsjf.motion.ocp_two_stage.plan_two_stage`, started
from rest, does not converge, :func:`passive_homotopy` reaches the same task along a path of
easier ones.  Each passive target is moved from the joint's start by the fractions
:data:`HOMOTOPY_FRACTIONS` of its swing: at 0 the passive cost holds the joint where it
starts, at 1 it is the task itself (its own targets, exactly).  Each step is an FDDP solve of
the same costs warm-started by the last step's plan.

Measured on the cells of the singles atlas that miss (the atlas's tasks, joint rates within
0.5 rad/s, velocity weight 1e3, each solve within the task's 120 s, no overall budget), each
passive joint swung from its start to 0 deg; joints 2 and 4 re-run with ``python
scripts/bench_hard_starts.py --passive J --target-deg T --knots 100 --only 4`` (the same
iteration counts), the others with a probe of the same steps outside the repository.  The homotopy's 30-51 s are more than
an atlas cell's constrained share (36 s of its 60 s) leaves after the solve from rest:

- track-ee-and-regulate (100 knots), joint 2 (-170 deg): from rest, FDDP stopped at its cap
  of 300 iterations at stop 9.55; along the homotopy every step converged (65, 92, 242, 158
  and 182 iterations, 30 s).  Joint 3 (150 deg): from rest 300 iterations at stop 7.8e-5;
  every step converged (949 iterations, 39 s).  Joint 5 (130 deg): from rest stop 0.62; the
  last two steps converged (51 s).  Joint 6: the last step did not converge (stop 2e-8).
  Joint 4 to -135 deg (issue 23's hard case, ``--passive 4 --target-deg -135``) converges
  from rest (215 iterations), so the homotopy does not run there;
- regulate-fixed-attitude (50 knots), joints 2, 3 and 6: the last step (the task itself)
  converged on none of them (stops 1.7, 1.2e-7 and 0.76 at the 300-iteration cap).

**It bought no feasible plan.**  CSQP from each converged homotopy plan ended infeasible
after its 50 iterations, with open dynamics gaps: the ee box broken by 2.1 cm (joint 2),
9.7 cm (3) and 0.90 m (5); from joint 4's plan from rest (-135 deg), by 0.56 m.  A converged soft plan is the
optimum of the soft costs, not a feasible plan (on joint 2 it left the 1 cm line by 17 cm
and joint 6 passed 180 deg by 2.9 deg), and the homotopy repairs the warm start, not the
constraints.  So it is not the default (:data:`~fsjf.motion.ocp_spec.HARD_STARTS`):
``[ocp] hard_start = "homotopy"`` turns it on.

State ``x = [q (nq), v (nv)]`` (free-flyer layout); angles [rad] (a prismatic passive
joint's target [m]); times [s].
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.ocp import OcpPlan, OcpTask, check_ocp_inputs, plan_ocp, time_left_s
from fsjf.robot.model import Robot
from fsjf.validation import as_finite_array

#: The fractions of each passive joint's swing (target - start) that the steps aim at, in
#: order; the last is 1 (the task itself).
HOMOTOPY_FRACTIONS = (0.0, 0.25, 0.5, 0.75, 1.0)
#: The least wall time [s] a step must have left to start (one FDDP chunk at 100 knots).
MIN_STEP_WALL_S = 1.0


@dataclass
class HomotopyStart:
    """What :func:`passive_homotopy` did.

    Attributes:
        steps: one dict per step solved: ``fraction``, ``passive_targets_rad`` {joint:
            target [rad, or m for a prismatic joint]}, ``converged``, ``iterations``, ``stop``
            (FDDP's stopping value), ``wall_s`` [s] and the solver's ``message``.
        plan: the plan of the last step solved (its ``task`` has that step's targets: the
            task's own where ``complete``), or ``None`` where none ran.
        complete: whether the last step solved was the task itself (fraction 1).
        stopped: why the homotopy stopped before fraction 1 (the wall-time budget), else ``None``.
    """

    steps: list = field(default_factory=list)
    plan: OcpPlan | None = None
    complete: bool = False
    stopped: str | None = None

    @property
    def converged(self) -> bool:
        """Whether the task itself (fraction 1) was reached and its FDDP solve converged."""
        return self.complete and self.plan is not None and bool(self.plan.status.converged)

    @property
    def wall_s(self) -> float:
        """Wall time [s] of every step."""
        return float(sum(s["wall_s"] for s in self.steps))

    @property
    def iterations(self) -> int:
        """FDDP iterations of every step."""
        return int(sum(s["iterations"] for s in self.steps))

    def as_dict(self) -> dict:
        """JSON-ready: the steps, whether the task was reached and converged, their iterations
        and wall time [s], and ``stopped``."""
        return {
            "fractions": [s["fraction"] for s in self.steps],
            "steps": list(self.steps),
            "complete": bool(self.complete),
            "converged": self.converged,
            "iterations": self.iterations,
            "wall_s": self.wall_s,
            "stopped": self.stopped,
        }


def check_fractions(fractions) -> tuple[float, ...]:
    """``fractions`` as a tuple: finite, strictly increasing, within [0, 1], ending at 1."""
    arr = as_finite_array("fractions", fractions, (-1,))
    if arr.size == 0 or not np.all(np.diff(arr) > 0) or arr[0] < 0.0 or arr[-1] != 1.0:
        raise InvalidArgumentError(
            "fractions",
            list(np.asarray(fractions).ravel()),
            "strictly increasing fractions in [0, 1], the last 1",
        )
    return tuple(float(f) for f in arr)


def passive_homotopy(
    robot: Robot,
    partition: Partition,
    q0,
    v0,
    task: OcpTask,
    *,
    fractions=HOMOTOPY_FRACTIONS,
    deadline: float | None = None,
) -> HomotopyStart:
    """Solve ``task`` by FDDP along the homotopy on its passive targets (module docstring).

    ``q0`` (nq,), ``v0`` (nv,): the start; the swing of passive joint j is
    ``task.passive_targets_rad[j] - q0[robot.q_index(j)]``.  ``fractions``: the steps
    (:func:`check_fractions`).  ``deadline``: a ``time.perf_counter()`` value; no step starts
    with less than :data:`MIN_STEP_WALL_S` left, and each gets what is left (within the
    task's own ``max_wall_s``).

    Raises:
        InvalidArgumentError: a task without passive targets, bad ``fractions``, and what
            :func:`fsjf.motion.ocp.plan_ocp` raises.
    """
    if not task.passive_targets_rad:
        raise InvalidArgumentError("task.passive_targets_rad", {}, "at least one passive target to move")
    steps = check_fractions(fractions)
    q0, v0 = check_ocp_inputs(robot, partition, q0, v0, task)
    start = {j: float(q0[robot.q_index(j)]) for j in task.passive_targets_rad}
    out = HomotopyStart()
    warm = None
    for fraction in steps:
        left = time_left_s(deadline, MIN_STEP_WALL_S)
        if left == 0.0:
            out.stopped = f"the wall-time budget ran out before the step at {fraction:g} of the swing"
            break
        budget = task.max_wall_s if left is None else min(left, task.max_wall_s or math.inf)
        targets = (
            dict(task.passive_targets_rad)
            if fraction == 1.0
            else {j: start[j] + fraction * (t - start[j]) for j, t in task.passive_targets_rad.items()}
        )
        step_task = dataclasses.replace(task, passive_targets_rad=targets, max_wall_s=budget)
        plan = plan_ocp(robot, partition, q0, v0, step_task, warm_start=warm)
        status = plan.status
        out.steps.append({
            "fraction": fraction,
            "passive_targets_rad": {str(j): float(t) for j, t in targets.items()},
            "converged": bool(status.converged), "iterations": int(status.iterations),
            "stop": float(status.stop), "wall_s": float(status.wall_s), "message": status.message,
            "stopped_by_budget": bool(status.stopped_by_budget),
        })  # fmt: skip
        out.plan, out.complete = plan, fraction == 1.0
        warm = (plan.xs, plan.us)
    return out


__all__ = ["HOMOTOPY_FRACTIONS", "MIN_STEP_WALL_S", "HomotopyStart", "check_fractions", "passive_homotopy"]
