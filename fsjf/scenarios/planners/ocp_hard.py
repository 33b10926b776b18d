"""A scenario's OCP with hard constraints: the two-stage solve of issue 23, planned for a run.

:func:`scenario_hard_constraints` derives the :class:`~fsjf.motion.ocp_constraints.HardConstraints`
from the robot and the task:

- **joint range**: every joint inside the paper's [-180, 180] deg intersected with the
  robot's own position limits, :data:`~fsjf.motion.ocp_constraints.DEFAULT_POSITION_MARGIN_RAD`
  (0.1 deg) inside: an active joint that a constraint holds lands *on* its bound, and the
  knots are exact only to the integrator's accuracy (without a margin, joint 6 reached
  180.0001 deg under the physics, which the limits verdict counts);
- **joint rates**: within the smallest of the scenario's ``[ocp] velocity_bound_rad_s`` and
  the finite velocity limits (the robot's, tightened by ``[limits] velocity_rad_s``), else
  :data:`DEFAULT_RATE_BOUND_RAD_S` (one bound for every joint);
- **torques**: the effort limits (tightened by ``[limits] effort_Nm``) or ``--tau-max`` /
  ``[ocp] tau_max_Nm``, the smaller (:func:`fsjf.motion.ocp.torque_bounds`), where finite;
- **ee path tube** (a task with a ``path``): the ee inside a box of half-width
  :data:`~fsjf.motion.ocp_constraints.EE_BOX_FRACTION` = 0.55 x ``ee_path_deviation_m``
  around the reference at each knot's time.  The target is a Euclidean distance; the box
  inscribed in that ball has half-width ``tol / sqrt(3) = 0.577 tol``, and 0.55 leaves about
  5 % of the tolerance for the executed ee's drift between the knots (measured: 0.957 cm for
  a 1 cm tube on track-ee-and-regulate);
- **base attitude band** (a task that holds the base attitude): ``log3(R_0(0)^T R_0)``
  within +-0.55 x ``base_attitude_change_deg`` per axis (the same inscribed-box argument);
- **at the end**: the ee inside the box of 0.55 x ``ee_final_position_m`` around the
  target; each passive angle within +-:data:`~fsjf.motion.ocp_constraints.TERMINAL_FRACTION`
  = 0.5 x ``passive_final_deg`` of its target (0.05 deg for a 0.1 deg target: the other half
  is for the execution's drift from the plan, and as a soft cost joint 1 ended 0.60 deg off);
  every joint rate within 1e-3 rad/s (rest).

The tolerances are the scenario's ``[targets]`` (with the defaults of
:data:`fsjf.scenarios.targets.DEFAULT_TOLERANCES`), so the constraint is always tighter
than the target the physics is judged against.  The ee *orientation* targets of track-ee
have no constraint: they stay the task's costs, and the physics judges them.

:func:`plan_hard` runs :func:`fsjf.motion.ocp_two_stage.plan_two_stage` (a soft FDDP solve
with a velocity cost, then CSQP from it) and picks the constrained plan to execute
(:attr:`HardPlan.runnable_plan`): the CSQP plan where it meets every constraint
(:data:`~fsjf.motion.ocp_constrained.FEASIBILITY_TOLERANCE`, its dynamics gaps closed to
:data:`~fsjf.motion.ocp_constrained.GAP_TOLERANCE`); else CSQP's last iterate where it is
nearly feasible and its knots hold under the physics
(:mod:`fsjf.scenarios.planners.ocp_near_feasible`: its ee box is broken by at most 5 % of
its half-width, so no widened tube is searched); else the plan of the smallest feasible widened tube
(:mod:`fsjf.scenarios.planners.tube_search`, on a task with a path); else none, and the
caller runs the soft-only plan.
Where the CSQP plan is infeasible a warning says what failed (the warm start, the QP
iteration cap, the constraints never met).  The run is still judged on every target under
the physics.
"""

from __future__ import annotations

