"""Diagnose a recorded run: its telemetry, levels from its fault-free twin, the decision.

A run's record holds the applied torques ``tau`` beside the commanded ones ``tau_cmd``
(:class:`fsjf.sim.results.SimulationResult`).  :func:`diagnose_record` judges the record as an
operator would see it (sampled at ``rate_hz``, with seeded sensor noise, through an observer
whose model may be off by ``mass_uncertainty``), and sets the levels on fault-free runs of
the same motion: the **fault-free twin** of the record is the same motion with the commands
equal to the applied torques, what an arm whose every joint works would have been commanded
to move exactly so.  Its residual is the observer's own error along this motion (integration,
model and noise, nothing else), and ``calibration_runs`` independent noise draws of it set
each row's level (:func:`fsjf.diagnosis.thresholds.calibrate_thresholds`).

A brake that locks a moving joint stops it by an impulse, ``M (v+ - v-) = e_k J_k``
(:class:`fsjf.sim.event_result.ModeChange`), which no sampled torque holds.  A working arm
moving exactly so would have applied that impulse too, so the twin's applied torque carries
it, spread over the telemetry interval in which the velocity jumps (:func:`brake_impulses`,
read from the record's ``metadata["mode_events"]``; :func:`twin_torques`), and its held torque
over each interval is the time mean of the applied torques there (a lock between two
telemetry samples changes the applied torque mid-interval).  Without it the twin's residual on the
locked joint jumps by ``K_O J_k`` at the lock, and that row's level rises with it (measured:
56 N m against 0.1 N m on the other rows, a 3 s record of ``tests/diagnosis``), hiding the
lock it is there to find.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any

import numpy as np

from fsjf.diagnosis.report import DiagnosisReport, diagnose
from fsjf.diagnosis.telemetry import check_series, sample_telemetry
from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import Robot
from fsjf.robot.perturbation import PlantUncertainty, perturb_robot


@dataclass(frozen=True)
class RecordSettings:
    """How a record is judged.

    Attributes:
        rate_hz: telemetry rate [Hz] > 0 (``None``: the record's own, :func:`record_rate_hz`).
        noise_deg: joint-angle noise std [deg] >= 0.
        noise_deg_s: joint- and base-rate noise std [deg/s] >= 0.
        mass_uncertainty: relative bound in [0, 1) of the observer model's error (link masses,
            inertias, centroids; :func:`fsjf.robot.perturbation.perturb_robot`).
        seed: the noise and model seed (the record's draw is ``seed``, the calibration draws
            ``seed + 1`` ...).
        gain_per_s, factor, floor_nm, persistence_s, calibration_runs: the observer gain
            [1/s] and the level rule (:mod:`fsjf.diagnosis.thresholds`).
        smoothing_per_s: the smoothed channel's pole K_S [1/s] (0: the raw residual only).
    """

    rate_hz: float | None = None
    noise_deg: float = 0.0
    noise_deg_s: float = 0.0
    mass_uncertainty: float = 0.0
    seed: int = 0
    gain_per_s: float = 5.0
    factor: float = 3.0
    floor_nm: float = 0.1
    persistence_s: float = 0.05
    calibration_runs: int = 3
    smoothing_per_s: float = 5.0


def record_rate_hz(t: np.ndarray) -> float:
    """The sample rate [Hz] of a record's times ``t`` (N,) [s]: 1 / the median interval (an
    event run adds samples at its event times off the grid; the telemetry skips them), or
    InvalidArgumentError when fewer than half the intervals are that one."""
    steps = np.diff(np.unique(t))
    if steps.size == 0:
        raise InvalidArgumentError("rate_hz", None, "a telemetry rate [Hz]: the record has one sample")
    step = float(np.median(steps))
    if np.mean(np.abs(steps - step) <= 1e-6 * step) < 0.5:
        raise InvalidArgumentError(
            "rate_hz", None, "a telemetry rate [Hz]: the record's samples are not evenly spaced"
        )
    return float(1.0 / step)


def brake_impulses(robot: Robot, record: Any) -> list[tuple[float, np.ndarray]]:
    """``[(t_s [s], J (nv,) [N m s])]``: the brake impulses of a record's locks, from its
    ``metadata["mode_events"]`` (``impulse_Nms`` per joint; none when the record has no events)."""
    out = []
    for event in (getattr(record, "metadata", None) or {}).get("mode_events", []):
        impulse = np.zeros(robot.nv)
        for joint, value in (event.get("impulse_Nms") or {}).items():
            impulse[robot.v_index(int(joint))] = float(value)
        if impulse.any():
            out.append((float(event["t_s"]), impulse))
    return out


def _with_lock_samples(record_t, applied, impulses):
    """The record's (times, applied torques) with a sample added at each lock that falls
    between two record samples: the torques held before it, but on the braked rows the
    brake's, i.e. the next sample's (the controller's knots are unchanged by the lock)."""
    t, tau = record_t, applied
    for t_s, impulse in impulses:
        i = int(np.searchsorted(t, t_s, side="right") - 1)
        if i < 0 or i >= t.size - 1 or t_s - t[i] <= 1e-9 * max(1.0, abs(t_s)):
            continue
        row = tau[i].copy()
        rows = impulse != 0.0
        row[rows] = tau[i + 1, rows]
        t, tau = np.insert(t, i + 1, t_s), np.insert(tau, i + 1, row, axis=0)
    return t, tau


def twin_torques(record_t, applied, record_v, ts, impulses) -> np.ndarray:
    """(len(ts), nv) the twin's torque held over each telemetry interval ``[ts_j, ts_j+1)``
    [N m]: the mean of the record's applied torques over it (each held until the record's
    next sample, so an event between two telemetry samples is weighted by its time), plus
    ``J / interval`` for each brake impulse (``impulses``, :func:`brake_impulses`) in the
    interval where its velocity jump falls.  A record sample at the event time may hold the
    velocity before or after the jump: the jump is put in the neighbouring record interval
    whose velocity change on the braked rows is the larger.  The last row is the record's last
    torque (it is held over no interval).

    Args:
        record_t: (N,) the record's sample times [s], strictly increasing.
        applied: (N, nv) the applied generalized forces there [N, N m] (base rows 0).
        record_v: (N, nv) the record's velocities (LOCAL base twist, then joint rates [rad/s]).
        ts: (M,) the telemetry's sample times [s], among ``record_t``.
        impulses: ``[(t_s [s], J (nv,) [N m s])]`` (:func:`brake_impulses`).
    """
    record_t, applied, ts = np.asarray(record_t), np.asarray(applied), np.asarray(ts)
    held_t, held = _with_lock_samples(record_t, applied, impulses)
    integral = np.concatenate(
        [np.zeros((1, held.shape[1])), np.cumsum(held[:-1] * np.diff(held_t)[:, None], axis=0)]
    )
    at = np.stack([np.interp(ts, held_t, integral[:, c]) for c in range(held.shape[1])], axis=1)
    tau = np.empty((ts.size, applied.shape[1]))
    tau[:-1] = np.diff(at, axis=0) / np.diff(ts)[:, None]
    tau[-1] = applied[-1]
    for t_s, impulse in impulses:
        i = int(np.clip(np.searchsorted(record_t, t_s, side="right") - 1, 0, record_t.size - 2))
        rows = impulse != 0.0
        if i > 0 and t_s - record_t[i] <= 1e-9 * max(1.0, abs(t_s)):  # a sample at the event time
            before = np.abs(record_v[i, rows] - record_v[i - 1, rows]).sum()
            after = np.abs(record_v[i + 1, rows] - record_v[i, rows]).sum()
            i = i - 1 if before > after else i
        j = int(np.searchsorted(ts, record_t[i] + 1e-9 * max(1.0, abs(record_t[i])), side="right") - 1)
        if 0 <= j < ts.size - 1:
            tau[j] += impulse / (ts[j + 1] - ts[j])
    return tau


def diagnose_record(
    robot: Robot, record: Any, settings: RecordSettings = RecordSettings()
) -> DiagnosisReport:
    """Detect, isolate and classify the joint faults of ``record`` (module docstring).

    Args:
        robot: the plant's model (the record's robot).
        record: ``t (N,)`` [s], ``q (N, nq)``, ``v (N, nv)``, ``tau (N, nv)`` applied and
            ``tau_cmd (N, nv)`` commanded [N m] (a :class:`~fsjf.sim.results.SimulationResult`).
        settings: :class:`RecordSettings`.

    Returns:
        A :class:`~fsjf.diagnosis.report.DiagnosisReport`: the faults (joint, kind, fitted start
        and detection time [s], lost fraction, confidence), the joints not detectable yet
        (their commanded torque [N m] against their level [N m]), the residual (N, nv) [N m].

    Raises:
        InvalidArgumentError: a record without ``tau_cmd``, arrays of different lengths, NaN,
            a rate whose sample times are not among the record's, bad settings.
    """
    if getattr(record, "tau_cmd", None) is None:
        raise InvalidArgumentError(
            "tau_cmd",
            None,
            "a record with the commanded torques (files written before fsjf recorded them have none: run the scenario again)",
        )
    t, q, v, tau_cmd = check_series(record.t, record.q, record.v, record.tau_cmd, nq=robot.nq, nv=robot.nv)
    _, _, _, tau = check_series(record.t, record.q, record.v, record.tau, nq=robot.nq, nv=robot.nv)
    keep = np.concatenate([np.diff(t) > 0.0, [True]])  # a stitched record repeats a time
    t, q, v, tau, tau_cmd = t[keep], q[keep], v[keep], tau[keep], tau_cmd[keep]
    rate = record_rate_hz(t) if settings.rate_hz is None else settings.rate_hz
    if not 0.0 <= settings.mass_uncertainty < 1.0:
        raise InvalidArgumentError(
            "mass_uncertainty", settings.mass_uncertainty, "a relative bound in [0, 1)"
        )
    noise = {"angle_noise_deg": settings.noise_deg, "rate_noise_deg_s": settings.noise_deg_s}
    applied = tau.copy()
    applied[:, :6] = 0.0
    observed = sample_telemetry(t, q, v, tau_cmd, rate_hz=rate, seed=settings.seed, **noise)
    twins = [
        sample_telemetry(t, q, v, applied, rate_hz=rate, seed=settings.seed + 1 + i, **noise)
        for i in range(settings.calibration_runs)
    ]
    if twins:
        held = twin_torques(t, applied, v, twins[0].t, brake_impulses(robot, record))
        twins = [dataclasses.replace(twin, tau_cmd=held) for twin in twins]
    observer = robot
    if settings.mass_uncertainty > 0.0:
        uncertainty = PlantUncertainty.relative(settings.mass_uncertainty)
        observer = perturb_robot(robot, uncertainty, np.random.default_rng(settings.seed))
    return diagnose(
        observer, observed, twins, gain=settings.gain_per_s, factor=settings.factor,
        floor=settings.floor_nm, persistence_s=settings.persistence_s, model_error=settings.mass_uncertainty,
        smoothing_per_s=settings.smoothing_per_s,
    )  # fmt: skip


__all__ = ["RecordSettings", "brake_impulses", "diagnose_record", "record_rate_hz", "twin_torques"]
