"""The whole chain: telemetry -> momentum residual -> thresholds -> decisions, as one report.

:func:`diagnose` takes the record to judge and the fault-free records that set the levels
(or levels already calibrated), runs :func:`~fsjf.diagnosis.observer.momentum_residual`,
:func:`~fsjf.diagnosis.thresholds.calibrate_thresholds` and
:func:`~fsjf.diagnosis.decision.decide`, and returns a :class:`DiagnosisReport` whose
:meth:`~DiagnosisReport.as_dict` is JSON-safe (plain numbers, lists and ``None``; no NaN).
Joints are numbered 1..n (paper numbering); base rows are Pinocchio's LOCAL base frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass

from fsjf.diagnosis.decision import Coupled, FaultDecision, Undetectable, decide
from fsjf.diagnosis.observer import MomentumResidual, momentum_residual
from fsjf.diagnosis.telemetry import Telemetry
from fsjf.diagnosis.thresholds import ResidualThresholds, calibrate_thresholds, persistent_crossings
from fsjf.errors import InvalidArgumentError
from fsjf.robot.model import Robot

#: Names of the six base rows of the residual (LOCAL base frame).
BASE_ROWS = ("force x", "force y", "force z", "torque x", "torque y", "torque z")


@dataclass(frozen=True, eq=False)
class DiagnosisReport:
    """What the detector concluded from one record.

    Attributes:
        faults: the fault found, none or one (:class:`FaultDecision`; one fault per record,
            :mod:`fsjf.diagnosis.decision`).
        not_detectable: joints whose loss could not be seen yet (:class:`Undetectable`).
        healthy: joint numbers judged healthy (a total loss would have crossed the level).
        base_alarms: names of the base rows (:data:`BASE_ROWS`) whose residual crossed its
            level persistently: a model error or an external wrench, not a joint fault.
        residual: the :class:`MomentumResidual` of the record: ``t`` (N,) [s], ``r`` (N, nv)
            [N, N m] (base rows in the LOCAL base frame, then the joints).
        thresholds: the :class:`ResidualThresholds` used: ``levels`` (nv,) [N, N m].
        coupled: the other joints whose rows crossed their levels (:class:`Coupled`): the
            isolated fault's leak through the model error, or the motion after it.
    """

    faults: tuple[FaultDecision, ...]
    not_detectable: tuple[Undetectable, ...]
    healthy: tuple[int, ...]
    base_alarms: tuple[str, ...]
    residual: MomentumResidual
    thresholds: ResidualThresholds
    coupled: tuple[Coupled, ...] = ()

    def as_dict(self) -> dict:
        """JSON-safe summary (no arrays but the per-joint levels; ``None`` where undefined)."""
        res, th = self.residual, self.thresholds
        return {
            "faults": [f.as_dict() for f in self.faults],
            "not_detectable": [u.as_dict() for u in self.not_detectable],
            "healthy": list(self.healthy),
            "coupled": [c.as_dict() for c in self.coupled],
            "base_alarms": list(self.base_alarms),
            "levels_nm": {str(k): float(th.levels[res.row(k)]) for k in res.joint_numbers},
            "smoothing_per_s": th.smoothing_per_s,
            "smoothed_levels_nm": None
            if th.smoothed_levels is None
            else {str(k): float(th.smoothed_levels[res.row(k)]) for k in res.joint_numbers},
            "persistence_s": th.persistence_s,
            "threshold_rule": {"factor": th.factor, "floor": th.floor, "calibration_runs": th.runs},
            "gain_per_s": {str(k): float(res.gain[res.row(k)]) for k in res.joint_numbers},
            "span_s": [float(res.t[0]), float(res.t[-1])],
        }


def _residual(robot: Robot, tel: Telemetry, gain) -> MomentumResidual:
    if not isinstance(tel, Telemetry):
        raise InvalidArgumentError("telemetry", tel, "a Telemetry (fsjf.diagnosis.sample_telemetry)")
    return momentum_residual(robot, tel.t, tel.q, tel.v, tel.tau_cmd, gain)


def diagnose(
    robot: Robot,
    telemetry: Telemetry,
    fault_free: Sequence[Telemetry] | ResidualThresholds,
    *,
    gain: float = 5.0,
    factor: float = 3.0,
    floor: float = 0.5,
    persistence_s: float = 0.1,
    smoothing_per_s: float | None = 5.0,
    **decide_options,
) -> DiagnosisReport:
    """Detect, isolate and classify joint faults in ``telemetry``.

    Args:
        robot: the observer's model.
        telemetry: the record to judge.
        fault_free: fault-free records of the same robot (the levels are calibrated on
            them with ``factor``, ``floor`` [N m], ``persistence_s`` [s] and
            ``smoothing_per_s``) or ready :class:`ResidualThresholds`.
        gain: observer gain K_O [1/s], scalar or (nv,).
        smoothing_per_s: the smoothed channel's pole K_S [1/s] (``None`` or 0: the raw
            residual only; :mod:`fsjf.diagnosis.thresholds`).  Ignored with ready thresholds, which
            carry their own.
        decide_options: ``settle``, ``window_s``, ``locked_rate_deg_s``, ``free_tolerance``,
            ``model_error`` of :func:`~fsjf.diagnosis.decision.decide`.

    Returns:
        A :class:`DiagnosisReport`.
    """
    residual = _residual(robot, telemetry, gain)
    if isinstance(fault_free, ResidualThresholds):
        thresholds = fault_free
    else:
        calib = [_residual(robot, tel, gain) for tel in fault_free]
        thresholds = calibrate_thresholds(
            calib,
            factor=factor,
            floor=floor,
            persistence_s=persistence_s,
            smoothing_per_s=smoothing_per_s,
        )
    found = decide(residual, telemetry, thresholds, **decide_options)
    base = tuple(BASE_ROWS[c.row] for c in persistent_crossings(residual, thresholds) if c.row < 6)
    return DiagnosisReport(
        found.faults, found.not_detectable, found.healthy, base, residual, thresholds, found.coupled
    )


__all__ = ["BASE_ROWS", "DiagnosisReport", "diagnose"]