import dataclasses
import math
import time
from dataclasses import dataclass

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.motion.ocp import OcpPlan, OcpTask
from fsjf.motion.ocp_constrained import FEASIBILITY_TOLERANCE, CsqpOptions
from fsjf.motion.ocp_constraints import HardConstraints, plan_violations
from fsjf.motion.ocp_homotopy import HomotopyStart
from fsjf.motion.ocp_two_stage import TwoStagePlan, plan_two_stage, rescue_iterations
from fsjf.robot.model import Robot
from fsjf.scenarios.limit_targets import scenario_limits
from fsjf.scenarios.planners.ocp_near_feasible import NearlyFeasible, nearly_feasible
from fsjf.scenarios.planners.tube_search import TubeSearch, search_tube
from fsjf.scenarios.targets import target_tolerance

#: The joint range the constraint keeps every joint inside [rad] (the paper's [-180, 180]
#: deg), intersected with the robot's own limits.
PAPER_RANGE_RAD = (-math.pi, math.pi)
#: Joint-rate bound [rad/s] (29 deg/s) where neither the scenario nor the robot gives one.
DEFAULT_RATE_BOUND_RAD_S = 0.5
#: How the warning of a constrained solve without a feasible plan begins.
NO_FEASIBLE_PLAN = "the constrained OCP found no plan that meets every hard constraint"


def rate_bound(robot: Robot, scenario, task: OcpTask) -> float:
    """The joint-rate bound [rad/s] of the constraints: the smallest of the task's bound and
    the finite velocity limits (the robot's, tightened by the scenario's ``[limits]``), else
    :data:`DEFAULT_RATE_BOUND_RAD_S`."""
    limits = np.asarray(scenario_limits(robot, scenario).velocity_rad_s, float)
    bounds = list(limits[np.isfinite(limits) & (limits < 1e10)])
    if task.velocity_bound_rad_s is not None:
        bounds.append(float(task.velocity_bound_rad_s))
    return float(min(bounds)) if bounds else DEFAULT_RATE_BOUND_RAD_S


def effort_bound(robot: Robot, partition: Partition, scenario, task: OcpTask):
    """The task's torque bound [N m] with the scenario's ``[limits] effort_Nm`` folded in:
    ``task.tau_max_Nm`` where the scenario tightens nothing, else (a,) per active joint,
    the smaller of the two."""
    effort = np.asarray(scenario_limits(robot, scenario).effort_Nm, float)
    own = np.asarray(robot.limits.effort_Nm, float)
    if np.array_equal(effort, own):
        return task.tau_max_Nm
    rows = [robot.limits.index(j) for j in partition.active]
    bound = effort[rows]
    if task.tau_max_Nm is not None:
        bound = np.minimum(bound, np.broadcast_to(task.tau_max_Nm, bound.shape))
    return np.minimum(bound, 1e12)


def scenario_hard_constraints(robot: Robot, scenario, task: OcpTask) -> HardConstraints:
    """The hard constraints of ``scenario``'s OCP ``task`` (module docstring).

    A passive tolerance is ``passive_final_deg`` (in rad) for revolute joints and
    ``passive_final_m`` for prismatic ones (the smaller of the two where both kinds are
    passive: one bound serves every passive joint)."""
    path = task.ee_path is not None and "path" in scenario.plan
    passive_tol = None
    if task.passive_targets_rad:
        kinds = {robot.limits.joint_types[robot.limits.index(j)] for j in task.passive_targets_rad}
        tols = []
        if kinds - {"prismatic"}:
            tols.append(math.radians(target_tolerance(scenario, "passive_final_deg")))
        if "prismatic" in kinds:
            tols.append(target_tolerance(scenario, "passive_final_m"))
        passive_tol = min(tols)
    return HardConstraints(
        position_lower_rad=PAPER_RANGE_RAD[0],
        position_upper_rad=PAPER_RANGE_RAD[1],
        use_robot_limits=True,
        velocity_bound_rad_s=rate_bound(robot, scenario, task),
        ee_path_tolerance_m=target_tolerance(scenario, "ee_path_deviation_m") if path else None,
        ee_final_tolerance_m=(
            target_tolerance(scenario, "ee_final_position_m") if task.ee_target_m is not None else None
        ),
        passive_tolerance_rad=passive_tol,
        base_attitude_tolerance_rad=(
            math.radians(target_tolerance(scenario, "base_attitude_change_deg"))
            if task.hold_base_attitude
            else None
        ),
        rest=task.rest_at_end,
    )


