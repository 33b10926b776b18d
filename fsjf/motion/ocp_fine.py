"""Finer knots for a constrained plan whose RK4 knots do not conserve momentum.

One RK4 step per knot does not conserve the system's momentum, which the physics does
exactly: at 0.8 s knots a plan can move the system CoM by tens of cm
(:func:`fsjf.sim.knot_defects.knot_defects`, ``max_com_drift_m``) while every constraint
holds on its knots, and the physics, which keeps the CoM on its line, then misses the task.
Measured on track-ee-and-regulate with joint 2 passive, the merit rescue's 50-knot plan:
CoM 26 cm off, and 30 cm off the ee line under the physics.

:func:`plan_fine` solves the same constrained task at ``knots`` knots from that plan:

1. the plan resampled onto the finer knots (:func:`resample_plan`), as the warm start of
2. a soft FDDP pass on the task's costs with the ee path and limit weights raised to at
   least :data:`FINE_PATH_WEIGHT` and :data:`FINE_LIMITS_WEIGHT` (the resampled plan is not
   a trajectory of the finer knots; the pass makes one near it), then
3. CSQP from that pass with the merit line search
   (:data:`~fsjf.motion.ocp_constrained.MERIT_PENALTY`: the filter's opened the gaps here,
   as at 50 knots).

Measured (``python scripts/bench_fine_knots.py``), 200 knots: the pass 100 iterations in
5.9 s, CoM 0.3 mm off; CSQP 150 iterations in 76.5 s, not feasible by fsjf's rule
(constraint norm 1.9e-3, gap norm 3.7e-4) but CoM 0.2 mm off, and the physics met every
target (path 0.956 cm).  With joint 3 passive: path 1.16 cm, the other targets met.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np
import pinocchio as pin

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.ocp import OcpPlan, plan_ocp
from fsjf.motion.ocp_constrained import CsqpOptions, plan_ocp_constrained
from fsjf.motion.ocp_constraints import HardConstraints
from fsjf.robot.model import Robot
from fsjf.validation import as_finite_array

#: The least ee path weight of the soft pass at the finer knots (the task's: 1e2).
FINE_PATH_WEIGHT = 1e4
#: The least joint-limit weight of the soft pass (the task's: 1e4).
FINE_LIMITS_WEIGHT = 1e5
#: Iteration cap of the soft pass.
FINE_SOFT_ITERATIONS = 100
#: Iteration cap of CSQP at the finer knots.
FINE_CSQP_ITERATIONS = 150
#: Wall time [s] below which a stage is not started (:func:`plan_fine`'s CSQP, and the whole
#: stage in :mod:`fsjf.scenarios.planners.ocp_fine_task`).
MIN_FINE_STAGE_S = 1.0


def resample_plan(robot: Robot, plan: OcpPlan, times_s) -> tuple[np.ndarray, np.ndarray]:
    """``(xs (N, nx), us (N - 1, a))``: ``plan`` at the knot times ``times_s`` (N,) [s] inside
    its horizon.  Configurations are interpolated on the configuration space
    (``pin.interpolate``: the base quaternion stays a unit quaternion), velocities linearly
    (base twist LOCAL, as in the plan), torques held over each of the plan's intervals."""
    times = as_finite_array("times_s", times_s, (-1,))
    t = np.asarray(plan.t, float)
    if times.size < 2 or np.any(np.diff(times) <= 0.0) or times[0] < t[0] or times[-1] > t[-1] + 1e-9:
        raise InvalidArgumentError(
            "times_s", f"<{times.size} times>", f"at least 2 increasing times in [{t[0]:g}, {t[-1]:g}] s"
        )
    nq = plan.nq
    xs = np.zeros((times.size, plan.xs.shape[1]))
    us = np.zeros((times.size - 1, plan.us.shape[1]))
    for i, when in enumerate(times):
        k = min(int(np.searchsorted(t, when, side="right")) - 1, len(t) - 2)
        s = min(max((when - t[k]) / (t[k + 1] - t[k]), 0.0), 1.0)
        xs[i, :nq] = pin.interpolate(robot.model, plan.xs[k, :nq], plan.xs[k + 1, :nq], s)
        xs[i, nq:] = (1.0 - s) * plan.xs[k, nq:] + s * plan.xs[k + 1, nq:]
        if i < len(us):
            us[i] = plan.us[k]
    return xs, us


