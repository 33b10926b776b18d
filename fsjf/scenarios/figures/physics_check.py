"""The zero-torque physics check drawn for every run: total momentum and the passive torque.

Panels: the linear momentum P [kg m/s] and the angular momentum L about the inertial
origin [kg m^2/s], both in the inertial frame, of the PHYSICS (solid) and of the PLAN
(dashed), with their drifts; and the passive
joints' torque [N m] of the physics (zero for a free-swinging joint) next to the torque
the plan would need (``pin.rnea`` along the plan, from the replay report).
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from fsjf.coupling.terms import momentum_world
from fsjf.scenarios.figures.data import RunData
from fsjf.scenarios.figures.drawing import (
    AXIS_NAMES,
    COLORS,
    PHYSICS,
    PLAN,
    joint_label,
    panel_title,
    time_axis,
)


def plan_momentum(data: RunData) -> np.ndarray | None:
    if data.plan is None:
        return None
    return np.array([momentum_world(data.robot, q, v) for q, v in zip(data.plan.q, data.plan.v, strict=True)])


def physics_check(fig: Figure, data: RunData) -> None:
    ax_p, ax_l, ax_tau = fig.subplots(3, 1, sharex=True)
    mon = data.monitor
    momentum = {"physics": mon["momentum"], "plan": plan_momentum(data)}
    for ax, part, unit, name in ((ax_p, slice(0, 3), "kg m/s", "P"), (ax_l, slice(3, 6), "kg m$^2$/s", "L")):
        keys = []
        for track in data.tracks:
            values = momentum["plan" if track is data.plan else "physics"][:, part]
            drift = np.abs(values - values[:1]).max()
            for k in range(3):
                ax.plot(
                    track.t,
                    values[:, k],
                    color=COLORS[k],
                    **track.style,
                    label=f"${name}_{AXIS_NAMES[k]}$" if track is data.physics else None,
                )
            keys.append(
                Line2D([], [], color="0.3", **track.style, label=f"{track.label}: drift {drift:.1e} {unit}")
            )
        ax.set_ylabel(f"{name} [{unit}]")
        handles, _ = ax.get_legend_handles_labels()
        ax.legend(handles=handles + keys, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)
    panel_title(ax_p, "a", "total linear momentum P, inertial frame")
    panel_title(ax_l, "b", "total angular momentum L about the inertial origin")

    passive_tau = mon["passive_torque_Nm"]
    for k, joint in enumerate(data.passive):
        ax_tau.plot(
            data.physics.t,
            passive_tau[:, k],
            color=COLORS[k % len(COLORS)],
            **PHYSICS,
            label=f"{joint_label(joint)}, physics: max {np.abs(passive_tau[:, k]).max():.1e} N m",
        )
    replay = data.run.replay
    if replay is not None and data.plan is not None:
        needed = np.asarray(replay.passive_torque_required_Nm).reshape(len(data.plan.t), -1)
        for k, joint in enumerate(data.passive):
            ax_tau.plot(
                data.plan.t,
                needed[:, k],
                color=COLORS[k % len(COLORS)],
                **PLAN,
                label=f"{joint_label(joint)}, torque the plan needs (rnea): "
                f"max {np.abs(needed[:, k]).max():.1e} N m",
            )
    panel_title(ax_tau, "c", "passive joint torque $\\tau_P$ (zero for a free-swinging joint)")
    ax_tau.set_ylabel("torque [N m]")
    time_axis(ax_tau)
    ax_tau.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


__all__ = ["physics_check", "plan_momentum"]