@dataclass
class HardPlan:
    """The outcome of :func:`plan_hard`: both stages, the plan that runs and why.

    Attributes:
        stages: the :class:`TwoStagePlan` (``soft``, ``plan`` = CSQP, ``hard``, and the
            ``homotopy`` and ``from_rest`` of a hard start).
        feasible: whether the CSQP plan meets every constraint.
        failure: what failed (``None`` where the CSQP plan is feasible).
        soft_violations: :func:`plan_violations` of the soft plan under the same constraints.
        tube: the search for the smallest feasible ee path tube
            (:mod:`fsjf.scenarios.planners.tube_search`), where the CSQP plan is infeasible
            on a task with a path and its last iterate does not run (:attr:`near`); else
            ``None``.
        near: the :class:`~fsjf.scenarios.planners.ocp_near_feasible.NearlyFeasible` check
            of CSQP's last iterate (whether it runs, and why), where the CSQP plan is
            infeasible; else ``None``.
    """

    stages: TwoStagePlan
    feasible: bool
    failure: str | None
    soft_violations: dict
    tube: TubeSearch | None = None
    near: NearlyFeasible | None = None

    @property
    def wall_s(self) -> float:
        """Wall time [s] of both stages, the near-feasibility check and the tube search."""
        tube = 0.0 if self.tube is None else sum(a["wall_s"] for a in self.tube.attempts)
        return self.stages.wall_s + (0.0 if self.near is None else self.near.wall_s) + tube

    def _choice(self) -> tuple[str, OcpPlan | None]:
        """``(executed, plan)``, in this order: CSQP's plan where it is feasible, else CSQP's
        last iterate where it is nearly feasible and its knots hold (:attr:`near`), else the
        tube search's plan in the smallest feasible tube (wider than the task's tolerance),
        else none (the caller falls back to the soft-only plan)."""
        if self.feasible:
            return "csqp", self.stages.plan
        if self.near is not None and self.near.plan is not None:
            return "csqp-nearly-feasible", self.near.plan
        if self.tube is not None and self.tube.plan is not None:
            return "csqp-widened-tube", self.tube.plan
        return "soft-only", None

    @property
    def runnable_plan(self) -> OcpPlan | None:
        """The constrained plan to run (:meth:`_choice`), or ``None`` (no constrained plan
        runs; the caller falls back to the soft-only plan)."""
        return self._choice()[1]

    @property
    def executed(self) -> str:
        """Which plan runs (:meth:`_choice`): ``"csqp"``, ``"csqp-nearly-feasible"``,
        ``"csqp-widened-tube"`` or ``"soft-only"`` (the caller's fallback)."""
        return self._choice()[0]

    def smallest_feasible_tube_m(self) -> float | None:
        """The smallest ee path tube [m] with a feasible plan: the task's own tolerance where
        the CSQP plan is feasible, the search's answer where it is not; ``None`` without a
        path, where no tube was feasible, or where none was searched (CSQP's nearly feasible
        last iterate runs)."""
        if self.tube is not None:
            return self.tube.smallest_feasible_tube_m
        return self.stages.hard.ee_path_tolerance_m if self.feasible else None

    def as_dict(self) -> dict:
        """JSON-ready: ``summary["ocp"]["stages"]`` and friends."""
        soft, csqp = self.stages.soft.status, self.stages.plan.status
        return {
            "stages": {
                "soft": {**soft.as_dict(), "violations": self.soft_violations},
                "hard_start": self.stages.hard_start(),
                "csqp": csqp.as_dict(),
                "rescue": self.stages.rescue(),
                "wall_s": self.stages.wall_s,
            },
            "constraints": self.stages.hard.as_dict(),
            "constrained_feasible": bool(self.feasible),
            "executed_plan": self.executed,
            "constrained_failure": self.failure,
            "smallest_feasible_tube_m": self.smallest_feasible_tube_m(),
            **({} if self.near is None else {"nearly_feasible": self.near.as_dict()}),
            **({} if self.tube is None else self.tube.as_dict()),
        }


