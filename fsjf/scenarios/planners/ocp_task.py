"""A scenario as an optimal-control task (:class:`fsjf.motion.ocp.OcpTask`), planned and executed.

Translation of the scenario's ``[plan]`` table:

- ``ee_target_m`` (tasks ``track-ee``, ``track-ee-and-regulate``): the terminal ee target,
  and the ``path`` (``line`` | ``arc`` through ``ee_mid_m``) with the scenario's speed
  ``profile`` as the running ee reference (the classes of :mod:`fsjf.motion.trajectories`);
- ``ee_target_rpy_deg`` (task ``track-ee``): the terminal ee orientation, and the
  geodesic between the start and it, timed like the path, as the running orientation
  reference;
- ``passive_target_deg``: the terminal passive angles;
- ``rows`` containing ``base_angular``: the base attitude held;
- every OCP task ends at rest.

The optional ``[ocp]`` table (and the CLI's ``--knots``, ``--integrator``, ``--tau-max``)
sets ``knots`` or ``knot_interval_s``, ``integrator``, ``tau_max_Nm``,
``velocity_bound_rad_s``, ``warm_start`` (``"rest"``, default, or ``"first-order"``), ``hard_start``
(``"rest"``, default, or ``"homotopy"``: where the two-stage solve's CSQP starts), ``position_bound_deg`` (default 179: inside the paper's [-180, 180]
deg), ``max_iterations`` (default 300), ``max_wall_s`` (solver budget, default 120 s), ``refine``
(default true, below), ``fine_knots`` (opt-in: the constrained plan solved again at that
many knots where its own are coarse, :mod:`fsjf.scenarios.planners.ocp_fine_task`) and
``[ocp.weights]`` (the fields of :class:`~fsjf.motion.ocp.OcpWeights`).

**Hard constraints (the default).**  The plan is the two-stage solve of issue 23
(:mod:`fsjf.scenarios.planners.ocp_hard`): a soft FDDP solve with a velocity cost, then
mim-solvers' CSQP from it with hard constraints from the robot and the task (joint range
with a 0.1 deg margin, joint rates, torques, the ee tube, the base attitude band, and at the
end the passive targets, the ee target and rest, each tighter than its ``[targets]``
tolerance).  ``summary["ocp"]["stages"]`` records both solves.  Where CSQP reaches no
feasible plan, its last iterate runs if it is nearly feasible and its knots hold under the
physics (:mod:`fsjf.scenarios.planners.ocp_near_feasible`, ``executed_plan =
"csqp-nearly-feasible"``), else a widened tube's plan, else the soft-only plan (below: what
ran before the hard constraints), with a warning saying what failed
(``summary["ocp"]["executed_plan"] = "soft-only"``); measured on regulate-fixed-attitude (50 knots): CSQP stopped with every QP
at its cap and the base band broken by 1.3e-4 rad, and the two-stage soft plan left the
base attitude band by 0.23 deg under the physics.
``[ocp] hard_constraints = false`` gives the soft FDDP solve alone (what ``ocp+task-pd``
tracks), with the refinement below; the two-stage plan never refines (its rates are bounded
hard).  Measured on track-ee-and-regulate (100 knots): soft 104 iterations, CSQP 17
(KKT 8.9e-4), under the physics path 0.954 cm, joint 1 -0.0065 deg, every joint inside
(joint 6 at 179.33 deg).

**Refinement of coarse knots.**  After the solve, :func:`fsjf.sim.knot_defects.knot_defects`
runs each knot interval on the physics; a largest joint-angle defect above
:data:`~fsjf.sim.knot_defects.KNOT_DEFECT_WARN_DEG` means the plan moves too fast for its
knots (measured: joint 7 spun at 444-480 deg/s, like a reaction wheel, on
regulate-fixed-attitude with joints 2 and 3 passive at 0.8 s knots).  Where such a plan's execution then leaves it (the departure
guard, :mod:`fsjf.sim.ocp_execution`), :func:`run_ocp` solves once more, from rest, with half
the knot interval (up to :data:`REFINE_MAX_KNOTS` knots; a task with more keeps its own) and
the joint rates bounded by :data:`REFINE_VELOCITY_BOUND_RAD_S` (or by the task's own bound,
if lower), within what is left of the run's wall budget (and only if the first solve's time
is left), and runs whichever execution got further (the refined one on a tie); where the
task is already that fine and that bounded there is nothing to refine.
``summary["ocp"]["refinement"]`` records both attempts (``[ocp] refine = false`` or
``--no-refine``: never).
Measured: regulate-fixed-attitude with joint 4 passive went from an execution stopped at
17.6 s to ``task_met: true`` (joint 4 0.0007 deg off, the base turned 0.014 deg).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass, field

import numpy as np

from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.ocp import OcpPlan, OcpTask, OcpWeights, plan_ocp
from fsjf.motion.ocp_constrained import CsqpOptions
from fsjf.motion.ocp_two_stage import MIN_STAGE_WALL_S
from fsjf.motion.reachability import check_ee_reachability
from fsjf.robot.model import Robot
from fsjf.scenarios.joint_inputs import passive_targets_si
from fsjf.scenarios.planners.ocp_fine_task import fine_stage
from fsjf.scenarios.planners.ocp_hard import NO_FEASIBLE_PLAN, plan_hard
from fsjf.scenarios.planners.task_reference import ee_trajectory
from fsjf.sim.budget import GUARD_STATUS
from fsjf.sim.knot_defects import KnotDefects, knot_defects
from fsjf.sim.ocp_execution import execute_ocp, plan_metadata
from fsjf.sim.results import SimulationResult

#: Default solver settings of scenario runs: 100 RK4 knots, barrier at +-179 deg: one degree
#: inside the paper's [-180, 180] deg joint range, because the quadratic barrier is a soft
#: cost (at +-180 a plan ended 6e-5 deg past the range, which the limits verdict counts).
DEFAULT_KNOTS = 100
DEFAULT_POSITION_BOUND_DEG = 179.0
#: Barrier costs need many iterations (150-180 measured for joints 1 + 4 at 100 knots).
DEFAULT_MAX_ITERATIONS = 300
#: Solver wall-time budget [s] of a scenario run unless ``[ocp] max_wall_s`` says otherwise.
DEFAULT_MAX_WALL_S = 120.0
#: The refinement of coarse knots (module docstring): the joint-rate bound [rad/s] it adds
#: (29 deg/s), and the knot count it refines up to (the default; a task with more knots
#: keeps them), so that a refinement of a default-sized task costs one more default solve.
REFINE_VELOCITY_BOUND_RAD_S = 0.5
REFINE_MAX_KNOTS = DEFAULT_KNOTS
#: The share of the OCP's wall-time budget (``[ocp] max_wall_s``) that the constrained solve
#: (both stages and the tube search) may use; the rest is kept for the soft-only fallback
#: where it finds no plan (measured in the singles atlas at 60 s a cell: with the whole
#: budget, failed constrained solves left the fallback 1 s and its plan was never run).
CONSTRAINED_SHARE = 0.6
#: How the warning of an OCP solve that did not converge begins.
NOT_CONVERGED = "the OCP solve did not converge"
#: Wall-time budget [s] of the execution on the physics (a diverging feedback run is stiff):
#: past it the run stops, ``completed: false``.  ``overrides["execution_max_wall_s"]`` lowers it.
EXECUTION_MAX_WALL_S = 300.0


def ocp_settings(scenario, overrides: dict | None = None) -> dict:
    """The scenario's ``[ocp]`` table with the CLI ``overrides`` given (not ``None``) on top;
    a knot choice on the command line (``knots`` or ``knot_interval_s``) replaces the file's."""
    given = {k: v for k, v in (overrides or {}).items() if v is not None}
    settings = dict(scenario.ocp)
    if "knots" in given or "knot_interval_s" in given:
        settings.pop("knots", None)
        settings.pop("knot_interval_s", None)
    return {**settings, **given}


