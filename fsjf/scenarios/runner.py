"""One runner for every scenario: plan or control, physics, summary, files.

- ``kind = "plan"``: a first-order plan (:mod:`fsjf.motion.first_order_planner`) in the chosen form, then
  its physics replay (:mod:`fsjf.sim.replay`).  With ``planner="exact"`` and a passive joint
  that does not conserve its generalized momentum, no exact first-order relation exists:
  the runner switches to second-order control (eq 82 along the same reference, closed
  loop on the zero-torque physics) and says so in ``summary["method"]`` and ``notes``.
- ``kind = "plan"`` with ``planner="ocp"``: an optimal-control plan over the exact
  zero-torque dynamics (Crocoddyl), executed with the solver's sampled feedback in fsjf's
  simulator (:mod:`fsjf.scenarios.planners.ocp_task`); ``summary["ocp"]`` holds the solver's
  statistics.  ``planner="auto"`` (:func:`~fsjf.scenarios.planners.planner_choice.choose_planner`)
  picks ``exact`` where every passive joint conserves its momentum, no torque bound is
  asked for and the exact plan, as planned, stays inside every joint's range and meets
  every target, else ``ocp`` (by default with hard constraints: :mod:`~fsjf.scenarios.planners.ocp_hard`).
- ``kind = "plan"`` with ``planner="task-pd"`` or ``"ocp+task-pd"``: the task-space PD of
  :mod:`fsjf.motion.task_pd` on the scenario's rows, tracking its reference or an OCP plan
  (:mod:`fsjf.scenarios.planners.task_pd_task`); ``summary["task_pd"]`` holds its gains, damping and
  what its singularity monitor saw.  The exact/paper branch is :mod:`fsjf.scenarios.planners.first_order_task`.
- ``kind = "pd"``: the PD law of eq 82 (``planner`` picks eq 56 or eq 49 for M_PA, C_PA;
  ``auto`` adds eq 78's joint-range null-space term, :mod:`~fsjf.scenarios.planners.pd_task`)
  run closed loop in the torque-driven simulator; compared with the closed-form
  solution of ``e'' + K_D e' + K_P e = 0``.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from fsjf.coupling.first_order import first_order_coupling
from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.motion.first_order_planner import Plan
from fsjf.motion.passive_pd import PassivePD
from fsjf.motion.reachability import check_ee_reachability, require_within_reach
from fsjf.robot.model import Robot
from fsjf.robot.resolve import as_robot
from fsjf.scenarios.events.detect_spec import parse_detect
from fsjf.scenarios.events.event_spec import merge_events
from fsjf.scenarios.events.event_task import run_event_task
from fsjf.scenarios.headline import physics_headline
from fsjf.scenarios.joint_inputs import (  # noqa: F401  (initial_configuration: re-exported)
    check_joint_inputs,
    initial_configuration,
    passive_targets_si,
    with_overrides,
)
from fsjf.scenarios.limit_targets import judge_limits
from fsjf.scenarios.planners.first_order_task import run_first_order
from fsjf.scenarios.planners.ocp_hard import constrained_solve_in_words
from fsjf.scenarios.planners.ocp_task import run_ocp
from fsjf.scenarios.planners.pd_task import run_pd_task
from fsjf.scenarios.planners.planner_choice import PLANNERS, choose_planner_with_plan
from fsjf.scenarios.planners.task_pd_task import run_task_pd
from fsjf.scenarios.planners.task_reference import build_task as _build_task
from fsjf.scenarios.planners.task_reference import sample_trajectory, scenario_first_order_plan
from fsjf.scenarios.planners.task_reference import task_bounds as _task_bounds
from fsjf.scenarios.spec import Scenario, as_scenario
from fsjf.scenarios.targets import apply_verdict, failure_set_text, judge_task, scenario_targets, target_entry
from fsjf.sim.budget import check_budget, stop_reason_in_words
from fsjf.sim.replay import ReplayReport
from fsjf.sim.setup import metadata as run_metadata
from fsjf.sim.simulate import SimulationResult, monitor, simulate_torque
from fsjf.validation import UNSET, renamed_keyword


@dataclass
class ScenarioRun:
    """Everything a scenario run produced (in memory), for figures and reports.

    Attributes:
        scenario, planner, robot, partition: what was run.
        physics: the zero-torque simulation (replay of the plan, or the closed loop).
        plan: the first-order plan (``None`` for second-order runs).
        replay: the replay report (``None`` for second-order runs).
        reference: ``t -> (theta_d (p,), ...)`` passive reference [rad] (or ``None``).
        ee_desired_m: (N, 3) desired ee path at the physics sample times, or ``None``.
        summary: the ``summary.json`` content.
    """

    scenario: Scenario
    planner: str
    robot: Robot
    partition: Partition
    physics: SimulationResult
    plan: Plan | None = None
    replay: ReplayReport | None = None
    reference: object = None
    ee_desired_m: np.ndarray | None = None
    summary: dict = field(default_factory=dict)


def scenario_robot(
    scenario: Scenario, robot: Any = None, ee_frame: str | None = None, base: Any = None
) -> Robot:
    """The robot of ``scenario``: ``robot`` (a Robot, name, URDF path or ``None`` for SSRMS,
    :func:`fsjf.robot.resolve.as_robot`) with the scenario's ``[base]`` override, or with
    ``base`` instead when given (a preset name such as ``"paper-light"`` or a mapping
    ``{"base_mass_kg", "base_inertia_kg_m2"}``, :func:`fsjf.robot.base.resolve_base`)."""
    if not base and scenario.base_mass_kg is not None:
        base = {"base_mass_kg": scenario.base_mass_kg, "base_inertia_kg_m2": scenario.base_inertia_diag_kg_m2}
    return as_robot(robot, ee_frame=ee_frame, base=base or None)


#: Integration tolerances of every scenario simulation.  Momentum drift scales as about
#: 1e4 x the tolerance for this arm (momentum scale ~1e4 SI), so 1e-12 keeps it ~1e-8.
SIM_TOL = 1e-12
#: Output sampling of scenario simulations [samples per second] (the replay's 30 fps).
SAMPLES_PER_S = 30
#: ``physics.status`` of a run that was not simulated (its ee target is out of reach).
NOT_RUN_STATUS = -4


def _run_pd(
    robot, partition, q0, duration, reference, kp, kd, form, name, damping=0.0, clock=None, zeta=None
):
    """Eq 82 closed loop; eq 78's zeta is ``zeta(t, q, v)`` if given, else ``-damping thetadot_A``."""
    active = partition.active_indices
    if zeta is None and damping != 0.0:
        zeta = lambda t, q, v: -damping * v[active]  # noqa: E731
    controller = PassivePD(robot, partition, reference, kp=kp, kd=kd, form=form, null_space=zeta)
    t_eval = np.linspace(0.0, duration, int(round(duration * SAMPLES_PER_S)) + 1)
    return simulate_torque(
        robot,
        partition,
        q0,
        np.zeros(robot.nv),
        (0.0, duration),
        controller,
        t_eval=t_eval,
        scenario=name,
        rtol=SIM_TOL,
        atol=SIM_TOL,
        **(clock() if clock else {}),
    )