def _failure(stages: TwoStagePlan, options: CsqpOptions) -> str:
    """What failed, in words: the warm start, the QP cap, the constraints never met."""
    soft, csqp = stages.soft.status, stages.plan.status
    parts = []
    homotopy = stages.homotopy
    if homotopy is not None:
        parts.append(
            f"the soft FDDP solve from rest did not converge ({stages.from_rest.status.message}); "
            + homotopy_outcome(homotopy)
        )
    elif not soft.converged:
        parts.append(f"the soft FDDP warm start did not converge ({soft.message})")
    cap = options.max_iterations
    if stages.filter_plan is not None:
        parts.append(rescue_in_words(stages.rescue()).strip())
        cap = rescue_iterations(options) if stages.plan is stages.rescue_plan else cap
    if csqp.qp_iterations >= options.max_qp_iterations:
        parts.append(f"the last QP stopped at its cap of {options.max_qp_iterations} ADMM iterations")
    if csqp.iterations >= cap and not csqp.converged:
        parts.append(f"CSQP used all {cap} SQP iterations")
    broken = {k: v for k, v in csqp.violations.items() if k != "ee_path_norm_m" and v > 0.0}
    never = [f"{k} by {v:.3g}" for k, v in broken.items() if v > FEASIBILITY_TOLERANCE]
    if never:
        parts.append("constraints never met: " + ", ".join(never) + " (SI units)")
    parts.append(csqp.message)
    return "; ".join(parts)


def rescue_in_words(rescue: dict) -> str:
    """The merit rescue of ``summary["ocp"]["stages"]["rescue"]`` in words, with a leading
    space (``""`` where it did not run)."""
    if not rescue.get("ran"):
        return ""
    first = rescue["filter"]
    kept = "the rescue's plan was kept" if rescue["chosen"] == "merit" else "the filter's plan was kept"
    how = (
        f"aborted: {first['aborted']}"
        if first.get("aborted")
        else f"{first['iterations']} iterations, {first['wall_s']:.2f} s, gap norm {first['gap_norm']:.2e}"
    )
    return (
        f" after the filter line search ended infeasible ({how}), the merit line search from the "
        f"same soft plan ({kept})"
    )


def soft_stage_in_words(stages: dict) -> str:
    """The soft stage of ``summary["ocp"]["stages"]`` in words: the FDDP solve from rest and,
    where one ran, the homotopy on the passive targets (steps, iterations, time)."""
    start = stages.get("hard_start") or {}
    soft = stages["soft"] if "from_rest" not in start else start["from_rest"]
    words = (
        f"soft FDDP {soft['iterations']} iterations, {soft['wall_s']:.2f} s"
        f"{'' if soft['converged'] else ' (not converged)'}"
    )
    homotopy = start.get("homotopy")
    if homotopy is not None:
        words += (
            f", then the homotopy on the passive targets ({len(homotopy['steps'])} steps, "
            f"{homotopy['iterations']} iterations, "
            f"{homotopy['wall_s']:.2f} s, {'converged' if homotopy['converged'] else 'not converged'}; "
            f"CSQP started from the {start['warm_start_from']} plan)"
        )
    return words


def constrained_solve_in_words(ocp: dict, plan: OcpPlan) -> str:
    """The solve of the plan that ran (``plan``), for a run's ``method``: the two stages where
    ``ocp`` (``summary["ocp"]``) has a feasible constrained plan, else what ran instead
    (``executed_plan``), with the facts of that plan's own solve."""
    status = plan.status
    solve = (
        f"Crocoddyl {status.solver}, {plan.task.knots} {plan.task.integrator.upper()} knots, "
        f"{'converged' if status.converged else 'NOT converged'} in {status.iterations} iterations, "
        f"{status.wall_s:.2f} s"
    )
    if not ocp.get("constrained"):
        return solve
    if ocp.get("executed_plan") == "csqp-fine-knots":
        return f"CSQP at {plan.task.knots} finer knots, from the constrained plan: {solve}"
    if ocp["constrained_feasible"]:
        csqp = ocp["stages"]["csqp"]
        return (
            f"two stages: {soft_stage_in_words(ocp['stages'])}, then CSQP"
            f"{rescue_in_words(ocp['stages'].get('rescue') or {})} with hard constraints "
            f"({csqp['iterations']} iterations, {csqp['wall_s']:.2f} s, every constraint met), "
            f"{plan.task.knots} {plan.task.integrator.upper()} knots"
        )
    if ocp.get("executed_plan") == "csqp-widened-tube":
        tube = ocp.get("smallest_feasible_tube_m")
        return f"CSQP in the widened ee path tube of {tube:.3g} m (no feasible plan in the task's own tube): {solve}"
    if ocp.get("executed_plan") == "csqp-nearly-feasible":
        return f"CSQP's last iterate, nearly feasible (no plan met every hard constraint): {solve}"
    return f"the soft-only solve, as the constrained solve found no feasible plan: {solve}"


