"""A scenario run whose joints change mode during the task (issue 15), with and without recovery.

The run (:func:`run_event_task`, called by :func:`fsjf.scenarios.runner.run_scenario` when a
scenario has events):

1. The nominal controller of the failure set at the start: for ``kind = "pd"`` eq 82's PD
   (:class:`~fsjf.scenarios.events.event_control.PDLaw`); for ``kind = "plan"`` the first-order
   plan of the scenario's planner (exact or paper; ``auto`` picks exact where it exists)
   tracked by computed torque (:class:`~fsjf.scenarios.events.event_control.PlanTracker`).
2. Without recovery (open loop): the zero-torque physics with every event; after the first
   event that changes the modes, the old plan's active torques continue as planned (a
   joint that went free loses its torque; a PD law keeps running as it was).
3. With recovery (``[recovery] replan = true``, the default): the same run stopped at the
   first event after the start, then the rest of the task re-planned from the moving state
   under the new partition and executed with feedback
   (:func:`fsjf.scenarios.events.event_recovery.replan`).  Events after that first one are not
   part of the recovery run (said in the notes).

4. With ``[detect]`` (:mod:`fsjf.scenarios.events.detect_spec`): the recovery that starts when
   the momentum observer detects the failure, under the failure set it isolated
   (:mod:`fsjf.scenarios.events.event_detect`).

Every run is judged against the ORIGINAL targets (:mod:`fsjf.scenarios.targets`); the
summary's ``task`` / ``task_met`` are the run with recovery (the detected one with
``[detect]``, else the oracle's; the open-loop run when ``replan = false``);
``without_recovery`` and, with ``[detect]``, ``oracle_recovery`` hold the others, and
``comparison`` puts the three side by side.
"""

from __future__ import annotations

import time

import numpy as np

from fsjf.coupling.first_order import first_order_coupling
from fsjf.coupling.partition import Partition
from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import Robot
from fsjf.scenarios.events.event_control import PDLaw, PlanTracker, switching
from fsjf.scenarios.events.event_detect import detected_recovery
from fsjf.scenarios.events.event_recovery import replan, stitch
from fsjf.scenarios.events.event_report import event_records, momentum_continuity, peak_torques
from fsjf.scenarios.events.event_spec import check_events, initial_modes, mode_events
from fsjf.scenarios.headline import physics_headline
from fsjf.scenarios.joint_inputs import passive_targets_si
from fsjf.scenarios.limit_targets import judge_limits
from fsjf.scenarios.planners.planner_choice import choose_planner
from fsjf.scenarios.planners.task_reference import (
    build_task,
    constant_reference,
    sample_trajectory,
    scenario_first_order_plan,
)
from fsjf.scenarios.targets import (
    apply_verdict,
    failure_set_text,
    judge_task,
    scenario_targets,
)
from fsjf.sim.budget import BUDGET_STATUS
from fsjf.sim.events import simulate_with_events
from fsjf.sim.joint_modes import ModeSchedule
from fsjf.sim.monitors import relative_momentum_drift
from fsjf.sim.replay import ee_positions


def _nominal(robot: Robot, partition: Partition, scenario, q0, planner: str):
    """``(controller, plan, trajectory, planner, reason, method)`` of the failure set at the start."""
    if planner not in ("auto", "exact", "paper"):
        raise InvalidArgumentError(
            f"planner for scenario {scenario.name} with events", planner, "auto, exact or paper"
        )
    if scenario.kind == "pd":
        pd = scenario.pd
        ref = constant_reference(passive_targets_si(robot, scenario))
        form = "paper" if planner == "paper" else "exact"
        law = PDLaw(robot, partition, ref, pd["kp"], pd["kd"], form)
        reason = "a PD scenario: its task is the PD law of eq 82" if planner == "auto" else None
        return law, None, None, form, reason, f"second-order PD (eq 82, {form}) with joint-mode events"
    reason = None
    if planner == "auto":
        planner, reason = choose_planner(robot, partition, scenario, q0, check_limits=False)
    check = first_order_coupling(robot, partition, q0, "exact")
    if planner == "exact" and not check.exists:
        raise InvalidArgumentError(
            f"planner for scenario {scenario.name} with events",
            planner,
            "a failure set at the start with an exact first-order plan (exact or paper; "
            + ("" if check.exists else f"here: {check.reason}; ")
            + "the nominal run of an event scenario tracks a first-order plan)",
        )
    rows, velocity, _, trajectory = build_task(robot, partition, scenario, q0)
    plan = scenario_first_order_plan(robot, partition, scenario, q0, rows, velocity, planner)
    method = f"first-order plan ({planner}) tracked by computed torque, with joint-mode events"
    return PlanTracker(robot, partition, plan), plan, trajectory, planner, reason, method


def _armed_modes(schedule: ModeSchedule) -> dict:
    modes = dict(schedule.initial_modes)
    for i in schedule.timed_events:
        if schedule.events[i].t_s == schedule.t_span[0]:
            modes[schedule.events[i].joint] = schedule.events[i].becomes
    return modes


