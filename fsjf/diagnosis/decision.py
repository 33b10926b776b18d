"""The decision: whether a joint failed, which one, when, how sure; or why a loss could not be seen yet.

**Detection.**  The record has a fault when a joint row's residual crosses its level
persistently, on the raw or the smoothed channel (:mod:`fsjf.diagnosis.thresholds`).  The
first such crossing sets the onset ``t_o``, the detection time ``t_d`` (the end of its
persistence window) and the channel that the isolation and the margin below are read on.

**Isolation: one joint, the best fit of a single-fault signature.**  In the observer's model a
torque loss ``d`` on joint k gives ``dr/dt = K (d e_k - r)``: its residual signature is the
column ``e_k``, every other row stays at its level's noise and model error.  Each row's level
is that row's scale of noise and model error (it is calibrated on fault-free runs), so the
rows are compared in units of their levels, ``z_j = r_j / level_j``.  The weighted
least-squares fit of ``z`` by the signature of joint k, over the samples of the *isolation
window* ``[t_o, t_d]``, leaves the misfit ``sum_i sum_(j != k) z_ij^2``; the joint of the
smallest misfit is the one of the largest ``S_k = sum_i z_ik^2``, and it is isolated.  This is
not the first row to cross: with the observer's model off the plant's, ``r ~ M_obs M_plant^-1
d`` filtered, so a loss on k leaks into other rows, in proportion to it.  A lock makes this
plain: the brake's impulse jumps every row in the same sample (tens of levels on k, one to a
few levels on rows whose levels are low), so the first crossings tie, and a tie broken by
joint number names joint 1.  The window is
the persistence window of the detection, so the in-loop decision at ``t_d`` (the telemetry up
to ``t_d`` only) isolates the same joint.  ``isolation_ratio`` is ``sqrt(S_k / S_next)``
against the runner-up.

**One fault per record.**  Every other joint row that crosses its level, at any time, is
listed as *coupled* (:class:`Coupled`), not as a fault: the isolated fault's leak through the
model error, or the motion after the fault (the unaware controller's commands grow, and the
levels, set on the fault-free motion, no longer bound the model error of every row).  A
second fault in the same record is therefore not reported; the loop re-plans at the first.

**The isolated fault's start and kind.**  The fault's start ``t_f`` and lost fraction ``f``
are fitted together on the isolated row: for every sample time ``t_f`` from ``settle / K``
before ``t_o`` up to ``t_o``, ``y`` is the observer's filter applied to the joint's command
from ``t_f`` on (:func:`fsjf.diagnosis.observer.filtered`: the residual a total loss from
``t_f`` would give, with the same lag), ``f`` the least-squares fraction of ``r = -f y`` over
the samples from the first candidate to the end of the record, and the ``t_f`` of the
smallest misfit wins (``fault_s``).  The kind is then read on the *evaluation window* from
``t_f`` to the end of the record (which may be the detection itself, in the loop), with ``r``
the joint's residual and ``qdot`` its measured rate:

- ``locked``: rms(qdot) < ``locked_rate_deg_s`` from the isolated row's own onset on (its
  first sample above its level from ``t_o`` on: the fitted start, or another row's crossing,
  may lie before a lock, where the joint still moved); ``brake_torque_nm`` = mean(r + tau_cmd) on the
  window, the generalized force the joint got (filtered, so lagging by 1/K);
- else the lost fraction ``f = -sum(r y) / sum(y^2)`` (least squares of ``r = -f y``):
  ``free-swinging`` when ``|f - 1| <= free_tolerance``, ``partial`` when
  ``0 < f < 1 - free_tolerance``, and ``unexplained`` otherwise (the joint got more torque
  than commanded, or an opposing one: a collision, a model error).

Confidence, in [0, 1], the product of three factors, each in [0, 1]:

- fit: ``1 - sum((r + f y)^2) / sum(r^2)`` (how much of the residual a constant lost
  fraction explains), or for ``locked`` ``1 - rms(qdot) / locked_rate_deg_s``;
- margin: ``1 - level / rms(r)`` on the window, of the channel that detected (0 at the
  level, -> 1 far above it);
- data: ``min(1, window length / window_s)``.

A joint with no crossing is ``not detectable yet`` when even a total loss of its command could
not surely have crossed its level: ``(1 - model_error)`` times the observer's filter of
``|tau_cmd|`` from the record's start (``shown_nm``) does not stay above the level for a
persistence window within the record's last ``window_s``, on either channel (the smoothed
one sees it through its second pole too).  The filter of ``|tau_cmd|`` is the largest ``|r|``
that a loss of all of it, from any start, can give in the observer's model.
With the model off the plant's by a relative ``model_error`` (the mass uncertainty), a loss
``d`` on row k shows as ``(M_obs M_plant^-1)_kk d``, which that error moves by about
``model_error``: a loss is sure to show only as ``1 - model_error`` of it.  Silence then says
nothing about that joint.  The filter matters: a command that grows past
the level only in the last tenths of a second (the unaware controller pushing a joint that
drifts) does not yet show, and the joint is not judged healthy on it.  Otherwise it is
healthy.
"""