def ocp_task_from_scenario(robot: Robot, scenario, q0: np.ndarray, overrides: dict | None = None) -> OcpTask:
    """The :class:`OcpTask` of a ``kind = "plan"`` scenario; ``overrides`` (CLI) beat ``[ocp]``."""
    plan, settings = scenario.plan, ocp_settings(scenario, overrides)
    trajectory = ee_trajectory(robot, plan, q0, scenario.duration_s)
    oriented = trajectory is not None and trajectory.orientation is not None
    given = passive_targets_si(robot, scenario)
    targets = {} if given is None else dict(zip(scenario.passive, map(float, given), strict=True))
    position_deg = settings.get("position_bound_deg", DEFAULT_POSITION_BOUND_DEG)
    knots = settings.get("knots")
    if knots is None and settings.get("knot_interval_s") is None:
        knots = DEFAULT_KNOTS
    return OcpTask(
        duration_s=scenario.duration_s,
        knots=knots,
        knot_interval_s=settings.get("knot_interval_s"),
        integrator=settings.get("integrator", "rk4"),
        ee_target_m=None if trajectory is None else plan["ee_target_m"],
        ee_path=None if trajectory is None else (lambda t: trajectory(t).position),
        ee_target_rotation=trajectory(scenario.duration_s).rotation if oriented else None,
        ee_rotation_path=(lambda t: trajectory(t).rotation) if oriented else None,
        passive_targets_rad=targets,
        hold_base_attitude="base_angular" in plan["rows"],
        rest_at_end=True,
        weights=OcpWeights(**settings.get("weights", {})),
        tau_max_Nm=settings.get("tau_max_Nm"),
        position_bound_rad=None if position_deg is None else math.radians(position_deg),
        # the default barrier also keeps each joint inside the robot's own limits; an explicit
        # [ocp] position_bound_deg is taken as given (the verdict still judges the limits)
        use_robot_limits="position_bound_deg" not in settings,
        velocity_bound_rad_s=settings.get("velocity_bound_rad_s"),
        max_iterations=int(settings.get("max_iterations", DEFAULT_MAX_ITERATIONS)),
        max_wall_s=settings.get("max_wall_s", DEFAULT_MAX_WALL_S),
    )