def _verdict(robot, partition, scenario, physics, targets, trajectory, duration) -> tuple[list, dict, bool]:
    ee_desired, ee_rotation = sample_trajectory(trajectory, physics.t)
    if ee_desired is not None:  # the viewer draws it
        physics.metadata["ee_desired_path_m"] = ee_desired.tolist()
    entries = judge_task(physics, robot, partition, targets, ee_desired, ee_rotation)
    limits, limit_entries = judge_limits(robot, partition, physics, scenario)
    completed = physics.status == 0 and abs(float(physics.t[-1]) - duration) <= 1e-9 * max(1.0, duration)
    return entries + limit_entries, limits, bool(completed)


def _headline(robot, partition, physics, targets_si, ee_target) -> dict:
    """:func:`~fsjf.scenarios.headline.physics_headline`, each passive joint's effort taken
    where that joint is free (a locked joint's row holds its brake torque)."""
    out = physics_headline(robot, partition, physics, targets_si, ee_target)
    for record in out["passive_effort_max"]:
        free = physics.tau[physics.mode_of(record["joint"]) == "free", robot.v_index(record["joint"])]
        record["max"] = float(np.abs(free).max(initial=0.0))
        record["meaning"] = "max |effort| while the joint is free"
    return out


def _comparison(robot, physics, entries, completed, oracle, summary, ee_target) -> list[dict]:
    """The three recoveries side by side: oracle (re-plan at the failure), detected (at the
    detection), none (open loop); ee error at the end [m], task met, peak |tau| [N m]."""
    detection, none = summary["detection"], summary["without_recovery"]
    rows = [
        ("oracle recovery", summary["recovery"]["t_s"] if summary["recovery"] else None, oracle),
        ("detected recovery", detection.get("t_detect_s"), {
            "ee_final_error_m": ee_error_m(robot, physics, ee_target),
            "task_met": bool(completed and all(e["met"] for e in entries)),
            "peak_torque_Nm": peak_torques(robot, physics)}),
        ("no recovery", None, none),
    ]  # fmt: skip
    return [
        {"run": name, "replan_at_s": at, "ee_final_error_m": r["ee_final_error_m"], "task_met": r["task_met"],
         "peak_torque_Nm": max(r["peak_torque_Nm"].values(), default=0.0)}
        for name, at, r in rows
    ]  # fmt: skip


def ee_error_m(robot: Robot, run, ee_target) -> float | None:
    """|ee(q at the run's end) - ee_target| [m], or ``None`` without an ee target."""
    if ee_target is None:
        return None
    return float(np.linalg.norm(ee_positions(robot, run.q[-1:])[0] - np.asarray(ee_target)))