def _clock(deadline: float | None, progress):
    """``() -> {"max_wall_s": what is left of the run's budget [s], "progress": progress}``,
    the keywords of the next simulation."""

    def options() -> dict:
        left = None if deadline is None else max(deadline - time.perf_counter(), 1e-9)
        return {"max_wall_s": left, "progress": progress}

    return options


def run_scenario(
    scenario: Scenario | str | Path,
    planner: str = "auto",
    robot: Any = None,
    ee_frame: str | None = None,
    base: Any = None,
    *,
    passive: Any = None,
    targets: Any = None,
    targets_deg: Any = None,
    q0: Any = None,
    q0_deg: Any = None,
    events: Any = None,
    max_wall_s: float | None = None,
    progress=None,
    ocp_overrides: dict | None = None,
    attempt_infeasible: bool = False,
    detect: Any = None,
    robot_path: Any = UNSET,
) -> ScenarioRun:
    """Run a scenario under the zero-torque physics with the ``planner`` form; no files written.

    What ``fsjf run`` does, with the same checks and the same one-line errors.

    Args:
        scenario: a :class:`Scenario`, a shipped scenario's name (``"pd-regulate"``, ...;
            :func:`fsjf.scenarios.spec.known_scenarios`) or a ``.toml`` path.
        planner: one of :data:`PLANNERS`: ``"auto"`` (default:
            :func:`~fsjf.scenarios.planners.planner_choice.choose_planner`), ``"ocp"`` (optimal control
            executed with feedback), ``"exact"`` (the exact first-order relation, else the
            eq 82 PD fallback), ``"paper"`` (the printed relations), ``"task-pd"`` (task-space
            PD on the scenario's rows and reference) or ``"ocp+task-pd"`` (task-pd tracking
            the OCP plan).
        robot: the arm: a Robot, a robot name or a URDF path (default SSRMS).
            (``robot_path=`` is its deprecated old name.)
        ee_frame: the end-effector frame (default: the robot's).
        base: another base instead of the scenario's: a preset name (``"paper-light"``) or
            ``{"base_mass_kg": [kg], "base_inertia_kg_m2": [kg m^2]}`` (see :func:`scenario_robot`).
        passive: the free-swinging joints instead of the scenario's (1-based), e.g. ``[2, 5]``;
            the scenario's passive target serves each of them when it is the same for each of
            its own joints.
        targets: the passive targets with their units, one per passive joint (a sequence, or
            ``{joint: value}``): ``"-30 deg"``, ``"0.5 rad"``, ``"0.1 m"`` (a prismatic joint).
        targets_deg: the passive targets in degrees (revolute joints only).
        q0, q0_deg: the initial value of every arm joint, with units or in degrees (default:
            the scenario's; a shipped scenario starts another arm at zero).
        events: joint-mode events (:class:`~fsjf.sim.joint_modes.ModeEvent` objects or dicts
            such as ``{"t_s": 12.0, "joint": 3, "becomes": "free"}``) extending the scenario's
            ``[[events]]`` (:func:`fsjf.scenarios.events.event_spec.merge_events`); a run with events
            goes through :func:`fsjf.scenarios.events.event_task.run_event_task`.
        max_wall_s: wall-time budget [s] of the run's simulations (``None``: the scenario's
            ``max_wall_s``; ``inf``: unbounded); past it the simulation stops and the run
            reports ``completed: false`` and ``task_met: false``.
        progress: ``progress(t)``, called with the simulated time [s] as it advances, or ``None``.
        ocp_overrides: ``knots``, ``integrator``, ``tau_max_Nm`` beating the scenario's ``[ocp]``
            (planners ``ocp`` and ``ocp+task-pd``).
        attempt_infeasible: run a task whose ee target is out of reach anyway (by default the
            run stops before planning, with ``task_met: false`` and the reason).
        detect: a run with events recovers when the momentum observer detects the failure:
            ``True`` (the defaults) or a ``[detect]`` table (:mod:`fsjf.scenarios.events.detect_spec`).

    Returns:
        A :class:`ScenarioRun`; ``summary`` is the ``summary.json`` content, whose
        ``task`` / ``task_met`` judge every target and every joint limit under the physics
        (:mod:`fsjf.scenarios.targets`, :mod:`fsjf.scenarios.limit_targets`), and whose
        top-level numbers are the physics (:mod:`fsjf.scenarios.headline`; the plan's are
        ``plan_...``).

    Raises:
        InvalidArgumentError (naming ``planner``, ``robot``, ``base``, ``passive``, ``targets``
        ... and, for an initial value or a target outside its joint's range, the joint, the
        value and the range), UnknownScenarioError, ScenarioError, and the robot loader's errors.

    Example::

        run = run_scenario("pd-regulate", passive=[5], targets_deg=[-20.0])
        run.summary["passive"][0]["final"], run.summary["task_met"]
    """
    robot = renamed_keyword("run_scenario", "robot_path", robot_path, "robot", robot)
    scenario = as_scenario(scenario)
    if planner not in PLANNERS:
        raise InvalidArgumentError("planner", planner, " or ".join(map(repr, PLANNERS)))
    start_wall = time.perf_counter()
    budget = check_budget(scenario.max_wall_s if max_wall_s is None else max_wall_s)
    clock = _clock(None if budget is None else start_wall + budget, progress)
    robot = scenario_robot(scenario, robot, ee_frame, base)
    scenario = with_overrides(
        scenario, robot, passive=passive, targets=targets, targets_deg=targets_deg, q0=q0, q0_deg=q0_deg
    )
    check_joint_inputs(robot, scenario)
    partition = Partition.for_robot(robot, scenario.passive)
    q0 = initial_configuration(robot, scenario)
    ocp_overrides = dict(ocp_overrides or {})
    events = merge_events(scenario.events, events, scenario.source or scenario.name)
    if detect is not None:
        scenario = replace(
            scenario, recovery={**scenario.recovery, "detect": parse_detect(detect, "detect=")}
        )
    if scenario.recovery.get("detect") is not None and not events:
        raise InvalidArgumentError(
            "detect", detect or "[detect]", "a run with events ([[events]] or --event)"
        )
    if events or scenario.locked:  # joint-mode events: their own module
        kw = {"clock": clock, "ocp_overrides": ocp_overrides, "tol": SIM_TOL, "samples_per_s": SAMPLES_PER_S}
        return ScenarioRun(**run_event_task(scenario, robot, q0, events, planner, **kw))
    if scenario.kind == "plan" and "ee_target_m" in scenario.plan:  # bad input for every planner
        require_within_reach(robot, q0, np.zeros(robot.nv), scenario.duration_s, scenario.plan["ee_target_m"])
        if not attempt_infeasible:
            unreachable = _unreachable(robot, partition, scenario, q0)
            if unreachable is not None:
                return unreachable
    requested, planner_reason, exact_plan = planner, None, None
    if planner == "auto":  # the exact plan it makes to check the joint ranges is not made twice
        planner, planner_reason, exact_plan = choose_planner_with_plan(
            robot, partition, scenario, q0, ocp_overrides.get("tau_max_Nm")
        )
    elif planner not in ("exact", "paper") and scenario.kind == "pd":
        raise InvalidArgumentError("planner", planner, "auto, exact or paper for a PD scenario (kind = pd)")
    duration = scenario.duration_s
    passive_q = [robot.q_index(j) for j in partition.passive]
    targets_si = passive_targets_si(robot, scenario)
    notes: list[str] = []
    warnings: list[str] = []
    plan = replay = trajectory = deviation = plan_final = None
    plan_effort = None
    summary: dict = {}

    if scenario.kind == "pd":  # auto: with eq 78's joint-range term (planners.pd_task)
        physics, reference, method, summary["pd"] = run_pd_task(
            robot, partition, scenario, q0, targets_si, planner, requested == "auto",
            lambda *args, **kw: _run_pd(*args, clock=clock, **kw),
        )  # fmt: skip
    elif planner == "ocp":
        rows, task_velocity, reference, trajectory = _build_task(robot, partition, scenario, q0)
        first_order = None
        wants_warm = scenario.ocp.get("warm_start") == "first-order"
        if wants_warm and exact_plan is not None:
            first_order = exact_plan
        elif wants_warm and first_order_coupling(robot, partition, q0, "exact").exists:
            first_order = scenario_first_order_plan(
                robot, partition, scenario, q0, rows, task_velocity, "exact"
            )
        t_eval = np.linspace(0.0, duration, int(round(duration * SAMPLES_PER_S)) + 1)
        ocp_run = run_ocp(
            robot, partition, scenario, q0, overrides=ocp_overrides, first_order=first_order,
            t_eval=t_eval, rtol=SIM_TOL, atol=SIM_TOL, clock=clock,
        )  # fmt: skip
        physics, plan = ocp_run.physics, ocp_run.plan
        notes.extend(ocp_run.notes)
        warnings.extend(ocp_run.warnings)
        solve = constrained_solve_in_words(ocp_run.summary, plan)
        method = (
            f"optimal control ({solve}) executed with sampled Riccati feedback on the zero-torque physics"
        )
        summary["ocp"] = ocp_run.summary
        plan_final = plan.q[-1, passive_q]
    elif planner in ("task-pd", "ocp+task-pd"):
        tpd = run_task_pd(
            robot, partition, scenario, q0, with_ocp=planner == "ocp+task-pd", ocp_overrides=ocp_overrides,
            t_eval=np.linspace(0.0, duration, int(round(duration * SAMPLES_PER_S)) + 1),
            rtol=SIM_TOL, atol=SIM_TOL, sim_options=clock,
        )  # fmt: skip
        physics, plan, trajectory, reference = tpd.physics, tpd.plan, tpd.trajectory, tpd.reference
        notes.extend(tpd.notes)
        warnings.extend(tpd.warnings)
        summary["task_pd"] = tpd.summary
        if tpd.ocp_summary is not None:
            summary["ocp"] = tpd.ocp_summary
        method = tpd.method
        if plan is not None:
            plan_final = plan.q[-1, passive_q]
    else:
        fo = run_first_order(
            robot, partition, scenario, q0, planner, sim_options=clock(), tol=SIM_TOL,
            run_pd=lambda *args: _run_pd(*args, clock=clock), plan=exact_plan,
        )  # fmt: skip
        physics, plan, replay, reference, trajectory = (
            fo.physics,
            fo.plan,
            fo.replay,
            fo.reference,
            fo.trajectory,
        )
        method, deviation, plan_final, plan_effort = (
            fo.method,
            fo.plan_deviation,
            fo.plan_final_si,
            fo.plan_passive_effort_max,
        )
        notes.extend(fo.notes)
        warnings.extend(fo.warnings)

    completed = physics.success and abs(float(physics.t[-1]) - duration) <= 1e-9 * max(1.0, duration)
    stop_reason = None
    if not completed:
        stop_reason = stop_reason_in_words(physics, budget)
        warnings.append(
            f"the simulation stopped at t = {float(physics.t[-1]):.4g} s of {duration:g} s "
            f"({stop_reason}): every number in this summary describes the truncated run"
        )
    mon = monitor(robot, physics)
    ee_desired, ee_rotation = sample_trajectory(trajectory, physics.t)
    if ee_desired is not None:
        physics.metadata["ee_desired_path_m"] = ee_desired.tolist()
    ee_target = scenario.plan.get("ee_target_m") if trajectory is not None else None
    summary = {
        "scenario": scenario.name,
        "title": f"{scenario.title}: {failure_set_text(partition)}",
        "planner": planner,
        "planner_requested": requested,
        "planner_reason": planner_reason,
        "method": method,
        "passive_joints": list(partition.passive),
        "active_joints": list(partition.active),
        "base_mass_kg": robot.base_mass_kg,
        **physics_headline(robot, partition, physics, targets_si, ee_target, plan_final),
        "plan_deviation": deviation,
        "plan_passive_effort_required_max": plan_effort,
        "momentum_drift": mon["momentum_drift"],
        "peak_active_torque_Nm": float(np.abs(physics.tau[:, partition.active_indices]).max()),
        "wall_s": float(physics.wall_s),
        "total_wall_s": time.perf_counter() - start_wall,
        "completed": bool(completed),
        "t_end_s": float(physics.t[-1]),
        "stop_reason": stop_reason,
        "status": int(physics.status),
        "message": physics.message,
        "notes": notes,
        "warnings": warnings,
        **summary,
    }
    bounds, bound_warnings = _task_bounds(robot, partition, scenario, q0, trajectory, reference, clock())
    summary.update(bounds)  # for every planner: the spin bound (proved) and the exact-tracking motion
    warnings.extend(bound_warnings)
    verdict = judge_task(physics, robot, partition, scenario_targets(scenario), ee_desired, ee_rotation)
    summary["limits"], limit_entries = judge_limits(robot, partition, physics, scenario)
    apply_verdict(summary, verdict + limit_entries, completed)
    return ScenarioRun(
        scenario, planner, robot, partition, physics, plan, replay, reference, ee_desired, summary
    )