def warm_start_from(first_order, task: OcpTask, nu: int):
    """``(xs (K+1, nx), us (K, a) zeros)`` from a first-order plan at the knot times (nearest samples)."""
    idx = np.clip(np.searchsorted(first_order.t, task.times - 1e-12), 0, len(first_order.t) - 1)
    xs = np.hstack([first_order.q[idx], first_order.v[idx]])
    return xs, np.zeros((task.knots, nu))


@dataclass
class OcpRun:
    """A planned and executed OCP run: ``physics`` (feedback, fsjf's simulator), the plan,
    ``summary`` (summary["ocp"]: solver statistics, reachability, final errors) and notes;
    ``soft_plan``: the constrained solve's soft first stage (``None`` for the soft solve alone)."""

    physics: SimulationResult
    plan: OcpPlan
    summary: dict
    notes: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    soft_plan: OcpPlan | None = None


@dataclass
class OcpPlanned:
    """A solved OCP of a scenario, not yet executed: the ``plan``, its ``task``, the ee
    reachability report (or ``None``), the solver part of ``summary["ocp"]``, notes, warnings."""

    plan: OcpPlan
    task: OcpTask
    reach: object
    summary: dict
    notes: list[str] = field(default_factory=list)
    warnings: list[str] = field(default_factory=list)
    defects: KnotDefects | None = None
    refine: bool = True
    soft_plan: OcpPlan | None = None


def refined_task(task: OcpTask) -> OcpTask | None:
    """``task`` with half the knot interval (at most :data:`REFINE_MAX_KNOTS` knots) and the
    joint rates bounded by :data:`REFINE_VELOCITY_BOUND_RAD_S` (or by the task's own bound
    if lower); ``None`` when that changes nothing (already that fine and that bounded)."""
    knots = max(task.knots, min(2 * task.knots, REFINE_MAX_KNOTS))
    bound = REFINE_VELOCITY_BOUND_RAD_S
    if task.velocity_bound_rad_s is not None:
        bound = min(bound, task.velocity_bound_rad_s)
    if knots == task.knots and bound == task.velocity_bound_rad_s:
        return None
    return dataclasses.replace(task, knots=knots, knot_interval_s=None, velocity_bound_rad_s=bound)