@dataclass(frozen=True)
class FinePlan:
    """The outcome of :func:`plan_fine`.

    Attributes:
        knots: the finer knot count.
        soft: the soft FDDP pass's plan, or ``None`` where the budget left none.
        plan: CSQP's plan at the finer knots, or ``None`` where the budget left none.
        wall_s: both stages' wall time [s].
        stopped: why a stage did not run (the budget), else ``None``.
    """

    knots: int
    soft: OcpPlan | None
    plan: OcpPlan | None
    wall_s: float
    stopped: str | None = None

    def as_dict(self) -> dict:
        """JSON-ready: ``summary["ocp"]["fine"]``'s solves."""
        return {
            "knots": self.knots,
            "soft": None if self.soft is None else self.soft.status.as_dict(),
            "csqp": None if self.plan is None else self.plan.status.as_dict(),
            "wall_s": self.wall_s,
            "stopped": self.stopped,
        }


def plan_fine(
    robot: Robot,
    partition: Partition,
    q0,
    v0,
    coarse: OcpPlan,
    hard: HardConstraints,
    knots: int,
    *,
    max_wall_s: float | None = None,
) -> FinePlan:
    """The constrained task of ``coarse`` (a plan of :func:`~fsjf.motion.ocp_two_stage.
    plan_two_stage`, feasible or not) solved again at ``knots`` knots from it (module
    docstring), within ``max_wall_s`` [s] for both stages (``None``: no budget)."""
    if isinstance(knots, bool) or not isinstance(knots, (int, np.integer)) or knots <= coarse.task.knots:
        raise InvalidArgumentError(
            "knots", knots, f"a whole number of knots > the plan's {coarse.task.knots}"
        )
    if max_wall_s is not None and not float(as_finite_array("max_wall_s", max_wall_s, ())) > 0.0:
        raise InvalidArgumentError("max_wall_s", max_wall_s, "a time > 0 s, or None")
    start = time.perf_counter()

    def left() -> float | None:
        return None if max_wall_s is None else float(max_wall_s) - (time.perf_counter() - start)

    task = dataclasses.replace(coarse.task, knots=int(knots), knot_interval_s=None, max_wall_s=max_wall_s)
    weights = dataclasses.replace(
        task.weights,
        ee_path=max(task.weights.ee_path, FINE_PATH_WEIGHT),
        limits=max(task.weights.limits, FINE_LIMITS_WEIGHT),
    )
    soft_task = dataclasses.replace(task, weights=weights, max_iterations=FINE_SOFT_ITERATIONS)
    soft = plan_ocp(robot, partition, q0, v0, soft_task, warm_start=resample_plan(robot, coarse, task.times))
    budget = left()
    if budget is not None and budget < MIN_FINE_STAGE_S:
        stopped = f"the wall-time budget ran out before CSQP at {knots} knots"
        return FinePlan(int(knots), soft, None, time.perf_counter() - start, stopped)
    options = CsqpOptions(max_iterations=FINE_CSQP_ITERATIONS, filter_line_search=False, max_wall_s=budget)
    plan = plan_ocp_constrained(robot, partition, q0, v0, task, hard, warm_start=soft, options=options)
    return FinePlan(int(knots), soft, plan, time.perf_counter() - start)


__all__ = [
    "FINE_CSQP_ITERATIONS",
    "FINE_LIMITS_WEIGHT",
    "FINE_PATH_WEIGHT",
    "FINE_SOFT_ITERATIONS",
    "MIN_FINE_STAGE_S",
    "FinePlan",
    "plan_fine",
    "resample_plan",
]
