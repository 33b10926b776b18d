"""The figures of the first-order plan scenarios (Section 5.1): Figs 3-10.

Figs 3 and 4 (track-ee), 5 (all joints), 6 and 7 (regulate-passive), 8 and 9
(track-ee-and-regulate) and 10 (regulate-fixed-attitude).  The PLAN (``run.plan``) is
dashed, the PHYSICS (``run.physics``) solid; where they part, the relation the planner
used is not what the free-swinging joints do.  Positions in m (inertial frame), angles
in deg, attitudes roll-pitch-yaw [deg] in the ``pin.rpy`` convention, time in s.  When a
scenario falls back to a second-order run (``run.plan is None``), only the physics is drawn.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from fsjf.scenarios.figures.data import RunData, base_rpy_deg, deflection_deg, ee_rpy_deg
from fsjf.scenarios.figures.drawing import (
    AXIS_NAMES,
    COLORS,
    REFERENCE,
    RPY_NAMES,
    add_legend,
    panel_title,
    plot_components,
    plot_joints,
    plot_limits,
    plot_reference,
    plot_targets,
    positive,
    time_axis,
)

#: The paper's stated order of the base attitude deflection in Fig 10 (unit not given).
PAPER_FIG10_DEFLECTION = 1e-11


def equal_box(ax3d, points: np.ndarray | None = None) -> None:
    """Equal scale on the three axes of a 3D plot, viewed obliquely across the plane of ``points``.

    ``points`` (N, 3) are all the drawn paths; when they are curved, the view looks along
    the normal of their best-fit plane, tilted 20 deg down and turned 30 deg, so that a
    path in that plane shows its shape and one out of it does not collapse to a line.
    """
    limits = np.array([ax3d.get_xlim3d(), ax3d.get_ylim3d(), ax3d.get_zlim3d()])
    centre, half = limits.mean(axis=1), 0.5 * np.ptp(limits, axis=1).max()
    ax3d.set_xlim3d(centre[0] - half, centre[0] + half)
    ax3d.set_ylim3d(centre[1] - half, centre[1] + half)
    ax3d.set_zlim3d(centre[2] - half, centre[2] + half)
    ax3d.set_box_aspect((1.0, 1.0, 1.0), zoom=0.9)
    if points is not None and len(points) >= 3:
        _, sigma, vt = np.linalg.svd(points - points.mean(axis=0))
        if sigma[1] > 1e-2 * sigma[0]:
            normal = vt[2] if vt[2, 2] >= 0 else -vt[2]
            elev = np.degrees(np.arcsin(np.clip(normal[2], -1.0, 1.0))) - 20.0
            azim = np.degrees(np.arctan2(normal[1], normal[0])) + 30.0
            ax3d.view_init(elev=float(np.clip(elev, 15.0, 70.0)), azim=float(azim))


def ee_position_panel(ax, data: RunData) -> None:
    """Panel (a) of Figs 3 and 8: the ``ee`` position [m] (inertial frame) and the desired path."""
    plot_components(ax, data, data.ee_m, [f"$x_e$ ({n})" for n in AXIS_NAMES])
    if data.run.ee_desired_m is not None:
        for k in range(3):
            ax.plot(data.physics.t, data.run.ee_desired_m[:, k], **REFERENCE)
    panel_title(ax, "a", "end-effector position $x_e$")
    ax.set_ylabel("position [m]")
    add_legend(ax, data, "desired path", outside=True)


def fig03(fig: Figure, data: RunData) -> None:
    ax_pos, ax_rpy = fig.subplots(2, 1, sharex=True)
    ee_position_panel(ax_pos, data)

    plot_components(ax_rpy, data, lambda tr: ee_rpy_deg(data.robot, tr.q), list(RPY_NAMES))
    target = data.run.scenario.plan.get("ee_target_rpy_deg")
    if target is not None:
        final = ee_rpy_deg(data.robot, data.physics.q)[-1]
        for k, value in enumerate(target):
            # the same attitude may be reached with rpy values 360 deg apart
            value = value + 360.0 * np.round((final[k] - value) / 360.0)
            ax_rpy.plot(
                data.physics.t[-1], value, marker="X", markersize=10, color=COLORS[k], linestyle="none"
            )
        ax_rpy.plot([], [], marker="X", markersize=10, color="0.3", linestyle="none", label="target attitude")
    panel_title(ax_rpy, "b", r"end-effector attitude $\Psi_e$ (roll, pitch, yaw; pin.rpy)")
    ax_rpy.set_ylabel("angle [deg]")
    time_axis(ax_rpy)
    add_legend(ax_rpy, data, outside=True)


def path_figure(fig: Figure, data: RunData) -> None:
    """Figs 4 and 9: the 3D ee path (actual vs desired) and the distance to the desired path."""
    ax3d = fig.add_subplot(1, 2, 1, projection="3d")
    ax_err = fig.add_subplot(1, 2, 2)
    desired = data.run.ee_desired_m
    if desired is not None:
        ax3d.plot(*desired.T, **REFERENCE, label="desired path")
    drawn = [] if desired is None else [desired]
    for track in data.tracks:
        points = data.ee_m(track)
        drawn.append(points)
        color = COLORS[1] if track is data.plan else COLORS[0]
        ax3d.plot(*points.T, color=color, **track.style, label=track.label)
    start = data.ee_m(data.physics)[0]
    ax3d.scatter(*start, color="green", s=40, marker="o", label="start", depthshade=False)
    target = data.run.scenario.plan.get("ee_target_m")
    if target is not None:
        ax3d.scatter(*target, color="red", s=60, marker="X", label="target", depthshade=False)
    mid = data.run.scenario.plan.get("ee_mid_m")
    if mid is not None:
        ax3d.scatter(*mid, color="purple", s=40, marker="^", label="arc mid point", depthshade=False)
    ax3d.set_xlabel("x [m]")
    ax3d.set_ylabel("y [m]")
    ax3d.set_zlabel("z [m]")
    equal_box(ax3d, np.vstack(drawn))
    ax3d.set_title("(a) end-effector path, inertial frame", loc="left")
    ax3d.legend(loc="upper center", bbox_to_anchor=(0.5, -0.06), ncol=2)

    if desired is not None:
        for track in data.tracks:
            color = COLORS[1] if track is data.plan else COLORS[0]
            ref = (
                desired
                if track is data.physics
                else np.array([np.interp(track.t, data.physics.t, desired[:, k]) for k in range(3)]).T
            )
            error = np.linalg.norm(data.ee_m(track) - ref, axis=1)
            ax_err.semilogy(
                track.t,
                positive(error),
                color=color,
                **track.style,
                label=f"{track.label}: max {np.nanmax(error):.2e} m",
            )
    if data.plan is not None:
        gap = (
            np.linalg.norm(data.ee_m(data.physics) - data.ee_m(data.plan), axis=1)
            if len(data.plan.t) == len(data.physics.t)
            else None
        )
        if gap is not None:
            ax_err.semilogy(
                data.physics.t,
                positive(gap),
                color=COLORS[3],
                linestyle="-.",
                linewidth=1.6,
                label=f"physics - plan: max {np.nanmax(gap):.2e} m",
            )
    ax_err.set_title("(b) distance of the end-effector from the desired path", loc="left")
    ax_err.set_ylabel("distance [m] (log scale)")
    time_axis(ax_err)
    if ax_err.get_legend_handles_labels()[0]:  # nothing to name in a run that was not run
        ax_err.legend(loc="lower right")


def joint_figure(fig: Figure, data: RunData, joints, highlight, reference: bool) -> None:
    """Figs 5, 6, 7: joint angles and velocities vs time."""
    ax_q, ax_v = fig.subplots(2, 1, sharex=True)
    plot_joints(ax_q, data, joints, data.positions, highlight)
    plot_limits(ax_q, data, joints, "position")
    plot_joints(ax_v, data, joints, data.rates, highlight)
    ref_label = None
    if reference and data.reference is not None:
        plot_reference(ax_q, data, data.reference[0], data.passive)
        plot_reference(ax_v, data, data.reference[1], data.passive)
        ref_label = "passive reference"
        plot_targets(ax_q, data)
    panel_title(ax_q, "a", "joint angles $\\theta$")
    ax_q.set_ylabel(data.axis_label(joints, "position"))
    panel_title(ax_v, "b", "joint velocities $\\dot\\theta$")
    ax_v.set_ylabel(data.axis_label(joints, "velocity"))
    time_axis(ax_v)
    add_legend(ax_q, data, ref_label, outside=True)
    add_legend(ax_v, data, ref_label, outside=True)


def fig05(fig: Figure, data: RunData) -> None:
    joints = tuple(data.robot.joint_numbers)
    joint_figure(fig, data, joints, data.passive, reference=False)


def fig06(fig: Figure, data: RunData) -> None:
    joint_figure(fig, data, data.passive, data.passive, reference=True)


def fig07(fig: Figure, data: RunData) -> None:
    joint_figure(fig, data, data.active, (), reference=False)


def passive_angle_panel(ax, data: RunData, letter: str) -> None:
    plot_joints(ax, data, data.passive, data.positions)
    plot_limits(ax, data, data.passive, "position")
    ref_label = None
    if data.reference is not None:
        plot_reference(ax, data, data.reference[0], data.passive)
        ref_label = "passive reference"
    plot_targets(ax, data)
    panel_title(ax, letter, "passive joint angle $\\theta_P$")
    ax.set_ylabel(data.axis_label(data.passive, "position"))
    add_legend(ax, data, ref_label, outside=True)


def fig08(fig: Figure, data: RunData) -> None:
    ax_pos, ax_p = fig.subplots(2, 1, sharex=True)
    ee_position_panel(ax_pos, data)
    passive_angle_panel(ax_p, data, "b")
    time_axis(ax_p)


def fig10(fig: Figure, data: RunData) -> None:
    ax_p, ax_b, ax_d = fig.subplots(3, 1, sharex=True)
    passive_angle_panel(ax_p, data, "a")
    plot_components(ax_b, data, lambda tr: base_rpy_deg(tr.q), list(RPY_NAMES))
    panel_title(ax_b, "b", "base attitude $\\Psi_0$ (roll, pitch, yaw; pin.rpy)")
    ax_b.set_ylabel("angle [deg]")
    add_legend(ax_b, data, outside=True)
    for track in data.tracks:
        deflection = deflection_deg(track.q)
        ax_d.semilogy(
            track.t,
            positive(deflection),
            color="0.2",
            **track.style,
            label=f"{track.label}: max {deflection.max():.2e} deg",
        )
    ax_d.axhline(
        PAPER_FIG10_DEFLECTION,
        color=COLORS[3],
        linestyle="-.",
        linewidth=1.4,
        label="paper: order $10^{-11}$ (unit not stated)",
    )
    panel_title(ax_d, "c", "base attitude deflection: rotation angle from the initial attitude")
    ax_d.set_ylabel("|deflection| [deg] (log)")
    time_axis(ax_d)
    ax_d.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


__all__ = [
    "PAPER_FIG10_DEFLECTION",
    "ee_position_panel",
    "equal_box",
    "fig03",
    "fig05",
    "fig06",
    "fig07",
    "fig08",
    "fig10",
    "joint_figure",
    "passive_angle_panel",
    "path_figure",
]
