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
"""

from __future__ import annotations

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
    observer = robot
    if settings.mass_uncertainty > 0.0:
        uncertainty = PlantUncertainty.relative(settings.mass_uncertainty)
        observer = perturb_robot(robot, uncertainty, np.random.default_rng(settings.seed))
    return diagnose(
        observer, observed, twins, gain=settings.gain_per_s, factor=settings.factor,
        floor=settings.floor_nm, persistence_s=settings.persistence_s, model_error=settings.mass_uncertainty,
    )  # fmt: skip


__all__ = ["RecordSettings", "diagnose_record", "record_rate_hz"]