def _plan_warnings(plan: OcpPlan, defects: KnotDefects) -> list[str]:
    """The warnings a plan carries: coarse knots (:meth:`KnotDefects.warning`), no convergence."""
    out = [] if defects.warning() is None else [defects.warning()]
    if not plan.status.converged:
        out.append(f"{NOT_CONVERGED}: {plan.status.message}")
    return out


def _attempt(plan: OcpPlan, defects: KnotDefects, physics: SimulationResult) -> dict:
    """JSON-ready facts of one planned and executed attempt."""
    return {
        **plan_metadata(plan),
        "velocity_bound_rad_s": plan.task.velocity_bound_rad_s,
        "knot_defect_max_deg": defects.max_angle_deg,
        "execution_completed": bool(physics.success),
        "execution_t_end_s": float(physics.t[-1]) if len(physics.t) else 0.0,
        "execution_message": str(physics.message),
    }


def _two_stage_start(hard) -> str:
    """How the two-stage plan began, in words (``summary["ocp"]["warm_start"]``)."""
    if hard.stages.warm_start_from == "homotopy":
        return (
            "soft FDDP from rest (velocity weight >= 1e3) did not converge; the homotopy on the passive "
            "targets did, then CSQP from its plan"
        )
    return "soft FDDP from rest (velocity weight >= 1e3), then CSQP from it"


