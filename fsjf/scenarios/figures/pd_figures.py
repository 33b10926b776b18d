"""The figures of the second-order PD scenario (Section 5.2.2, eq 82): Figs 12 and 13.

Fig 12 sets the physics' passive joint angle and acceleration against the closed form of
the error dynamics ``e'' + K_D e' + K_P e = 0`` the controller imposes, with settling
times; Fig 13 shows the active joints' angles, accelerations and torques.  There is no
plan: every line is the closed-loop zero-torque physics.  Angles in deg, accelerations
in deg/s^2, torques in N m, time in s.
"""

from __future__ import annotations

import numpy as np
from matplotlib.figure import Figure

from fsjf.motion.passive_pd import pd_error_closed_form
from fsjf.robot.joint_units import joint_units
from fsjf.scenarios.figures.data import RunData
from fsjf.scenarios.figures.drawing import (
    COLORS,
    PHYSICS,
    add_legend,
    joint_label,
    panel_title,
    plot_joints,
    plot_limits,
    plot_targets,
    time_axis,
)
from fsjf.scenarios.joint_inputs import passive_targets_si


def closed_form_passive(t, targets_si, theta0_si, rate0_si, kp: float, kd: float):
    """Closed-form passive joint values and accelerations of ``e'' + kd e' + kp e = 0``,
    ``e = target - theta``, in SI.

    ``t`` (N,) [s]; ``targets_si``, ``theta0_si`` (p,) [rad | m] and ``rate0_si`` (p,)
    [rad/s | m/s] are the targets and the initial values and rates of the passive joints.
    Returns ``(theta_P (N, p) [rad | m], thetaddot_P (N, p) [rad/s^2 | m/s^2])``.
    """
    angle, accel = [], []
    for target, theta0, rate0 in zip(targets_si, theta0_si, rate0_si, strict=True):
        e0, edot0 = target - theta0, -rate0
        # derivatives of a solution of a constant-coefficient linear ODE solve it too
        eddot0 = -kd * edot0 - kp * e0
        e3dot0 = -kd * eddot0 - kp * edot0
        angle.append(target - pd_error_closed_form(t, e0, edot0, kp, kd))
        accel.append(-pd_error_closed_form(t, eddot0, e3dot0, kp, kd))
    return np.array(angle).T, np.array(accel).T


def closed_form(data: RunData):
    """Closed-form theta_P, thetaddot_P (N, p) [deg, deg/s^2 | m, m/s^2] of the run's PD gains and targets."""
    run = data.run
    kp, kd = run.summary["pd"]["kp"], run.summary["pd"]["kd"]
    t = data.physics.t
    q0 = data.physics.q[0, [data.robot.q_index(j) for j in data.passive]]
    v0 = data.physics.v[0, [data.robot.v_index(j) for j in data.passive]]
    targets = passive_targets_si(data.robot, run.scenario)
    angle, accel = closed_form_passive(t, targets, q0, v0, kp, kd)
    return data.to_display(angle, data.passive), data.to_display(accel, data.passive)


