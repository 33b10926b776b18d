"""Figure plumbing shared by every scenario figure: the scoped style, line styles and drawing helpers.

Line styles are the same everywhere: the first-order PLAN is dashed, the PHYSICS (the
zero-torque simulation) is solid, references and desired paths are dotted black; one
colour per component (joint or axis).  Joints are labelled with the paper's 1-based
numbers; time is in s.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TYPE_CHECKING

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from fsjf.robot.joint_units import joint_units

if TYPE_CHECKING:
    from fsjf.scenarios.figures.data import RunData, Track

from fsjf.scenarios.figures.style import (  # noqa: F401  (re-exported for the figure modules)
    AXIS_NAMES,
    COLORS,
    DPI,
    PHYSICS,
    PLAN,
    REFERENCE,
    RPY_NAMES,
    STYLE,
)


def joint_label(joint: int, passive: bool = False) -> str:
    return f"joint {joint} (passive)" if passive else f"joint {joint}"


def style_handles(data: RunData, reference: str | None = None) -> list[Line2D]:
    """Legend entries for the line styles: plan dashed, physics solid, reference dotted."""
    handles = [Line2D([], [], color="0.3", **track.style, label=track.label) for track in data.tracks]
    if reference:
        handles.append(Line2D([], [], **REFERENCE, label=reference))
    return handles


def add_legend(ax, data: RunData, reference: str | None = None, outside: bool = False, **kwargs) -> None:
    """Legend: the labelled lines (colour = component) plus the line-style key."""
    handles, _ = ax.get_legend_handles_labels()
    handles = handles + style_handles(data, reference)
    if outside:
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kwargs)
    else:
        ax.legend(handles=handles, **kwargs)


def plot_components(ax, data: RunData, series: Callable[[Track], np.ndarray], labels, widths=None) -> None:
    """One colour per component; the plan dashed, the physics solid (labelled)."""
    for track in data.tracks:
        values = series(track)
        for k, label in enumerate(labels):
            style = dict(track.style)
            if widths is not None:
                style["linewidth"] = widths[k]
            ax.plot(
                track.t,
                values[:, k],
                color=COLORS[k % len(COLORS)],
                **style,
                label=label if track is data.physics else None,
            )


def plot_joints(ax, data: RunData, joints, series, highlight=()) -> None:
    labels = [joint_label(j, j in highlight) for j in joints]
    widths = [3.2 if j in highlight else 1.6 for j in joints]
    plot_components(ax, data, lambda track: series(track, joints), labels, widths)


def plot_reference(ax, data: RunData, values: np.ndarray, joints) -> None:
    for k, _ in enumerate(joints):
        ax.plot(data.physics.t, values[:, k], **REFERENCE)


def plot_targets(ax, data: RunData) -> None:
    targets = data.passive_targets
    if targets is None:
        return
    for k, (joint, (target, unit)) in enumerate(zip(data.passive, targets, strict=True)):
        ax.axhline(
            target,
            color=COLORS[k % len(COLORS)],
            linewidth=1.0,
            alpha=0.6,
            label=f"target joint {joint}: {target:g} {unit}",
        )


#: A limit is drawn when it lies within this fraction of the plotted span beyond the data.
LIMIT_MARGIN = 0.5


def plot_limits(ax, data: RunData, joints, kind: str) -> None:
    """Thin dashed lines at the joints' limits, in each joint's colour: ``kind`` is
    ``"position"`` (each joint's range, [deg | m]) or ``"effort"`` (+-limit [N m | N]).

    Unbounded limits draw nothing, and so does a limit farther from the plotted data than
    :data:`LIMIT_MARGIN` of their span (a +-180 deg line would flatten a 10 deg motion);
    the limit monitor (:func:`fsjf.sim.limit_monitor.monitor_limits`) reports them all.
    Call after the data are plotted.
    """
    limits = data.robot.limits
    low, high = ax.dataLim.intervaly
    span = max(high - low, 1e-9)
    for k, joint in enumerate(joints):
        if joint not in limits.joint_numbers:
            continue
        i = limits.index(joint)
        if kind == "position":
            units = joint_units(data.robot, joint)
            values = np.array([units.to_display(limits.lower_rad[i]), units.to_display(limits.upper_rad[i])])
        else:
            values = np.array([-limits.effort_Nm[i], limits.effort_Nm[i]])
        for n, value in enumerate(values):
            if np.isfinite(value) and low - LIMIT_MARGIN * span <= value <= high + LIMIT_MARGIN * span:
                ax.axhline(
                    value,
                    color=COLORS[k % len(COLORS)],
                    linestyle=(0, (1, 3)),
                    linewidth=1.0,
                    label=f"limit joint {joint}" if n == 0 or not np.isfinite(values[0]) else None,
                )


def time_axis(ax) -> None:
    ax.set_xlabel("time t [s]")


def panel_title(ax, letter: str, title: str) -> None:
    ax.set_title(f"({letter}) {title}", loc="left")


def figure_title(fig: Figure, data: RunData, number: int | None, quantity: str) -> None:
    run = data.run
    head = f"Fig. {number} (paper): {quantity}" if number is not None else quantity
    method = run.summary.get("method", "")
    sub = f"scenario {run.scenario.name}, planner {run.planner}" + (f": {method}" if method else "")
    fig.suptitle(f"{head}\n{sub}")


def positive(values: np.ndarray) -> np.ndarray:
    """``values`` with zeros (and negatives) masked as NaN, for log axes."""
    values = np.asarray(values, dtype=float).copy()
    values[~(values > 0)] = np.nan
    return values


__all__ = [
    "AXIS_NAMES",
    "COLORS",
    "DPI",
    "PHYSICS",
    "PLAN",
    "REFERENCE",
    "RPY_NAMES",
    "STYLE",
    "add_legend",
    "figure_title",
    "joint_label",
    "panel_title",
    "plot_components",
    "plot_joints",
    "plot_reference",
    "plot_targets",
    "positive",
    "style_handles",
    "time_axis",
]