def plan_scenario_ocp(
    robot: Robot,
    partition: Partition,
    scenario,
    q0: np.ndarray,
    *,
    overrides: dict | None = None,
    first_order=None,
    constrained: bool | None = None,
) -> OcpPlanned:
    """Check the ee target's reachability and solve the scenario's OCP (module docstring).

    ``constrained`` (``None``: ``[ocp] hard_constraints``, default true): the two-stage solve
    with hard constraints (:mod:`fsjf.scenarios.planners.ocp_hard`), which ignores
    ``first_order`` (its soft stage starts from rest) and never refines; ``False``: the soft
    FDDP solve alone."""
    v0 = np.zeros(robot.nv)
    task = ocp_task_from_scenario(robot, scenario, q0, overrides)
    settings = ocp_settings(scenario, overrides)
    if constrained is None:
        constrained = bool(settings.get("hard_constraints", True))
    notes, warnings = [], []
    fine_knots = settings.get("fine_knots")
    if fine_knots is not None and not constrained:
        notes.append(
            "fine_knots applies to the constrained solve only ([ocp] hard_constraints = false): not used"
        )
        fine_knots = None
    if fine_knots is not None and fine_knots <= task.knots:
        raise InvalidArgumentError("fine_knots", fine_knots, f"more knots than the plan's {task.knots}")
    reach = None
    if task.ee_target_m is not None:
        reach = check_ee_reachability(
            robot, q0, v0, task.duration_s, task.ee_target_m, task.passive_targets_rad
        )
        (notes if reach.feasible else warnings).append(f"reachability: {reach.reason}")
    warm, hard, runnable, fine = None, None, None, None
    if constrained:
        share = None if task.max_wall_s is None else CONSTRAINED_SHARE * task.max_wall_s
        hard = plan_hard(
            robot, partition, scenario, q0, task, options=CsqpOptions(max_wall_s=share),
            hard_start=settings.get("hard_start", "rest"),
        )  # fmt: skip
        runnable = hard.runnable_plan
        if fine_knots is not None:  # opt-in: finer knots where these do not conserve momentum
            left = None if task.max_wall_s is None else max(task.max_wall_s - hard.wall_s, 0.0)
            fine = fine_stage(robot, partition, q0, hard, fine_knots, left)
            kept = fine.chosen and fine.plan.status.feasible
            (notes if kept or not fine.chosen else warnings).append(f"fine knots: {fine.reason}")
            runnable = fine.plan if fine.chosen else runnable
        if runnable is not None:  # CSQP's plan (feasible or nearly), or a wider tube's
            plan, task = runnable, runnable.task
            near = hard.near
            defects = (
                near.defects
                if near is not None and plan is near.plan
                else knot_defects(robot, partition, plan)
            )
            if defects.warning() is not None:
                warnings.append(defects.warning())
        if first_order is not None and runnable is not None:
            notes.append("the constrained OCP's soft stage starts from rest, not from the first-order plan")
        if fine is not None and fine.chosen:  # its own note or warning, above
            if not hard.feasible:
                warnings.append(f"{NO_FEASIBLE_PLAN} at {hard.stages.plan.task.knots} knots: {hard.failure}")
        elif hard.feasible:
            if not plan.status.converged:
                notes.append(
                    f"CSQP stopped before its KKT test, with every constraint met: {plan.status.message}"
                )
        else:  # CSQP's nearly feasible iterate, a wider tube's plan, or the soft-only fallback
            tube = "" if hard.tube is None else f"; {hard.tube.summary_line()}"
            fallback = "" if runnable is not None else (
                "; the soft-only plan (FDDP on the task's own costs, as with [ocp] hard_constraints = false) "
                "runs instead, and the physics judges every target"
            )  # fmt: skip
            warnings.append(f"{NO_FEASIBLE_PLAN}: {hard.failure}; {hard.near.reason}{tube}{fallback}")
    two_stage = runnable is not None
    refined = fine is not None and fine.chosen
    if not two_stage:
        if first_order is not None:
            warm = warm_start_from(first_order, task, len(partition.active))
            notes.append("OCP warm-started from the exact first-order plan")
        if hard is not None and task.max_wall_s is not None:  # the fallback shares the budget
            spent = hard.wall_s + (0.0 if fine is None or fine.fine is None else fine.fine.wall_s)
            left = max(task.max_wall_s - spent, MIN_STAGE_WALL_S)
            task = dataclasses.replace(task, max_wall_s=left)
        plan = plan_ocp(robot, partition, q0, v0, task, warm_start=warm)
        defects = knot_defects(robot, partition, plan)
        warnings.extend(_plan_warnings(plan, defects))
    summary = {
        "constrained": bool(constrained),
        "warm_start": (
            _two_stage_start(hard) if two_stage else "first-order plan" if warm is not None else "rest"
        ),
        "tau_max_Nm": None if task.tau_max_Nm is None else np.asarray(task.tau_max_Nm).tolist(),
        "position_bound_deg": None if task.position_bound_rad is None else math.degrees(task.position_bound_rad),
        "position_bound_within_robot_limits": bool(task.use_robot_limits),
        "velocity_bound_rad_s": task.velocity_bound_rad_s,
        "reachability": None if reach is None else {
            "feasible": reach.feasible, "reason": reach.reason, "distance_m": reach.distance_m,
            "range_m": None if reach.range_m is None else list(reach.range_m), "com_m": list(reach.com_m),
        },
        "knot_defects": defects.as_dict(),
        **({} if hard is None else hard.as_dict()),
    }  # fmt: skip
    if hard is not None:
        summary["executed_plan"] = "csqp-fine-knots" if refined else hard.executed
    if fine is not None:
        summary["fine"] = fine.as_dict()
    refine = not two_stage and bool(settings.get("refine", True))
    soft = None if hard is None else hard.stages.soft
    return OcpPlanned(plan, task, reach, summary, notes, warnings, defects, refine, soft)