def fig12(fig: Figure, data: RunData) -> None:
    ax_q, ax_a, ax_e = fig.subplots(3, 1, sharex=True)
    t = data.physics.t
    pd_summary = data.run.summary["pd"]
    closed_angle, closed_accel = closed_form(data)
    closed = {"linestyle": "--", "linewidth": 2.0, "color": "black"}
    closed_label = (
        f"closed form of $\\ddot e + K_D \\dot e + K_P e = 0$ ($K_P$ = {pd_summary['kp']:g}, "
        f"$K_D$ = {pd_summary['kd']:g})"
    )

    physics_angle = data.positions(data.physics, data.passive)
    for k, joint in enumerate(data.passive):
        color = COLORS[k % len(COLORS)]
        ax_q.plot(t, physics_angle[:, k], color=color, **PHYSICS, label=f"{joint_label(joint)}: physics")
        ax_q.plot(t, closed_angle[:, k], **closed, label=closed_label if k == 0 else None)
    plot_targets(ax_q, data)
    bands = [f"{b['band']:g} {b['unit']}" for b in pd_summary["settle_band"]]
    for k, (ts, tc) in enumerate(
        zip(pd_summary["settling_time_s"], pd_summary["closed_form_settling_time_s"], strict=True)
    ):
        if ts is not None:
            ax_q.axvline(
                ts,
                color=COLORS[k % len(COLORS)],
                linestyle="-.",
                linewidth=1.3,
                label=f"settled (within {bands[k]}), physics: {ts:.2f} s",
            )
        if tc is not None:
            ax_q.axvline(
                tc, color="0.4", linestyle=":", linewidth=1.3, label=f"settled, closed form: {tc:.2f} s"
            )
    if data.run.scenario.name == "pd-regulate" and data.passive == (1,) and data.robot.name == "ssrms":
        ax_q.axvline(
            28.1, color=COLORS[3], linestyle=(0, (1, 3)), linewidth=1.3, label="paper: settled at 28.1 s"
        )
    panel_title(ax_q, "a", "passive joint angle $\\theta_P$")
    ax_q.set_ylabel(data.axis_label(data.passive, "position"))
    ax_q.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)

    physics_accel = data.accels(data.physics, data.passive)
    for k, joint in enumerate(data.passive):
        ax_a.plot(
            t,
            physics_accel[:, k],
            color=COLORS[k % len(COLORS)],
            **PHYSICS,
            label=f"{joint_label(joint)}: physics",
        )
        ax_a.plot(t, closed_accel[:, k], **closed, label="closed form" if k == 0 else None)
    panel_title(ax_a, "b", "passive joint acceleration $\\ddot\\theta_P$")
    ax_a.set_ylabel(data.axis_label(data.passive, "acceleration"))
    ax_a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)

    for k, joint in enumerate(data.passive):
        deviation = physics_angle[:, k] - closed_angle[:, k]
        ax_e.plot(
            t,
            deviation,
            color=COLORS[k % len(COLORS)],
            **PHYSICS,
            label=f"{joint_label(joint)}: max |dev| {np.abs(deviation).max():.2e} {joint_units(data.robot, joint).position}",
        )
    panel_title(ax_e, "c", "physics minus closed form (where the controller's model and the physics part)")
    ax_e.set_ylabel(data.axis_label(data.passive, "deviation"))
    time_axis(ax_e)
    ax_e.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


def fig13(fig: Figure, data: RunData) -> None:
    ax_q, ax_a, ax_tau = fig.subplots(3, 1, sharex=True)
    plot_joints(ax_q, data, data.active, data.positions)
    plot_limits(ax_q, data, data.active, "position")
    panel_title(ax_q, "a", "active joint angles $\\theta_A$")
    ax_q.set_ylabel(data.axis_label(data.active, "position"))
    plot_joints(ax_a, data, data.active, data.accels)
    panel_title(ax_a, "b", "active joint accelerations $\\ddot\\theta_A$")
    ax_a.set_ylabel(data.axis_label(data.active, "acceleration"))
    torque_index = [data.robot.v_index(j) for j in data.active]
    tau = data.run.physics.tau[:, torque_index]
    for k, joint in enumerate(data.active):
        ax_tau.plot(
            data.physics.t, tau[:, k], color=COLORS[k % len(COLORS)], **PHYSICS, label=joint_label(joint)
        )
    plot_limits(ax_tau, data, data.active, "effort")
    panel_title(ax_tau, "c", "active joint torques $\\tau_A$")
    ax_tau.set_ylabel(data.axis_label(data.active, "effort"))
    time_axis(ax_tau)
    for ax in (ax_q, ax_a, ax_tau):
        add_legend(ax, data, outside=True)


__all__ = ["closed_form", "closed_form_passive", "fig12", "fig13"]