def run_event_task(
    scenario, robot: Robot, q0: np.ndarray, events: tuple[dict, ...], planner: str, *,
    clock, ocp_overrides: dict | None = None, tol: float = 1e-12, samples_per_s: int = 30,
) -> dict:  # fmt: skip
    """Run ``scenario`` with ``events`` (normalized event dicts) (module docstring).

    Returns:
        The fields of :class:`fsjf.scenarios.runner.ScenarioRun` as a dict (``physics`` an
        :class:`~fsjf.sim.event_result.EventResult`; ``summary`` with ``events``,
        ``momentum_continuity``, ``recovery``, ``without_recovery``, ``task``, ``task_met``).

    Raises:
        ScenarioError / JointNumberError / InvalidArgumentError / PartitionError: events that
        do not fit the robot (:class:`~fsjf.sim.joint_modes.ModeSchedule`'s checks).
    """
    start = time.perf_counter()
    duration = scenario.duration_s
    check_events(
        events, scenario.passive, scenario.locked, robot.n_joints, duration, scenario.source or scenario.name
    )
    schedule = ModeSchedule.for_robot(
        robot, initial_modes(scenario.passive, scenario.locked), mode_events(events), t_span=(0.0, duration)
    )
    partition = Partition.for_robot(robot, scenario.passive)
    controller, plan, trajectory, planner_used, reason, method = _nominal(
        robot, partition, scenario, q0, planner
    )
    t_eval = np.linspace(0.0, duration, int(round(duration * samples_per_s)) + 1)
    common = {"t_eval": t_eval, "rtol": tol, "atol": tol, "scenario": scenario.name}
    targets = scenario_targets(scenario)
    targets_si = passive_targets_si(robot, scenario)
    ee_target = scenario.plan.get("ee_target_m") or scenario.recovery.get("ee_target_m")
    notes, warnings = [], []
    open_loop = simulate_with_events(
        robot, q0, np.zeros(robot.nv), (0.0, duration), schedule, switching(controller, _armed_modes(schedule)),
        **common, **clock(),
    )  # fmt: skip
    physics, recovery = open_loop, None
    passive_targets = {} if targets_si is None else dict(zip(scenario.passive, targets_si, strict=True))
    overrides = {**{k: scenario.recovery[k] for k in ("knots", "max_iterations") if k in scenario.recovery},
                 **{k: v for k, v in (ocp_overrides or {}).items() if v is not None}}  # fmt: skip
    if scenario.recovery.get("replan", True):
        before = simulate_with_events(
            robot, q0, np.zeros(robot.nv), (0.0, duration), schedule, controller.closed_loop,
            stop_after_event=True, **common, **clock(),
        )  # fmt: skip
        mid = [e for e in before.events if e.t_s > 0.0]
        if mid and before.status == 0 and mid[-1].t_s < duration:
            t_e, last = mid[-1].t_s, mid[-1]
            modes = {k: str(m) for k, m in zip(before.joint_numbers, before.modes[-1], strict=True)}
            for e in before.events:
                if e.t_s == t_e:
                    modes[e.joint] = e.new_mode
            rest = np.concatenate([[t_e], t_eval[t_eval > t_e + 1e-9]])
            recovery = replan(
                robot, scenario, t_e, last.q, last.v_after, modes, ee_target, passive_targets,
                t_eval=rest, overrides=overrides, rtol=tol, atol=tol,
            )  # fmt: skip
            warnings.extend(recovery.warnings)
            physics = stitch(before, recovery)
            later = [e for e in open_loop.events if e.t_s > t_e]
            if later:
                notes.append(
                    f"{len(later)} event(s) after the re-plan at t = {t_e:g} s are not in the recovery run"
                )
        else:
            physics = before
            notes.append("no event after the start changed the modes: nothing to recover from")
    entries, limits, completed = _verdict(robot, partition, scenario, physics, targets, trajectory, duration)
    detection, oracle = None, None
    if scenario.recovery.get("detect") is not None:
        oracle = {"ee_final_error_m": ee_error_m(robot, physics, ee_target), "completed": completed,
                  "task": entries, "task_met": bool(completed and all(e["met"] for e in entries)),
                  "peak_torque_Nm": peak_torques(robot, physics)}  # fmt: skip
        detected = detected_recovery(
            robot, scenario, q0, schedule, controller, _armed_modes(schedule), scenario.recovery["detect"],
            trajectory=trajectory, ee_target=ee_target, passive_targets=passive_targets, overrides=overrides,
            tol=tol, clock=clock,
        )  # fmt: skip
        physics, detection = detected.physics, detected.summary
        warnings.extend(detected.warnings)
        entries, limits, completed = _verdict(
            robot, partition, scenario, physics, targets, trajectory, duration
        )
    ol_entries, _, ol_completed = _verdict(
        robot, partition, scenario, open_loop, targets, trajectory, duration
    )
    if not completed:
        why = "the wall-time budget ran out" if physics.status == BUDGET_STATUS else physics.message
        warnings.append(
            f"the simulation stopped at t = {float(physics.t[-1]):.4g} s of {duration:g} s ({why})"
        )
    rel_drift, scale = relative_momentum_drift(robot, physics.q, physics.v)

    summary = {
        "scenario": scenario.name,
        "title": f"{scenario.title}: {failure_set_text(partition)} at the start, then joint-mode events",
        "planner": planner_used, "planner_requested": planner, "planner_reason": reason, "method": method,
        "passive_joints": list(partition.passive), "active_joints": list(partition.active),
        "locked_at_start": list(scenario.locked), "base_mass_kg": robot.base_mass_kg,
        **_headline(robot, partition, physics, targets_si, ee_target),
        "events": event_records(robot, physics, scale),
        "momentum_continuity": momentum_continuity(robot, physics, scale),
        "momentum_drift": float(rel_drift * scale), "momentum_drift_relative": rel_drift, "momentum_scale": scale,
        "peak_active_torque_Nm": float(np.abs(physics.tau[:, partition.active_indices]).max()),
        "peak_torque_Nm": peak_torques(robot, physics),
        "recovery": None if recovery is None else recovery.summary,
        "without_recovery": {
            "meaning": "open loop after the first event: the old plan's active torques continue "
            "(a joint no longer active loses its torque; a PD law keeps running)",
            "ee_final_error_m": ee_error_m(robot, open_loop, ee_target), "peak_torque_Nm": peak_torques(robot, open_loop),
            "completed": ol_completed, "task": ol_entries,
            "task_met": bool(ol_completed and all(e["met"] for e in ol_entries)),
        },
        "wall_s": float(physics.wall_s), "total_wall_s": time.perf_counter() - start,
        "completed": completed, "t_end_s": float(physics.t[-1]), "status": int(physics.status),
        "message": physics.message, "notes": notes, "warnings": warnings, "limits": limits,
    }  # fmt: skip
    if detection is not None:
        summary["detection"], summary["oracle_recovery"] = detection, oracle
        summary["comparison"] = _comparison(robot, physics, entries, completed, oracle, summary, ee_target)
    apply_verdict(summary, entries, completed)
    return {
        "scenario": scenario, "planner": planner_used, "robot": robot, "partition": partition,
        "physics": physics, "plan": plan, "replay": None, "reference": None, "ee_desired_m": None,
        "summary": summary,
    }  # fmt: skip


__all__ = ["run_event_task"]