def run_ocp(
    robot: Robot,
    partition: Partition,
    scenario,
    q0: np.ndarray,
    *,
    overrides: dict | None = None,
    first_order=None,
    t_eval=None,
    rtol: float = 1e-12,
    atol: float = 1e-12,
    clock=None,
) -> OcpRun:
    """Plan the scenario with :func:`plan_scenario_ocp` and execute it with feedback (see the module docstring).

    The execution's wall-time budget [s] is the smallest of :data:`EXECUTION_MAX_WALL_S`,
    ``overrides["execution_max_wall_s"]`` and, with ``clock`` (the runner's: ``clock()
    ["max_wall_s"]`` is what is left of the run's budget, or ``None``), what the solve left of
    the run's budget."""
    planned = plan_scenario_ocp(robot, partition, scenario, q0, overrides=overrides, first_order=first_order)
    plan, defects = planned.plan, planned.defects
    budget = min(EXECUTION_MAX_WALL_S, (overrides or {}).get("execution_max_wall_s") or math.inf)

    def execute(plan):
        left = None if clock is None else clock()["max_wall_s"]
        return execute_ocp(
            robot, partition, plan, feedback=True, t_eval=t_eval, rtol=rtol, atol=atol, scenario=scenario.name,
            max_wall_s=budget if left is None else min(budget, left),
        )  # fmt: skip

    physics = execute(plan)
    refinement = None
    finer = refined_task(planned.task) if planned.refine else None
    left = None if clock is None else clock()["max_wall_s"]
    if finer is not None and left is not None:  # one more solve must fit in what is left of the run
        fits = left > plan.status.wall_s
        finer = (
            dataclasses.replace(finer, max_wall_s=min(finer.max_wall_s or math.inf, left)) if fits else None
        )
    if physics.status == GUARD_STATUS and defects.coarse and finer is not None:
        first = _attempt(plan, defects, physics)
        retry = plan_ocp(robot, partition, q0, np.zeros(robot.nv), finer)
        retry_defects = knot_defects(robot, partition, retry)
        retry_physics = execute(retry)
        refined = _attempt(retry, retry_defects, retry_physics)
        # the attempt whose execution got further runs (the refined one on a tie)
        keep = refined["execution_t_end_s"] >= first["execution_t_end_s"]
        refinement = {
            "why": (
                f"the execution left the plan ({first['execution_message']}) and its knots are coarse for "
                f"its motion (largest knot defect {defects.max_angle_deg:.3g} deg)"
            ),
            "first": first,
            "refined": refined,
            "chosen": "refined" if keep else "first",
        }
        planned.notes.append(
            f"coarse knots: the first plan's execution left it, so the OCP was solved again from rest with "
            f"{finer.knots} knots and joint rates within {finer.velocity_bound_rad_s:g} rad/s (largest knot "
            f"defect {defects.max_angle_deg:.3g} -> {retry_defects.max_angle_deg:.3g} deg); the "
            + ("refined plan runs" if keep else "first plan runs: its execution got further")
        )
        if keep:
            first_warnings = _plan_warnings(plan, defects)  # replaced by the refined plan's
            planned.warnings[:] = [w for w in planned.warnings if w not in first_warnings]
            planned.warnings.extend(_plan_warnings(retry, retry_defects))
            plan, defects, physics = retry, retry_defects, retry_physics
            planned.summary["warm_start"] = "rest"
    tau_peak = float(np.abs(physics.tau).max()) if physics.tau.size else 0.0
    summary = {
        **physics.metadata["ocp"],
        "feedback": "sample-and-hold Riccati: u_k = us[k] - K[k] (x_k (-) xs[k]), clipped to the bounds",
        "peak_applied_torque_Nm": tau_peak,
        "tau_bound_respected": bool(np.all(np.abs(physics.tau[:, partition.active_indices]) <= plan.tau_ub + 1e-9)),
        **planned.summary,
        "knot_defects": defects.as_dict(),
        "velocity_bound_rad_s": plan.task.velocity_bound_rad_s,
        "refinement": refinement,
    }  # fmt: skip
    return OcpRun(physics, plan, summary, planned.notes, planned.warnings, planned.soft_plan)


__all__ = [
    "OcpRun",
    "ee_trajectory",
    "OcpPlanned",
    "ocp_settings",
    "ocp_task_from_scenario",
    "plan_scenario_ocp",
    "refined_task",
    "run_ocp",
    "warm_start_from",
]