from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import NamedTuple

import numpy as np

from fsjf.diagnosis.observer import MomentumResidual, filtered
from fsjf.diagnosis.telemetry import Telemetry
from fsjf.diagnosis.thresholds import ResidualThresholds, channel_crossings, channels, first_persistent
from fsjf.errors import InvalidArgumentError

#: The kinds of fault a decision names.
FAULT_KINDS = ("free-swinging", "locked", "partial", "unexplained")
NOT_DETECTABLE = "not detectable yet"
COUPLED = "coupled to the isolated fault"


@dataclass(frozen=True)
class FaultDecision:
    """The fault found (one per record: module docstring).

    Attributes:
        joint: joint number (1-based, paper numbering), the isolated one.
        kind: one of :data:`FAULT_KINDS`.
        onset_s: first sample of the detection's persistent crossing (of any joint row) [s].
        fault_s: the fitted start of the fault [s] (module docstring), at or before the onset.
        detected_s: detection time (end of the persistence window) [s].
        fraction_lost: estimated lost fraction f of the command (``None`` for ``locked``).
        brake_torque_nm: estimated torque the locked joint got [N m] (else ``None``).
        commanded_torque_nm: rms commanded torque on the evaluation window [N m].
        residual_nm: mean residual on the evaluation window [N m].
        level_nm: the joint's detection level [N m], on the channel that detected.
        confidence: in [0, 1] (module docstring).
        window_s: (start, end) of the evaluation window [s].
        runner_up: the joint of the second-best signature fit (``None`` for a one-joint arm).
        isolation_ratio: ``sqrt(S_joint / S_runner_up)`` on the isolation window (>= 1; ``None``
            when the runner-up's ``S`` is 0).
        channel: the residual that detected: ``"raw"`` or ``"smoothed"``
            (:mod:`fsjf.diagnosis.thresholds`).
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
    runner_up: int | None = None
    isolation_ratio: float | None = None
    channel: str = "raw"

    def as_dict(self) -> dict:
        out = asdict(self)
        out["window_s"] = list(self.window_s)
        return out


@dataclass(frozen=True)
class Undetectable:
    """A joint whose loss could not be seen yet (module docstring).

    Attributes:
        joint: joint number (1-based).
        commanded_torque_nm: the largest |tau_cmd| over the record's last ``window_s`` [N m].
        shown_nm: the largest residual a total loss of the command could give there (the
            observer's filter of |tau_cmd|) [N m], at most ``level_nm`` but for shorter runs
            above it than the persistence window; on the channel where it comes closest.
        level_nm: the joint's detection level [N m] on that channel.
        reason: the same in words.
        channel: that channel, ``"raw"`` or ``"smoothed"``.
    """

    joint: int
    commanded_torque_nm: float
    shown_nm: float
    level_nm: float
    reason: str
    kind: str = NOT_DETECTABLE
    channel: str = "raw"

    def as_dict(self) -> dict:
        return asdict(self)


@dataclass(frozen=True)
class Coupled:
    """A joint row that crossed its level but is not the isolated joint (module docstring: one
    fault per record): ``onset_s`` its first persistent crossing [s], ``peak_ratio`` its largest
    ``|r| / level`` over the record."""

    joint: int
    onset_s: float
    peak_ratio: float
    kind: str = COUPLED

    def as_dict(self) -> dict:
        return asdict(self)


class Decisions(NamedTuple):
    """What :func:`decide` found: ``faults`` (none or one :class:`FaultDecision`),
    ``not_detectable`` (:class:`Undetectable`), ``healthy`` (joint numbers) and ``coupled``
    (:class:`Coupled`)."""

    faults: tuple[FaultDecision, ...]
    not_detectable: tuple[Undetectable, ...]
    healthy: tuple[int, ...]
    coupled: tuple[Coupled, ...]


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


def isolate(residual: MomentumResidual, levels: np.ndarray, onset_s: float, detected_s: float):
    """``(joint, runner_up, ratio)``: the single-fault signature fit of the module docstring.

    ``S_k = sum (r_k / level_k)^2`` over the samples in ``[onset_s, detected_s]`` for every arm
    joint k (``levels`` (nv,), Pinocchio's v order); the joint of the largest ``S`` is
    isolated, ``runner_up`` is the joint of the next, ``ratio = sqrt(S_joint / S_runner_up)``
    (``None`` for one joint or ``S_runner_up = 0``)."""
    t, slack = residual.t, 1e-9 * max(1.0, abs(detected_s))
    window = (t >= onset_s - slack) & (t <= detected_s + slack)
    z = residual.r[window, 6:] / levels[6:]
    score = np.sum(z**2, axis=0)
    order = np.argsort(-score, kind="stable")
    joints = residual.joint_numbers
    if order.size < 2:
        return joints[int(order[0])], None, None
    best, next_ = float(score[order[0]]), float(score[order[1]])
    ratio = float(np.sqrt(best / next_)) if next_ > 0.0 else None
    return joints[int(order[0])], joints[int(order[1])], ratio


def _undetectable(joint, row, tau, chans, persistence_s, window_s, model_error) -> Undetectable | None:
    """The :class:`Undetectable` of a joint (its ``row``) with no crossing, or None when a
    total loss of its command would have shown on one of the channels ``chans``
    (:func:`~fsjf.diagnosis.thresholds.channels`; module docstring)."""
    closest = None
    for name, (res, levels) in chans.items():
        t, level = res.t, float(levels[row])
        recent = t >= t[-1] - window_s
        shown = (1.0 - model_error) * res.response(row, np.abs(tau))[recent]
        if first_persistent(t[recent], shown > level, persistence_s) is not None:
            return None
        # the channel whose level the loss comes closest to (cross-multiplied: a level may be 0)
        if closest is None or shown.max() * closest[1] > closest[0] * level:
            closest = (float(shown.max()), level, name)
    peak, level, channel = closest
    commanded = float(np.abs(tau[recent]).max())
    model = f" with the model off by {model_error:g}" if model_error else ""
    through = "the observer's filter" + (" and the smoothing pole" if channel == "smoothed" else "")
    others = " (nor on the other channel)" if len(chans) > 1 else ""
    reason = (
        f"a total loss of its command (at most {commanded:.3g} N m over the last {window_s:g} s) would "
        f"surely show only {peak:.3g} N m through {through}{model}, not above its {channel} level "
        f"{level:.3g} N m for a persistence window{others}"
    )
    return Undetectable(joint, commanded, peak, level, reason, channel=channel)


def _own_onset(t, r, level: float, onset: float) -> float:
    """The isolated row's first sample above its level from ``onset`` on (``onset`` if none):
    the start of what its rate is judged on, since another row may have crossed first."""
    above = np.flatnonzero((t >= onset - 1e-9 * max(1.0, abs(onset))) & (np.abs(r) > level))
    return float(t[above[0]]) if above.size else float(onset)


def _margin(r: np.ndarray, level: float) -> float:
    """``1 - level / rms(r)`` clipped to [0, 1] (module docstring: confidence)."""
    rms_r = float(np.sqrt(np.mean(r**2)))
    return _clip01(1.0 - level / rms_r) if rms_r > 0.0 else 0.0


def _kind(t, r, y, rate, tau, fraction, margin, start, window_s, locked_rate_deg_s, free_tolerance):
    """``(kind, fraction, brake, confidence)`` on the evaluation window (module docstring)."""
    data = _clip01((t[-1] - start) / window_s)
    rms_rate = float(np.degrees(np.sqrt(np.mean(rate**2))))
    brake = None
    if rms_rate < locked_rate_deg_s:
        kind, fit, fraction = "locked", 1.0 - rms_rate / locked_rate_deg_s, None
        brake = float(np.mean(r + tau))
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
    return kind, fraction, brake, _clip01(fit) * margin * data


def decide(
    residual: MomentumResidual,
    telemetry: Telemetry,
    thresholds: ResidualThresholds,
    *,
    settle: float = 5.0,
    window_s: float = 0.5,
    locked_rate_deg_s: float = 0.05,
    free_tolerance: float = 0.1,
    model_error: float = 0.0,
) -> Decisions:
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
        model_error: relative bound of the observer model's error (the mass uncertainty), in
            [0, 1): a loss is sure to show on its row as ``1 - model_error`` of it only
            (detectability check, module docstring).

    Returns:
        :class:`Decisions` ``(faults, not_detectable, healthy, coupled)``: the isolated fault
        (if any), the joints whose loss could not be seen yet, the numbers of the joints judged
        healthy, and the other joints whose rows crossed their levels.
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
        or not 0.0 <= model_error < 1.0
    ):
        raise InvalidArgumentError(
            "decide options",
            {
                "settle": settle,
                "window_s": window_s,
                "locked_rate_deg_s": locked_rate_deg_s,
                "free_tolerance": free_tolerance,
                "model_error": model_error,
            },
            "settle >= 0, window_s > 0, locked_rate_deg_s > 0, 0 < free_tolerance < 1, 0 <= model_error < 1",
        )
    chans = channels(residual, thresholds)
    crossing = {c.row: c for c in channel_crossings(chans, thresholds.persistence_s) if c.row >= 6}
    first = min(crossing.values(), key=lambda c: (c.detected_s, c.onset_s), default=None)
    isolated = None
    if first is not None:
        isolated, runner_up, ratio = isolate(*chans[first.channel], first.onset_s, first.detected_s)
    faults, quiet, healthy, coupled = [], [], [], []
    for joint in residual.joint_numbers:
        row = residual.row(joint)
        tau = telemetry.tau_cmd[:, row]
        gain = float(residual.gain[row])
        if joint != isolated:
            if row in crossing:
                res, levels = chans[crossing[row].channel]
                peak = float(np.abs(res.r[:, row]).max() / levels[row])
                coupled.append(Coupled(joint, crossing[row].onset_s, peak))
                continue
            nd = _undetectable(joint, row, tau, chans, thresholds.persistence_s, window_s, model_error)
            if nd is None:
                healthy.append(joint)
            else:
                quiet.append(nd)
            continue
        n = int(np.searchsorted(t, first.detected_s + window_s * (1.0 + 1e-9), side="right"))
        tn, tau = t[:n], tau[:n]  # the decision's samples: to window_s after the detection
        start, fraction, y = _fit_start(tn, residual.r[:n, row], tau, gain, first.onset_s, settle)
        w = tn >= start - 1e-9 * max(1.0, abs(start))
        r = residual.r[:n, row][w]
        detecting, levels = chans[first.channel]
        level = float(levels[row])
        own = _own_onset(tn, detecting.r[:n, row], level, first.onset_s)
        rate = telemetry.v[:n, row][tn >= own - 1e-9 * max(1.0, abs(own))]  # after the onset: the fault
        margin = _margin(detecting.r[:n, row][w], level)
        kind, fraction, brake, confidence = _kind(
            tn, r, y[w], rate, tau[w], fraction, margin, start, window_s, locked_rate_deg_s, free_tolerance
        )
        faults.append(
            FaultDecision(
                joint=joint,
                kind=kind,
                onset_s=first.onset_s,
                fault_s=float(start),
                detected_s=first.detected_s,
                fraction_lost=fraction,
                brake_torque_nm=brake,
                commanded_torque_nm=float(np.sqrt(np.mean(tau[w] ** 2))),
                residual_nm=float(np.mean(r)),
                level_nm=level,
                confidence=confidence,
                window_s=(float(start), float(tn[-1])),
                runner_up=runner_up,
                isolation_ratio=ratio,
                channel=first.channel,
            )
        )
    return Decisions(tuple(faults), tuple(quiet), tuple(healthy), tuple(coupled))


__all__ = [
    "COUPLED",
    "FAULT_KINDS",
    "NOT_DETECTABLE",
    "Coupled",
    "Decisions",
    "FaultDecision",
    "Undetectable",
    "decide",
    "isolate",
]
