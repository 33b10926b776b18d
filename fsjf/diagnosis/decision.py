"""The decision per joint: which fault, when, how sure; or why a loss could not be seen yet.

For a joint whose residual crossed its level persistently (:mod:`fsjf.diagnosis.thresholds`),
the fault's start ``t_f`` and lost fraction ``f`` are fitted together: for every sample time
``t_f`` from ``settle / K`` before the onset up to the onset, ``y`` is the observer's filter
applied to the joint's command from ``t_f`` on (:func:`fsjf.diagnosis.observer.filtered`: the
residual a total loss from ``t_f`` would give, with the same lag), ``f`` the least-squares
fraction of ``r = -f y`` over the samples from the first candidate to the end of the
record, and the ``t_f`` of the smallest misfit wins (``fault_s``).  The kind is then read on
the *evaluation window* from ``t_f`` to the end of the record (which may be the detection
itself, in the loop), with ``r`` the joint's residual and ``qdot`` its measured rate:

- ``locked``: rms(qdot) < ``locked_rate_deg_s`` from the onset on (the fitted start may lie
  before a lock, where the joint still moved); ``brake_torque_nm`` = mean(r + tau_cmd) on the
  window, the generalized force the joint got (filtered, so lagging by 1/K);
- else the lost fraction ``f = -sum(r y) / sum(y^2)`` (least squares of ``r = -f y``):
  ``free-swinging`` when ``|f - 1| <= free_tolerance``, ``partial`` when
  ``0 < f < 1 - free_tolerance``, and ``unexplained`` otherwise (the joint got more torque
  than commanded, or an opposing one: a collision, a model error).

Confidence, in [0, 1], the product of three factors, each in [0, 1]:

- fit: ``1 - sum((r + f y)^2) / sum(r^2)`` (how much of the residual a constant lost
  fraction explains), or for ``locked`` ``1 - rms(qdot) / locked_rate_deg_s``;
- margin: ``1 - level / rms(r)`` on the window (0 at the level, -> 1 far above it);
- data: ``min(1, window length / window_s)``.

A joint with no crossing is ``not detectable yet`` when its largest commanded torque over
the record's last ``window_s`` is at most its level: even a total loss of it could not
cross the level, so silence says nothing about that joint.  Otherwise it is healthy.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np

from fsjf.diagnosis.observer import MomentumResidual, filtered
from fsjf.diagnosis.telemetry import Telemetry
from fsjf.diagnosis.thresholds import ResidualThresholds, persistent_crossings
from fsjf.errors import InvalidArgumentError

#: The kinds of fault a decision names.
FAULT_KINDS = ("free-swinging", "locked", "partial", "unexplained")
NOT_DETECTABLE = "not detectable yet"


@dataclass(frozen=True)
class FaultDecision:
    """One fault found.

    Attributes:
        joint: joint number (1-based, paper numbering).
        kind: one of :data:`FAULT_KINDS`.
        onset_s: first sample of the persistent crossing [s].
        fault_s: the fitted start of the fault [s] (module docstring), at or before the onset.
        detected_s: detection time (end of the persistence window) [s].
        fraction_lost: estimated lost fraction f of the command (``None`` for ``locked``).
        brake_torque_nm: estimated torque the locked joint got [N m] (else ``None``).
        commanded_torque_nm: rms commanded torque on the evaluation window [N m].
        residual_nm: mean residual on the evaluation window [N m].
        level_nm: the joint's detection level [N m].
        confidence: in [0, 1] (module docstring).
        window_s: (start, end) of the evaluation window [s].
    """

    joint: int
    kind: str
    onset_s: float
    fault_s: float
    detected_s: float
    fraction_lost: float | None
    brake_torque_nm: float | None
    commanded_torque_nm: float
    residual_nm: float
    level_nm: float
    confidence: float
    window_s: tuple[float, float]

    def as_dict(self) -> dict:
        out = asdict(self)
        out["window_s"] = list(self.window_s)
        return out


@dataclass(frozen=True)
class Undetectable:
    """A joint whose loss could not be seen yet: ``commanded_torque_nm`` (the largest |tau_cmd|
    over the last window [N m]) is at most ``level_nm``."""

    joint: int
    commanded_torque_nm: float
    level_nm: float
    kind: str = NOT_DETECTABLE

    def as_dict(self) -> dict:
        return asdict(self)


def _clip01(x: float) -> float:
    return float(min(1.0, max(0.0, x)))


def _fit_start(t, r, tau, gain: float, onset: float, settle: float):
    """``(t_f, f, y)``: the fault start among the samples from ``settle / gain`` before
    ``onset`` up to it, the lost fraction, and the regressor ``y`` (N,) (zero before ``t_f``)
    of the best fit of ``r = -f y`` (module docstring)."""
    first = onset - settle / gain - 1e-9 * max(1.0, abs(onset))
    candidates = np.flatnonzero((t >= first) & (t <= onset + 1e-9 * max(1.0, abs(onset))))
    lo = int(candidates[0])
    best = None
    for i in candidates:
        u = np.where(np.arange(t.size) >= i, tau, 0.0)
        y = np.zeros_like(r)
        y[lo:] = filtered(t[lo:], u[lo:], gain)
        yy = float(np.sum(y**2))
        if yy <= 0.0:
            continue
        f = -float(np.sum(r[lo:] * y[lo:])) / yy
        misfit = float(np.sum((r[lo:] + f * y[lo:]) ** 2))
        if best is None or misfit < best[0]:
            best = (misfit, float(t[i]), f, y)
    if best is None:  # nothing commanded: no fraction to fit
        return float(onset), None, np.zeros_like(r)
    return best[1], best[2], best[3]


def decide(
    residual: MomentumResidual,
    telemetry: Telemetry,
    thresholds: ResidualThresholds,
    *,
    settle: float = 5.0,
    window_s: float = 0.5,
    locked_rate_deg_s: float = 0.05,
    free_tolerance: float = 0.1,
) -> tuple[tuple[FaultDecision, ...], tuple[Undetectable, ...], tuple[int, ...]]:
    """Decisions for every arm joint (module docstring: the rules).

    Args:
        residual: the momentum residual of ``telemetry`` (same samples).
        telemetry: the record (its joint rates and commands are read).
        thresholds: levels and persistence window.
        settle: how many time constants before the onset the fault's start is looked for (>= 0).
        window_s: the window length that gives full confidence, and the look-back of the
            detectability check [s] (> 0).
        locked_rate_deg_s: rms joint rate below which a joint is taken as locked [deg/s].
        free_tolerance: how far from 1 a lost fraction may be and still be free-swinging.

    Returns:
        ``(faults, not_detectable, healthy)``: the faults in joint order, the joints whose loss
        could not be seen yet, and the numbers of the joints judged healthy.
    """
    t = residual.t
    if t.shape != telemetry.t.shape or not np.array_equal(t, telemetry.t):
        raise InvalidArgumentError(
            "residual", "<residual of other samples>", "the residual of this telemetry"
        )
    if (
        not window_s > 0.0
        or not settle >= 0.0
        or not locked_rate_deg_s > 0.0
        or not 0.0 < free_tolerance < 1.0
    ):
        raise InvalidArgumentError(
            "decide options",
            {
                "settle": settle,
                "window_s": window_s,
                "locked_rate_deg_s": locked_rate_deg_s,
                "free_tolerance": free_tolerance,
            },
            "settle >= 0, window_s > 0, locked_rate_deg_s > 0, 0 < free_tolerance < 1",
        )
    crossing = {c.row: c for c in persistent_crossings(residual, thresholds)}
    faults, quiet, healthy = [], [], []
    recent = t >= t[-1] - window_s
    for joint in residual.joint_numbers:
        row = residual.row(joint)
        level = float(thresholds.levels[row])
        tau = telemetry.tau_cmd[:, row]
        if row not in crossing:
            commanded = float(np.abs(tau[recent]).max())
            if commanded <= level:
                quiet.append(Undetectable(joint, commanded, level))
            else:
                healthy.append(joint)
            continue
        c = crossing[row]
        gain = float(residual.gain[row])
        start, fraction, y = _fit_start(t, residual.r[:, row], tau, gain, c.onset_s, settle)
        w = t >= start - 1e-9 * max(1.0, abs(start))
        r = residual.r[w, row]
        rate = telemetry.v[
            t >= c.onset_s - 1e-9 * max(1.0, abs(c.onset_s)), row
        ]  # after the onset: the fault
        y = y[w]
        rms_r = float(np.sqrt(np.mean(r**2)))
        margin = _clip01(1.0 - level / rms_r) if rms_r > 0.0 else 0.0
        data = _clip01((t[-1] - start) / window_s)
        rms_rate = float(np.degrees(np.sqrt(np.mean(rate**2))))
        brake = None
        if rms_rate < locked_rate_deg_s:
            kind, fit, fraction = "locked", 1.0 - rms_rate / locked_rate_deg_s, None
            brake = float(np.mean(r + tau[w]))
        elif fraction is None:
            kind, fit = "unexplained", 0.0
        else:
            fit = 1.0 - float(np.sum((r + fraction * y) ** 2)) / float(np.sum(r**2))
            if abs(fraction - 1.0) <= free_tolerance:
                kind = "free-swinging"
            elif 0.0 < fraction < 1.0 - free_tolerance:
                kind = "partial"
            else:
                kind = "unexplained"
        faults.append(
            FaultDecision(
                joint=joint,
                kind=kind,
                onset_s=c.onset_s,
                fault_s=float(start),
                detected_s=c.detected_s,
                fraction_lost=fraction,
                brake_torque_nm=brake,
                commanded_torque_nm=float(np.sqrt(np.mean(tau[w] ** 2))),
                residual_nm=float(np.mean(r)),
                level_nm=level,
                confidence=_clip01(fit) * margin * data,
                window_s=(float(start), float(t[-1])),
            )
        )
    return tuple(faults), tuple(quiet), tuple(healthy)


__all__ = ["FAULT_KINDS", "NOT_DETECTABLE", "FaultDecision", "Undetectable", "decide"]
