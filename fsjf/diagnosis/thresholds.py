"""Detection thresholds from fault-free runs, and persistent crossings of them.

Rule (per row k of the residual, joint rows in [N m], base rows in [N] or [N m]):

    level_k = factor * max over the fault-free runs and their samples of |r_k|  +  floor

``factor`` (> 1) leaves headroom for noise the calibration runs did not happen to draw;
``floor`` (>= 0) keeps a level above zero where the calibration residual is only the
integration error (noise-free runs).  A row is *detected* when ``|r_k| > level_k`` at every
sample of a window lasting at least ``persistence_s`` [s]: the onset is the window's first
sample, the detection time its last (the earliest time a causal detector could decide).
A single noisy sample above the level is no detection.

Two channels.  With ``smoothing_per_s`` set, the rule also calibrates levels for the
smoothed residual (:func:`fsjf.diagnosis.observer.smoothed`, the same factor and floor on its
own fault-free maxima), and a row's crossing is the earlier of its two channels' (``Crossing.
channel``).  Noise-free, the raw residual crosses first; with rate noise, the smoothed one,
whose level is several times lower.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from fsjf.diagnosis.observer import MomentumResidual, smoothed
from fsjf.errors import InvalidArgumentError
from fsjf.validation import as_finite_array


def _number(name: str, value: Any, low: float, allowed: str, strict: bool) -> float:
    x = float(as_finite_array(name, value, ()))
    if x < low or (strict and x == low):
        raise InvalidArgumentError(name, value, allowed)
    return x


@dataclass(frozen=True, eq=False)
class ResidualThresholds:
    """Per-row detection levels and the persistence window (module docstring: the rule).

    Attributes:
        levels: (nv,) level per residual row (Pinocchio's v order; joint rows [N m]).
        persistence_s: how long ``|r_k|`` must stay above its level [s], >= 0.
        factor: the factor of the rule (> 0).
        floor: the absolute floor of the rule (same unit as each row).
        calibration_max: (nv,) max |r_k| over the fault-free runs.
        runs: how many fault-free runs were used.
        smoothing_per_s: the smoothed channel's pole K_S [1/s], ``None`` without that channel.
        smoothed_levels: (nv,) the smoothed channel's levels (``None`` without it).
    """

    levels: np.ndarray
    persistence_s: float
    factor: float
    floor: float
    calibration_max: np.ndarray
    runs: int
    smoothing_per_s: float | None = None
    smoothed_levels: np.ndarray | None = None

    def level(self, residual: MomentumResidual, joint_number: int) -> float:
        """The level of arm joint ``joint_number``'s row [N m]."""
        return float(self.levels[residual.row(joint_number)])


def calibrate_thresholds(
    fault_free: Sequence[MomentumResidual],
    *,
    factor: float = 3.0,
    floor: float = 0.5,
    persistence_s: float = 0.1,
    smoothing_per_s: float | None = None,
) -> ResidualThresholds:
    """Levels from the residuals of fault-free runs (one or more, same rows), by the rule of
    the module docstring; with ``smoothing_per_s`` (K_S [1/s] > 0), the smoothed channel's too
    (``None`` or 0: the raw residual only).

    Raises:
        InvalidArgumentError: no run, runs with different rows or already smoothed,
            ``factor <= 0``, ``floor < 0``, ``persistence_s < 0`` or ``smoothing_per_s < 0``.
    """
    runs = list(fault_free)
    if not runs or not all(isinstance(r, MomentumResidual) for r in runs):
        raise InvalidArgumentError(
            "fault_free", f"<{len(runs)} items>", "one or more MomentumResidual of fault-free runs"
        )
    nv = runs[0].r.shape[1]
    if any(r.smoothing is not None for r in runs):
        raise InvalidArgumentError(
            "fault_free", "<smoothed residuals>", "the observer's own residuals (momentum_residual)"
        )
    if any(r.r.shape[1] != nv or r.joint_numbers != runs[0].joint_numbers for r in runs):
        raise InvalidArgumentError(
            "fault_free", "<residuals of different robots>", f"residuals with {nv} rows each"
        )
    factor = _number("factor", factor, 0.0, "a factor > 0", strict=True)
    floor = _number("floor", floor, 0.0, "a floor >= 0", strict=False)
    persistence_s = _number("persistence_s", persistence_s, 0.0, "a window >= 0 s", strict=False)
    smoothed_levels = None
    if smoothing_per_s is not None and smoothing_per_s == 0.0:
        smoothing_per_s = None  # 0: the raw residual only, as in every settings table
    if smoothing_per_s is not None:
        smoothing_per_s = _number(
            "smoothing_per_s", smoothing_per_s, 0.0, "a pole >= 0 1/s (0 or None: none)", strict=True
        )
        smooth_peak = np.max([np.abs(smoothed(r, smoothing_per_s).r).max(axis=0) for r in runs], axis=0)
        smoothed_levels = factor * smooth_peak + floor
    peak = np.max([np.abs(r.r).max(axis=0) for r in runs], axis=0)
    return ResidualThresholds(
        levels=factor * peak + floor,
        persistence_s=persistence_s,
        factor=factor,
        floor=floor,
        calibration_max=peak,
        runs=len(runs),
        smoothing_per_s=smoothing_per_s,
        smoothed_levels=smoothed_levels,
    )


@dataclass(frozen=True)
class Crossing:
    """A persistent crossing of row ``row``: onset and detection times [s], and the channel
    (``"raw"`` or ``"smoothed"``, module docstring) that crossed."""

    row: int
    onset_s: float
    detected_s: float
    channel: str = "raw"


def channels(
    residual: MomentumResidual, thresholds: ResidualThresholds
) -> dict[str, tuple[MomentumResidual, np.ndarray]]:
    """``{"raw": (residual, levels)}``, and ``"smoothed"`` with its residual and levels where
    ``thresholds`` has that channel (module docstring)."""
    levels = thresholds.levels
    if residual.smoothing is not None or levels.shape != (residual.r.shape[1],):
        raise InvalidArgumentError(
            "thresholds",
            f"<levels of {levels.size} rows>",
            f"levels for the observer's own residual of {residual.r.shape[1]} rows",
        )
    out = {"raw": (residual, levels)}
    if thresholds.smoothing_per_s is not None:
        out["smoothed"] = (smoothed(residual, thresholds.smoothing_per_s), thresholds.smoothed_levels)
    return out


def persistent_crossings(residual: MomentumResidual, thresholds: ResidualThresholds) -> tuple[Crossing, ...]:
    """The first persistent crossing of each row that has one, the earlier of its channels'
    (rows in increasing order)."""
    return channel_crossings(channels(residual, thresholds), thresholds.persistence_s)


def channel_crossings(chans: dict, persistence_s: float) -> tuple[Crossing, ...]:
    """:func:`persistent_crossings` on channels already built by :func:`channels` (a caller
    that reads them too need not smooth the residual twice); ``persistence_s`` [s]."""
    first = {}
    for name, (res, levels) in chans.items():
        t = res.t
        for row in range(levels.size):
            run = first_persistent(t, np.abs(res.r[:, row]) > levels[row], persistence_s)
            if run is not None and (row not in first or t[run[1]] < first[row].detected_s):
                first[row] = Crossing(row, float(t[run[0]]), float(t[run[1]]), name)
    return tuple(first[row] for row in sorted(first))


def first_persistent(t: np.ndarray, above: np.ndarray, persistence_s: float) -> tuple[int, int] | None:
    """``(first, last)`` sample indices of the first run of ``above`` (N,) bool that lasts at
    least ``persistence_s`` [s] (``t`` (N,) [s]), ending at the sample that completes it; or None."""
    slack = 1e-9 * max(1.0, float(np.abs(t).max())) if t.size else 0.0
    start = None
    for i in np.flatnonzero(above):
        if start is None or i == 0 or not above[i - 1]:
            start = i
        if t[i] - t[start] >= persistence_s - slack:
            return int(start), int(i)
    return None


__all__ = [
    "Crossing",
    "ResidualThresholds",
    "calibrate_thresholds",
    "channel_crossings",
    "channels",
    "first_persistent",
    "persistent_crossings",
]