def homotopy_outcome(homotopy: HomotopyStart) -> str:
    """What the homotopy on the passive targets gave, in words (for :func:`_failure`)."""
    done = f"{len(homotopy.steps)} steps, {homotopy.iterations} FDDP iterations, {homotopy.wall_s:.3g} s"
    if homotopy.converged:
        return f"the homotopy on the passive targets converged ({done}), and CSQP started from its plan"
    if homotopy.stopped:
        return f"the homotopy on the passive targets stopped: {homotopy.stopped} ({done})"
    return f"the homotopy on the passive targets did not converge at the task's own targets ({done})"


def plan_hard(
    robot: Robot,
    partition: Partition,
    scenario,
    q0: np.ndarray,
    task: OcpTask,
    *,
    options: CsqpOptions | None = None,
    hard_start: str = "rest",
) -> HardPlan:
    """The two-stage constrained solve of ``scenario``'s ``task`` (module docstring).

    ``task``'s joint-rate bound is set to the constraints' (so the soft stage's soft bound
    matches the hard one); ``options`` default to :class:`CsqpOptions` with the task's
    wall-time budget, shared by both stages and the tube search
    (:func:`~fsjf.scenarios.planners.tube_search.search_tube`, run where the CSQP plan is
    infeasible on a task with a path, unless CSQP's last iterate is nearly feasible and
    runs, :mod:`~fsjf.scenarios.planners.ocp_near_feasible`).  ``hard_start``: where CSQP starts
    (:func:`~fsjf.motion.ocp_two_stage.plan_two_stage`)."""
    hard = scenario_hard_constraints(robot, scenario, task)
    task = dataclasses.replace(
        task,
        velocity_bound_rad_s=hard.velocity_bound_rad_s,
        tau_max_Nm=effort_bound(robot, partition, scenario, task),
    )
    if options is None:
        options = CsqpOptions(max_wall_s=task.max_wall_s)
    start = time.perf_counter()
    stages = plan_two_stage(
        robot, partition, q0, np.zeros(robot.nv), task, hard, options=options, hard_start=hard_start
    )
    soft, csqp = stages.soft, stages.plan
    soft_violations = plan_violations(robot, soft.xs, soft.us, soft.task, hard, soft.tau_lb, soft.tau_ub)
    if csqp.status.feasible:
        return HardPlan(stages, True, None, soft_violations)
    failure = _failure(stages, options)
    near = nearly_feasible(robot, partition, hard, csqp)
    tube = None
    if hard.ee_path_tolerance_m is not None and near.plan is None:  # a near plan keeps the task's tube
        deadline = None if options.max_wall_s is None else start + float(options.max_wall_s)
        tube = search_tube(robot, partition, q0, csqp.task, hard, soft, options=options, deadline=deadline)
    return HardPlan(stages, False, failure, soft_violations, tube, near)


__all__ = [
    "constrained_solve_in_words",
    "DEFAULT_RATE_BOUND_RAD_S",
    "NO_FEASIBLE_PLAN",
    "PAPER_RANGE_RAD",
    "HardPlan",
    "plan_hard",
    "effort_bound",
    "homotopy_outcome",
    "soft_stage_in_words",
    "rate_bound",
    "rescue_in_words",
    "scenario_hard_constraints",
]