def _unreachable(robot, partition, scenario, q0) -> ScenarioRun | None:
    """A run that stops before planning, with its verdict, when the ee target is out of reach
    for any planner (:func:`fsjf.motion.reachability.check_ee_reachability`), else ``None``."""
    targets = passive_targets_si(robot, scenario)
    held = {} if targets is None else dict(zip(scenario.passive, targets, strict=True))
    report = check_ee_reachability(
        robot, q0, np.zeros(robot.nv), scenario.duration_s, scenario.plan["ee_target_m"], held
    )
    if report.feasible:
        return None
    physics = SimulationResult(
        t=np.zeros(1), q=q0[None, :].copy(), v=np.zeros((1, robot.nv)), tau=np.zeros((1, robot.nv)),
        tau_cmd=np.zeros((1, robot.nv)), status=NOT_RUN_STATUS, message=f"not run: {report.reason}",
        metadata=run_metadata(robot, partition, "not run", scenario.name, {"max_step": math.inf}),
    )  # fmt: skip
    summary = {
        "scenario": scenario.name, "title": f"{scenario.title}: {failure_set_text(partition)}",
        "planner": None, "planner_requested": None, "planner_reason": None,
        "method": "not run: the ee target is out of reach for any planner",
        "passive_joints": list(partition.passive), "active_joints": list(partition.active),
        "base_mass_kg": robot.base_mass_kg, "infeasible": report.reason, "completed": False, "t_end_s": 0.0,
        "stop_reason": (
            f"not run: the ee target is out of reach for any planner: {report.reason} "
            "(--attempt-infeasible / attempt_infeasible=True runs it anyway)"
        ),
        "status": NOT_RUN_STATUS,
        "message": physics.message,
        "notes": [],
        "warnings": [f"the ee target is out of reach for any planner: {report.reason}; nothing was run"],
    }  # fmt: skip
    entries = [
        target_entry(t.name, t.wanted if t.kind != "ee_final_orientation_deg" else None, None, math.nan,
                     t.tolerance, t.unit)
        for t in scenario_targets(scenario)
    ]  # fmt: skip
    apply_verdict(summary, entries, False)
    return ScenarioRun(scenario, "none", robot, partition, physics, summary=summary)
