"""CSQP's last iterate, run where it is nearly feasible and its knots hold under the physics.

Where the constrained solve of :func:`fsjf.scenarios.planners.ocp_hard.plan_hard` ends
without a plan that meets every hard constraint to fsjf's rule
(:data:`~fsjf.motion.ocp_constrained.FEASIBILITY_TOLERANCE`,
:data:`~fsjf.motion.ocp_constrained.GAP_TOLERANCE`), the run used to search for a widened
tube and, where none was feasible, fall back to the soft-only plan, which breaks the
constraints by far more.  CSQP's last iterate often misses the rule only narrowly, because
the wall-time budget stopped it.  :func:`nearly_feasible` lets that iterate run instead (and
then no widened tube is searched), where all of these hold:

- the solve returned (its process did not abort);
- its dynamics gap norm (L1 over the knots) is at most :data:`NEAR_GAP_NORM` (a pre-filter);
- the robot's limits (:data:`ROBOT_LIMIT_FAMILIES`: the joint range, the rates, the torques)
  are met to feasibility's own tolerance: the physics judges each against the robot, and the
  execution clips the torques, so nothing is given there (5 % of half the joint range would
  be 9 deg);
- the task's own constraints (the ee box, the terminal passive bound, rest, the base
  attitude band) are broken by at most :data:`NEAR_VIOLATION_FRACTION` of their bound
  (:func:`relative_violation`: e.g. 5 % of the ee box's half-width, 0.275 mm for a 1 cm
  tube);
- its knots hold under the physics: :func:`fsjf.sim.knot_defects.knot_defects` runs each
  interval from the planned state and finds it not coarse (every joint within 0.1 deg of
  the next knot, the plan's CoM within 1 cm of the line the physics keeps it on).  This is
  the test that matters: a plan whose knots the physics cannot follow is no plan to track.

It runs with the gains of an FDDP backward pass about it
(:func:`fsjf.motion.ocp_gains.riccati_gains`), as a feasible CSQP plan short of its KKT test
does (CSQP's own are its last QP's).  The run is judged on every target under the physics,
as always, and its warning gives the largest violation and the gap norm.

Measured: ``fsjf run track-ee-and-regulate --passive 2`` (100 knots, the run's 120 s),
three runs: CSQP's merit rescue stopped at the budget after 190-206 iterations with the ee
box over by 4.5e-5 to 6.1e-5 m (0.8-1.1 % of its 5.5 mm half-width) and gap norms 5.2e-4
to 8.4e-4; its knots hold (CoM 1.2 mm off its line at most, joint defects 3e-4 deg); each
met every target (path 0.992-0.993 cm), where the soft-only plan left the line by 4.9 cm.
The verdict depends on the load: a fourth run stopped after 179 iterations
(:data:`NEAR_GAP_NORM`).  With joints 3 and 5 passive (a 240 s budget, the merit search
first), the iterates came as close to the rule (gap norms 6.1e-6 and 1.8e-6, constraint
norms 5.9e-6) but moved their CoM 26 and 55 cm off its line: run anyway (with CSQP's
gains), their executions left them by 1155 and 312 deg; the knot test refuses them.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.motion.ocp import OcpPlan
from fsjf.motion.ocp_constrained import FEASIBILITY_TOLERANCE
from fsjf.motion.ocp_constraints import NO_TORQUE_BOUND_NM, HardConstraints, joint_box
from fsjf.motion.ocp_gains import riccati_gains
from fsjf.robot.model import Robot
from fsjf.sim.knot_defects import KnotDefects, knot_defects

#: Largest dynamics gap norm (L1 over the knots, CSQP's ``gap_norm``) of an iterate that may
#: run.  A pre-filter only, so that the knot test (which decides, and whose physics runs
#: include every gap) is not run on iterates that are no trajectory: the filter line
#: search's diverged iterates have 0.3 to 2.  At 1e-3, one run of track-ee-and-regulate with
#: joint 2 passive was refused at 1.4e-3 (the budget stopped CSQP after 179 iterations, where
#: two others stopped after 203 and 205, at 5.5e-4 and 5.2e-4).
NEAR_GAP_NORM = 1e-2
#: Largest violation of the task's own constraints in an iterate that may run, as a fraction of the bound.
NEAR_VIOLATION_FRACTION = 0.05
#: Constraint families that are the robot's limits: an iterate that may run meets them to
#: :data:`~fsjf.motion.ocp_constrained.FEASIBILITY_TOLERANCE` (module docstring).
ROBOT_LIMIT_FAMILIES = ("joint_range", "joint_rate", "torque")


def bound_scales(robot: Robot, hard: HardConstraints, plan: OcpPlan) -> dict:
    """Each constraint family's bound (the scale of its violation; SI units), for comparing
    violations across families: half the narrowest joint range, the rate bound, the ee box's
    and the terminal passive bound's half-widths, the rest bound, the smallest finite torque
    bound, the base band's half-width."""
    lo, hi = joint_box(robot, hard)
    finite = np.abs(np.asarray(plan.tau_ub, float))
    finite = finite[finite < NO_TORQUE_BOUND_NM]
    return {
        "joint_range": float(np.min(hi - lo)) / 2.0,
        "joint_rate": hard.velocity_bound_rad_s or 1.0,
        "ee_box": hard.ee_box_fraction * (hard.ee_path_tolerance_m or 1.0),
        "passive_final": hard.terminal_fraction * (hard.passive_tolerance_rad or 1.0),
        "rest": hard.rest_tolerance_rad_s,
        "torque": float(finite.min()) if finite.size else 1.0,
        "base_attitude": hard.ee_box_fraction * (hard.base_attitude_tolerance_rad or 1.0),
    }


