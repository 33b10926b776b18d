"""Detection in the loop: the recovery starts when the momentum observer says so (``[detect]``).

:func:`detected_recovery`, called by :func:`fsjf.scenarios.events.event_task.run_event_task`:

1. **The undetected run.**  A digital controller at the telemetry rate (torques held between
   samples, :func:`fsjf.sim.events.simulate_with_events` with ``control_period_s``) that
   believes every joint active at the start is still active: it keeps commanding a joint
   after it fails.  The commands are recorded (``tau_cmd``) beside the applied torques.
2. **Levels from fault-free runs.**  The same controller on the same task without events;
   its telemetry, with ``calibration_runs`` independent noise draws, sets each row's level
   (:func:`fsjf.diagnosis.thresholds.calibrate_thresholds`).
3. **Detection.**  The undetected run's telemetry (noise seeded) through the observer (the
   scenario's model, or one perturbed by ``mass_uncertainty``): the detection time ``t_d`` is
   the first persistent crossing.  The decision (which joint, which kind) is made again from
   the telemetry up to ``t_d`` only, so nothing after the detection enters it.
4. **Recovery** from the state at ``t_d`` under the failure set the observer isolated
   (free-swinging and partial losses re-planned as free, locks as locked), by the same
   re-plan as the oracle recovery (:func:`fsjf.scenarios.events.event_recovery.replan`).  If
   the isolated set is not the one the physics has at ``t_d``, no re-plan is made for the
   wrong arm: the run stays undetected, and the summary says why.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from fsjf.diagnosis.report import diagnose
from fsjf.diagnosis.telemetry import Telemetry, sample_telemetry
from fsjf.errors import FsjfError
from fsjf.robot.perturbation import PlantUncertainty, perturb_robot
from fsjf.scenarios.events.event_recovery import replan, stitch
from fsjf.scenarios.events.event_report import peak_torques
from fsjf.scenarios.planners.task_reference import sample_trajectory
from fsjf.sim.events import simulate_with_events
from fsjf.sim.joint_modes import ModeSchedule
from fsjf.sim.replay import ee_positions


@dataclasses.dataclass
class DetectedRun:
    """``physics``: the run with the detected recovery (or the undetected run when nothing
    was detected or the isolation was wrong); ``summary``: JSON-ready ``detection`` record;
    ``warnings``: lines for the run's warnings; ``undetected``: the run before detection
    (to the end of the watch window), whose telemetry the observer judged."""

    physics: object
    summary: dict
    warnings: list
    undetected: object = None


def _telemetry(run, settings: dict, seed: int) -> Telemetry:
    return sample_telemetry(
        run.t, run.q, run.v, run.tau_cmd, rate_hz=settings["rate_hz"], angle_noise_deg=settings["noise_deg"],
        rate_noise_deg_s=settings["noise_deg_s"], seed=seed,
    )  # fmt: skip


def _before(run, index: int):
    """The event result ``run`` before its sample ``index`` (the recovery's first sample is
    that state), its modes and events up to that time."""
    t_end = float(run.t[index])
    segments = tuple((a, min(b, t_end), m) for a, b, m in run.mode_segments if a < t_end)
    return dataclasses.replace(
        run, t=run.t[:index], q=run.q[:index], v=run.v[:index], tau=run.tau[:index],
        tau_cmd=run.tau_cmd[:index], modes=run.modes[:index], mode_segments=segments,
        events=tuple(e for e in run.events if e.t_s <= t_end), dense=None,
    )  # fmt: skip


def detected_recovery(
    robot, scenario, q0, schedule: ModeSchedule, controller, armed: dict, settings: dict, *,
    trajectory, ee_target, passive_targets: dict, overrides: dict, tol: float, clock,
) -> DetectedRun:  # fmt: skip
    """Run the task with the failure found by the observer (module docstring).

    Args:
        schedule: the run's mode schedule; ``armed``: the modes after its first instant
            (what the controller believes throughout).
        controller: the nominal controller (``closed_loop(t, q, v, modes)``).
        settings: the ``[detect]`` settings (:func:`fsjf.scenarios.events.detect_spec.parse_detect`).
        trajectory, ee_target, passive_targets, overrides: as the oracle recovery gets them.
    """
    duration, rate = scenario.duration_s, settings["rate_hz"]
    grid = np.arange(int(np.floor(duration * rate + 1e-9)) + 1) / rate
    # the runs before detection need not go past the watch window after the last timed event
    timed = [e.t_s for e in schedule.events if e.t_s is not None]
    conditions = len(timed) < len(schedule.events)
    horizon = duration if conditions or not timed else min(duration, max(timed) + settings["watch_s"])
    watched = ModeSchedule.for_robot(
        robot, dict(schedule.initial_modes), [e for e in schedule.events if e.t_s is None or e.t_s <= horizon],
        t_span=(0.0, horizon),
    )  # fmt: skip
    believed = [k for k, m in armed.items() if m == "active"]
    common = {
        "t_eval": grid[grid <= horizon + 1e-9],
        "rtol": tol,
        "atol": tol,
        "scenario": scenario.name,
        "control_period_s": 1.0 / rate,
    }

    def believing(t, q, v, modes):
        return controller.closed_loop(t, q, v, armed)

    undetected = simulate_with_events(
        robot, q0, np.zeros(robot.nv), (0.0, horizon), watched, believing, believed_active=believed,
        **common, **clock(),
    )  # fmt: skip
    quiet = ModeSchedule.for_robot(robot, dict(armed), [], t_span=(0.0, horizon))  # the modes after t = 0
    fault_free = simulate_with_events(
        robot, q0, np.zeros(robot.nv), (0.0, horizon), quiet, believing, believed_active=believed,
        **common, **clock(),
    )  # fmt: skip
    for name, run in (
        ("the run before detection", undetected),
        ("the fault-free calibration run", fault_free),
    ):
        if run.status != 0 or run.t.size < 2:
            raise FsjfError(f"detect: {name} stopped at t = {float(run.t[-1]):.4g} s: {run.message}")
    seed = int(settings["seed"])
    calibration = [
        _telemetry(fault_free, settings, seed + 1 + i) for i in range(settings["calibration_runs"])
    ]
    observer_robot = robot
    if settings["mass_uncertainty"] > 0.0:
        uncertainty = PlantUncertainty.relative(settings["mass_uncertainty"])
        observer_robot = perturb_robot(robot, uncertainty, np.random.default_rng(seed))
    options = {"gain": settings["gain_per_s"], "factor": settings["factor"], "floor": settings["floor_nm"],
               "persistence_s": settings["persistence_s"], "model_error": settings["mass_uncertainty"],
               "smoothing_per_s": settings["smoothing_per_s"]}  # fmt: skip
    telemetry = _telemetry(undetected, settings, seed)
    whole = diagnose(observer_robot, telemetry, calibration, **options)
    first_event = min((e.t_s for e in undetected.events if e.t_s > 0.0), default=None)
    summary = {
        "settings": dict(settings), "t_fault_s": first_event, "watched_until_s": horizon,
        "levels_nm": whole.as_dict()["levels_nm"], "fault_free_alarms": [],
        "undetected_run": {"completed": undetected.status == 0, "t_end_s": float(undetected.t[-1]),
                           "message": undetected.message},
    }  # fmt: skip
    fresh = _telemetry(fault_free, settings, seed + 1 + settings["calibration_runs"])  # not calibrated on
    summary["fault_free_alarms"] = [
        f.joint for f in diagnose(observer_robot, fresh, whole.thresholds, **_decide_only(options)).faults
    ]
    warnings: list = []
    if not whole.faults:
        summary.update(
            detected=False, t_detect_s=None, delay_s=None, isolated=None, diagnosis=whole.as_dict()
        )
        warnings.append(
            f"detect: the observer detected no fault by t = {horizon:.4g} s ({settings['watch_s']:g} s after "
            "the last event): the run had no recovery"
        )
        return DetectedRun(undetected, summary, warnings, undetected)
    t_detect = min(f.detected_s for f in whole.faults)
    index = int(np.flatnonzero(telemetry.t <= t_detect + 1e-9)[-1])
    upto = Telemetry(
        t=telemetry.t[: index + 1], q=telemetry.q[: index + 1], v=telemetry.v[: index + 1],
        tau_cmd=telemetry.tau_cmd[: index + 1], rate_hz=telemetry.rate_hz, seed=telemetry.seed,
        angle_noise_deg=telemetry.angle_noise_deg, rate_noise_deg_s=telemetry.rate_noise_deg_s,
    )  # fmt: skip
    report = diagnose(observer_robot, upto, whole.thresholds, **_decide_only(options))
    isolated = dict(armed)
    for fault in report.faults:
        isolated[fault.joint] = "locked" if fault.kind == "locked" else "free"
    run_index = int(
        np.flatnonzero(np.abs(undetected.t - telemetry.t[index]) <= 1e-9 * max(1.0, duration))[-1]
    )
    truth = {k: str(m) for k, m in zip(undetected.joint_numbers, undetected.modes[run_index], strict=True)}
    q_d, v_d = undetected.q[run_index], undetected.v[run_index]
    ee_error = None
    if trajectory is not None:
        desired, _ = sample_trajectory(trajectory, [float(undetected.t[run_index])])
        ee_error = float(np.linalg.norm(ee_positions(robot, q_d[None, :])[0] - desired[0]))
    summary.update(
        detected=True, t_detect_s=float(undetected.t[run_index]),
        delay_s=None if first_event is None else float(undetected.t[run_index]) - first_event,
        isolated={str(f.joint): f.kind for f in report.faults}, isolation_correct=isolated == truth,
        ee_error_at_detection_m=ee_error, diagnosis=report.as_dict(),
    )  # fmt: skip
    if isolated != truth:
        wrong = {k: (isolated[k], truth[k]) for k in truth if isolated[k] != truth[k]}
        warnings.append(
            "detect: the observer isolated another failure set than the physics has at t = "
            f"{summary['t_detect_s']:.4g} s (joint: (isolated, true) {wrong}): no re-plan is made for "
            "the wrong arm, the run has no recovery"
        )
        return DetectedRun(undetected, summary, warnings, undetected)
    rest = np.concatenate([[summary["t_detect_s"]], grid[grid > summary["t_detect_s"] + 1e-9]])
    recovery = replan(
        robot, scenario, summary["t_detect_s"], q_d, v_d, isolated, ee_target, passive_targets,
        t_eval=rest, overrides=overrides, rtol=tol, atol=tol,
    )  # fmt: skip
    warnings.extend(f"detected recovery: {w}" for w in recovery.warnings)
    physics = stitch(_before(undetected, run_index), recovery)
    summary["recovery"] = recovery.summary
    summary["peak_torque_Nm"] = peak_torques(robot, physics)
    return DetectedRun(physics, summary, warnings, undetected)


def _decide_only(options: dict) -> dict:
    """The options of :func:`~fsjf.diagnosis.report.diagnose` once the levels are set."""
    return {"gain": options["gain"], "model_error": options["model_error"]}


__all__ = ["DetectedRun", "detected_recovery"]
