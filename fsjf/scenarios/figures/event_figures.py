"""Figures of a run with joint-mode events (issue 15).

- ``events_joints.png``: every joint angle [deg] of the PHYSICS over time, a free joint's
  stretch drawn thin, a locked one dashed, with the event times marked by labelled
  vertical lines ("t = 12 s: joint 3 -> free").
- ``events_momentum_energy.png``: the total linear and angular momentum (inertial frame,
  about the inertial origin) and the kinetic energy across the events; the energy drops at
  a lock (the brake's impulse), and momentum is continuous at every event.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from fsjf.scenarios.figures.data import RunData
from fsjf.scenarios.figures.drawing import AXIS_NAMES, COLORS, joint_label, panel_title, time_axis

#: Line style per joint mode.
MODE_STYLE = {
    "active": {"linewidth": 1.6},
    "free": {"linewidth": 0.9},
    "locked": {"linewidth": 1.6, "linestyle": "--"},
}


def mark_events(ax, data: RunData, label: bool = True) -> None:
    """Vertical lines at the event times, labelled with the joint and its new mode."""
    for e in data.run.summary.get("events", []):
        ax.axvline(e["t_s"], color="0.35", linewidth=1.0, linestyle=":")
        if label:
            ax.annotate(
                f"t = {e['t_s']:.4g} s: joint {e['joint']} -> {e['new_mode']}",
                xy=(e["t_s"], 1.0), xycoords=("data", "axes fraction"), rotation=90,
                va="top", ha="right", fontsize=8, color="0.2",
            )  # fmt: skip


def events_joints(fig: Figure, data: RunData) -> None:
    ax = fig.subplots(1, 1)
    physics = data.run.physics
    modes = getattr(physics, "modes", None)
    for c, joint in enumerate(data.robot.joint_numbers):
        angle = data.positions(physics, [joint])[:, 0]
        column = None if modes is None or not len(modes) else modes[:, physics.joint_numbers.index(joint)]
        if column is None:
            ax.plot(physics.t, angle, color=COLORS[c % 10], label=joint_label(joint))
            continue
        first = True
        for mode in ("active", "free", "locked"):
            shown = np.where(column == mode, angle, np.nan)
            if np.isfinite(shown).any():
                ax.plot(physics.t, shown, color=COLORS[c % 10], **MODE_STYLE[mode],
                        label=joint_label(joint) if first else None)  # fmt: skip
                first = False
    mark_events(ax, data)
    ax.set_ylabel(data.axis_label(data.robot.joint_numbers, "position"))
    ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0,
              title="thick: active, thin: free, dashed: locked")  # fmt: skip
    panel_title(ax, "a", "joint angles (physics) with the event times")
    time_axis(ax)


def events_momentum_energy(fig: Figure, data: RunData) -> None:
    ax_p, ax_l, ax_e = fig.subplots(3, 1, sharex=True)
    mon = data.monitor
    t = data.run.physics.t
    for ax, part, name, unit in ((ax_p, slice(0, 3), "P", "kg m/s"), (ax_l, slice(3, 6), "L", "kg m$^2$/s")):
        values = mon["momentum"][:, part]
        for k in range(3):
            ax.plot(t, values[:, k], color=COLORS[k], label=f"${name}_{AXIS_NAMES[k]}$")
        ax.set_ylabel(f"{name} [{unit}]")
        ax.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
        mark_events(ax, data, label=False)
    ax_e.plot(t, mon["kinetic_energy_J"], color="black", label="0.5 v$^T$ M v")
    for e in data.run.summary.get("events", []):
        ax_e.plot(
            [e["t_s"]] * 2, [e["kinetic_energy_before_J"], e["kinetic_energy_after_J"]], "o-", color="C3"
        )
    mark_events(ax_e, data)
    ax_e.set_ylabel("kinetic energy [J]")
    ax_e.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    c = data.run.summary.get("momentum_continuity", {})
    panel_title(ax_p, "a", "total linear momentum P, inertial frame")
    panel_title(ax_l, "b", "total angular momentum L about the inertial origin "
                f"(largest change across an event: {c.get('max_change_across_event_samples_relative', 0.0):.1e} of scale)")  # fmt: skip
    panel_title(ax_e, "c", "kinetic energy (red: before and after each event)")
    time_axis(ax_e)


__all__ = ["events_joints", "events_momentum_energy", "mark_events"]