def worst_relative_violation(
    robot: Robot, hard: HardConstraints, plan: OcpPlan, violations: dict
) -> tuple[str | None, float]:
    """``(family, ratio)``: the family of ``plan``'s largest violation
    (:func:`~fsjf.motion.ocp_constraints.plan_violations`) relative to its bound
    (:func:`bound_scales`), and that ratio; ``(None, 0.0)`` where every bound is met."""
    scales = bound_scales(robot, hard, plan)
    ratios = {k: v / scales[k] for k, v in violations.items() if k in scales}
    worst = max(ratios, key=ratios.get, default=None)
    return (worst, ratios[worst]) if worst is not None and ratios[worst] > 0.0 else (None, 0.0)


def relative_violation(robot: Robot, hard: HardConstraints, plan: OcpPlan, violations: dict) -> float:
    """The largest violation of ``plan`` relative to its family's bound (0 where all are met):
    :func:`worst_relative_violation`'s ratio."""
    return worst_relative_violation(robot, hard, plan, violations)[1]


@dataclass(frozen=True)
class NearlyFeasible:
    """What :func:`nearly_feasible` decided.

    Attributes:
        plan: CSQP's last iterate with FDDP gains, where it runs; else ``None``.
        reason: why it runs or not, in words.
        relative_violation: its largest violation / its family's bound.
        worst: the family of that violation (``None`` where every bound is met).
        gap_norm: its dynamics gap norm (NaN where the solve aborted).
        defects: its knot defects, where the other tests passed and they were measured.
        wall_s: wall time of the check [s] (the knot defects and the FDDP gains).
    """

    plan: OcpPlan | None
    reason: str
    relative_violation: float
    worst: str | None
    gap_norm: float
    defects: KnotDefects | None = None
    wall_s: float = 0.0

    def as_dict(self) -> dict:
        """JSON-ready: ``summary["ocp"]["nearly_feasible"]``."""
        return {
            "runs": self.plan is not None,
            "reason": self.reason,
            "relative_violation": self.relative_violation,
            "worst": self.worst,
            "gap_norm": self.gap_norm if math.isfinite(self.gap_norm) else None,
            "max_com_drift_m": None if self.defects is None else self.defects.max_com_drift_m,
            "max_knot_defect_deg": None if self.defects is None else self.defects.max_angle_deg,
            "wall_s": self.wall_s,
        }


def nearly_feasible(
    robot: Robot, partition: Partition, hard: HardConstraints, plan: OcpPlan
) -> NearlyFeasible:
    """Whether CSQP's infeasible last iterate ``plan`` (its status a
    :class:`~fsjf.motion.ocp_constrained.CsqpStatus`) runs (module docstring)."""
    start = time.perf_counter()
    status = plan.status
    violations = {k: v for k, v in status.violations.items() if k != "ee_path_norm_m"}
    worst, ratio = worst_relative_violation(robot, hard, plan, violations)
    gap = float(status.gap_norm)
    facts = dict(relative_violation=ratio, worst=worst, gap_norm=gap)
    broken = "every bound met" if worst is None else f"{worst} {ratio:.3g} x its bound over"
    if status.aborted:
        return NearlyFeasible(None, f"CSQP's process aborted ({status.aborted})", **facts)
    if not gap <= NEAR_GAP_NORM:
        return NearlyFeasible(
            None, f"CSQP's last iterate has gap norm {gap:.2g} > {NEAR_GAP_NORM:g}", **facts
        )
    limit = max(ROBOT_LIMIT_FAMILIES, key=lambda k: violations.get(k, 0.0))
    if violations.get(limit, 0.0) > FEASIBILITY_TOLERANCE:
        why = f"CSQP's last iterate breaks the robot's {limit} by {violations[limit]:.3g} (SI units)"
        return NearlyFeasible(None, why, **facts)
    if not ratio <= NEAR_VIOLATION_FRACTION:
        why = f"CSQP's last iterate breaks {worst} by {ratio:.3g} x its bound (> {NEAR_VIOLATION_FRACTION:g})"
        return NearlyFeasible(None, why, **facts)
    defects = knot_defects(robot, partition, plan)
    near = f"CSQP's last iterate is nearly feasible ({broken}, gap norm {gap:.2g})"
    if defects.coarse:
        why = (
            f"{near} but its knots do not hold under the physics (CoM {100.0 * defects.max_com_drift_m:.3g} cm "
            f"off its line, largest joint defect {defects.max_angle_deg:.3g} deg)"
        )
        return NearlyFeasible(None, why, defects=defects, wall_s=time.perf_counter() - start, **facts)
    status = dataclasses.replace(status, gains="fddp")
    runnable = dataclasses.replace(plan, K=riccati_gains(robot, partition, plan), status=status)
    why = (
        f"{near} and its knots hold under the physics (CoM {100.0 * defects.max_com_drift_m:.3g} cm off its "
        f"line, largest joint defect {defects.max_angle_deg:.3g} deg), so it runs, with FDDP gains; the physics "
        "judges it"
    )
    return NearlyFeasible(runnable, why, defects=defects, wall_s=time.perf_counter() - start, **facts)


__all__ = [
    "NEAR_GAP_NORM",
    "NEAR_VIOLATION_FRACTION",
    "ROBOT_LIMIT_FAMILIES",
    "NearlyFeasible",
    "bound_scales",
    "nearly_feasible",
    "relative_violation",
    "worst_relative_violation",
]
