"""PNG figures of a scenario run in the style of the paper's Section 5 figures (Figs 3-13).

:func:`scenario_figures` writes, for a :class:`~fsjf.scenarios.runner.ScenarioRun`, the
paper's figures of that task plus a zero-torque physics check:

========================  ==================================================================
task / kind               files
========================  ==================================================================
track-ee (5.1.1)          ``fig03_ee_pose.png``, ``fig04_ee_path.png``, ``fig05_joints.png``
regulate-passive (5.1.2)  ``fig06_passive_joints.png``, ``fig07_active_joints.png``
track-ee-and-regulate     ``fig08_ee_position_passive.png``, ``fig09_ee_path.png``
regulate-fixed-attitude   ``fig10_passive_base_attitude.png``
kind = "pd" (5.2.2)       ``fig12_passive_pd.png``, ``fig13_active_pd.png``
every run                 ``physics_check.png`` (momentum and passive torque)
========================  ==================================================================

Line styles are the same everywhere: the first-order PLAN (``run.plan``, the relation the
planner used) is dashed, the PHYSICS (``run.physics``, the zero-torque simulation) is
solid, references and desired paths are dotted black.  Where the plan and the physics
part, the relation the planner used is not what the free-swinging joints do.

Units at the edges: angles in degrees, time in s, positions in m, torques in N m; the
base and ``ee`` attitudes are roll-pitch-yaw in the ``pin.rpy`` convention.  Joints are
labelled with the paper's 1-based numbers.

Rendering uses :class:`matplotlib.figure.Figure` with the Agg canvas only (no pyplot, no
global figure registry); style settings are scoped to each figure with
``matplotlib.rc_context``.  Each PNG is rendered to memory and written with
:func:`fsjf.fileio.atomic_write_bytes`, so a file is either complete or absent.

Accelerations of the physics are exact, not finite differences: ``pin.aba(q, v, tau)``
with the stored generalized forces (in torque mode the applied ones; in motion mode
``tau = rnea(q, v, a)``, whose forward dynamics returns ``a``).
"""

from __future__ import annotations

import io
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib
import numpy as np
import pinocchio as pin
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from scipy.interpolate import CubicSpline

from fsjf.control import pd_error_closed_form
from fsjf.fileio import atomic_write_bytes
from fsjf.kinematics import momentum_world
from fsjf.replay import ee_positions
from fsjf.simulate import monitor
from fsjf.state import base_rotation

if TYPE_CHECKING:
    from fsjf.scenarios.runner import ScenarioRun

#: Resolution of every figure [dots per inch]; sizes below are in inches.
DPI = 100
#: Scoped matplotlib style: every font >= 9 pt at 100 dpi.
STYLE = {
    "font.size": 10,
    "axes.titlesize": 11,
    "axes.labelsize": 10,
    "legend.fontsize": 9,
    "xtick.labelsize": 9,
    "ytick.labelsize": 9,
    "figure.titlesize": 12,
    "axes.grid": True,
    "grid.alpha": 0.35,
    "lines.linewidth": 1.6,
}
PLAN = {"linestyle": "--", "linewidth": 1.6}
PHYSICS = {"linestyle": "-", "linewidth": 1.6}
REFERENCE = {"linestyle": ":", "linewidth": 1.8, "color": "black"}
COLORS = matplotlib.color_sequences["tab10"]
AXIS_NAMES = ("x", "y", "z")
RPY_NAMES = ("roll", "pitch", "yaw")
#: The paper's stated order of the base attitude deflection in Fig 10 (unit not given).
PAPER_FIG10_DEFLECTION = 1e-11

#: File name -> (paper figure number or None, size [in]).
FIGURES: dict[str, tuple[int | None, tuple[float, float]]] = {
    "fig03_ee_pose.png": (3, (10.0, 7.0)),
    "fig04_ee_path.png": (4, (12.0, 6.0)),
    "fig05_joints.png": (5, (11.0, 7.0)),
    "fig06_passive_joints.png": (6, (10.0, 7.0)),
    "fig07_active_joints.png": (7, (11.0, 7.0)),
    "fig08_ee_position_passive.png": (8, (10.0, 7.0)),
    "fig09_ee_path.png": (9, (12.0, 6.0)),
    "fig10_passive_base_attitude.png": (10, (10.0, 9.0)),
    "fig12_passive_pd.png": (12, (10.0, 9.0)),
    "fig13_active_pd.png": (13, (11.0, 9.0)),
    "physics_check.png": (None, (10.0, 9.0)),
}
#: Paper figures per plan task (``scenario.plan["task"]``) and for ``kind = "pd"``.
TASK_FIGURES: dict[str, tuple[str, ...]] = {
    "track-ee": ("fig03_ee_pose.png", "fig04_ee_path.png", "fig05_joints.png"),
    "regulate-passive": ("fig06_passive_joints.png", "fig07_active_joints.png"),
    "track-ee-and-regulate": ("fig08_ee_position_passive.png", "fig09_ee_path.png"),
    "regulate-fixed-attitude": ("fig10_passive_base_attitude.png",),
    "pd": ("fig12_passive_pd.png", "fig13_active_pd.png"),
}
CHECK_FIGURE = "physics_check.png"


def figure_names(run: ScenarioRun) -> list[str]:
    """File names :func:`scenario_figures` writes for ``run`` (in that order)."""
    scenario = run.scenario
    task = "pd" if scenario.kind == "pd" else scenario.plan.get("task")
    return [*TASK_FIGURES.get(task, ()), CHECK_FIGURE]


def figure_size_px(name: str) -> tuple[int, int]:
    """(width, height) [px] of the figure file ``name``."""
    width, height = FIGURES[name][1]
    return round(width * DPI), round(height * DPI)


def scenario_figures(run: ScenarioRun, out_dir: Path) -> list[Path]:
    """Write the PNG figures of ``run`` into ``out_dir`` (an existing directory); their paths.

    See the module docstring for the files and conventions.
    """
    out = Path(out_dir)
    data = _RunData(run)
    written = []
    for name in figure_names(run):
        number, size = FIGURES[name]
        with matplotlib.rc_context(STYLE):
            fig = Figure(figsize=size, dpi=DPI, layout="constrained")
            FigureCanvasAgg(fig)
            _BUILDERS[name](fig, data)
            _title(fig, data, number, _QUANTITY[name])
            buffer = io.BytesIO()
            fig.savefig(buffer, format="png", dpi=DPI)
        written.append(atomic_write_bytes(out / name, buffer.getvalue()))
    return written


# -- data of a run --------------------------------------------------------------------------
def _ee_rpy_deg(robot, qs: np.ndarray) -> np.ndarray:
    """(N, 3) ``ee`` roll, pitch, yaw [deg] (pin.rpy), unwrapped over time."""
    out = np.empty((len(qs), 3))
    for k, q in enumerate(qs):
        pin.framesForwardKinematics(robot.model, robot.data, q)
        out[k] = pin.rpy.matrixToRpy(robot.data.oMf[robot.ee_frame_id].rotation)
    return np.degrees(np.unwrap(out, axis=0))


def _base_rpy_deg(qs: np.ndarray) -> np.ndarray:
    """(N, 3) base roll, pitch, yaw [deg] (pin.rpy), unwrapped over time."""
    rpy = np.array([pin.rpy.matrixToRpy(base_rotation(q)) for q in qs]).reshape(-1, 3)
    return np.degrees(np.unwrap(rpy, axis=0))


def _deflection_deg(qs: np.ndarray) -> np.ndarray:
    """(N,) rotation angle [deg] of the base from its attitude at the first sample."""
    r0 = base_rotation(qs[0])
    return np.degrees([np.linalg.norm(pin.log3(r0.T @ base_rotation(q))) for q in qs])


@dataclass
class _Track:
    """One time history (physics or plan) in the units of the figures."""

    label: str
    style: dict
    t: np.ndarray
    q: np.ndarray
    v: np.ndarray
    accel: Callable[[], np.ndarray]  # (N, nv), computed on demand

    @cached_property
    def a(self) -> np.ndarray:
        return self.accel()


class _RunData:
    """The numbers of a run the figures need, computed once (lazily)."""

    def __init__(self, run):
        self.run = run
        self.robot = run.robot
        self.partition = run.partition
        self.passive = tuple(run.partition.passive)
        self.active = tuple(run.partition.active)
        physics = run.physics
        label = (
            "physics (closed loop, zero-torque passive)"
            if run.plan is None
            else "physics (zero-torque replay)"
        )
        self.physics = _Track(label, PHYSICS, physics.t, physics.q, physics.v, self._physics_accel)
        self.plan = None
        if run.plan is not None:
            plan = run.plan
            self.plan = _Track(
                f"plan ({plan.form} first-order relation)", PLAN, plan.t, plan.q, plan.v, self._plan_accel
            )

    @property
    def tracks(self) -> list[_Track]:
        """The plan (if any) then the physics: the physics is drawn on top."""
        return [track for track in (self.plan, self.physics) if track is not None]

    def _physics_accel(self) -> np.ndarray:
        model, data, phys = self.robot.model, self.robot.data, self.run.physics
        return np.array(
            [pin.aba(model, data, q, v, tau) for q, v, tau in zip(phys.q, phys.v, phys.tau, strict=True)]
        ).reshape(len(phys.t), self.robot.nv)

    def _plan_accel(self) -> np.ndarray:
        plan = self.run.plan
        return CubicSpline(plan.t, plan.v, axis=0).derivative()(plan.t)

    # joint quantities [deg, deg/s, deg/s^2]
    def angles_deg(self, track: _Track, joints) -> np.ndarray:
        return np.degrees(track.q[:, [self.robot.q_index(j) for j in joints]])

    def rates_deg(self, track: _Track, joints) -> np.ndarray:
        return np.degrees(track.v[:, [self.robot.v_index(j) for j in joints]])

    def accels_deg(self, track: _Track, joints) -> np.ndarray:
        return np.degrees(track.a[:, [self.robot.v_index(j) for j in joints]])

    def ee_m(self, track: _Track) -> np.ndarray:
        return ee_positions(self.robot, track.q)

    @cached_property
    def reference(self) -> tuple[np.ndarray, np.ndarray] | None:
        """(theta_d [deg] (N, p), thetadot_d [deg/s] (N, p)) at the physics times, or None."""
        if self.run.reference is None:
            return None
        values = [self.run.reference(float(t)) for t in self.physics.t]
        theta = np.array([np.atleast_1d(v[0]) for v in values], dtype=float)
        rate = np.array([np.atleast_1d(v[1]) for v in values], dtype=float)
        return np.degrees(theta), np.degrees(rate)

    @cached_property
    def passive_targets_deg(self) -> list[float] | None:
        scenario = self.run.scenario
        table = scenario.pd if scenario.kind == "pd" else scenario.plan
        targets = table.get("passive_target_deg")
        return None if targets is None else list(targets)

    @cached_property
    def monitor(self) -> dict:
        return monitor(self.robot, self.run.physics)


# -- drawing helpers -------------------------------------------------------------------------
def _joint_label(joint: int, passive: bool = False) -> str:
    return f"joint {joint} (passive)" if passive else f"joint {joint}"


def _style_handles(data: _RunData, reference: str | None = None) -> list[Line2D]:
    """Legend entries for the line styles: plan dashed, physics solid, reference dotted."""
    handles = [Line2D([], [], color="0.3", **track.style, label=track.label) for track in data.tracks]
    if reference:
        handles.append(Line2D([], [], **REFERENCE, label=reference))
    return handles


def _legend(ax, data: _RunData, reference: str | None = None, outside: bool = False, **kwargs) -> None:
    """Legend: the labelled lines (colour = component) plus the line-style key."""
    handles, _ = ax.get_legend_handles_labels()
    handles = handles + _style_handles(data, reference)
    if outside:
        ax.legend(handles=handles, loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0, **kwargs)
    else:
        ax.legend(handles=handles, **kwargs)


def _plot_components(ax, data: _RunData, series: Callable[[_Track], np.ndarray], labels, widths=None) -> None:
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


def _plot_joints(ax, data: _RunData, joints, series, highlight=()) -> None:
    labels = [_joint_label(j, j in highlight) for j in joints]
    widths = [3.2 if j in highlight else 1.6 for j in joints]
    _plot_components(ax, data, lambda track: series(track, joints), labels, widths)


def _plot_reference(ax, data: _RunData, values: np.ndarray, joints) -> None:
    for k, _ in enumerate(joints):
        ax.plot(data.physics.t, values[:, k], **REFERENCE)


def _plot_targets(ax, data: _RunData) -> None:
    targets = data.passive_targets_deg
    if targets is None:
        return
    for k, (joint, target) in enumerate(zip(data.passive, targets, strict=True)):
        ax.axhline(
            target,
            color=COLORS[k % len(COLORS)],
            linewidth=1.0,
            alpha=0.6,
            label=f"target joint {joint}: {target:g} deg",
        )


def _time_axis(ax) -> None:
    ax.set_xlabel("time t [s]")


def _panel(ax, letter: str, title: str) -> None:
    ax.set_title(f"({letter}) {title}", loc="left")


def _title(fig: Figure, data: _RunData, number: int | None, quantity: str) -> None:
    run = data.run
    head = f"Fig. {number} (paper): {quantity}" if number is not None else quantity
    method = run.summary.get("method", "")
    sub = f"scenario {run.scenario.name}, planner {run.planner}" + (f": {method}" if method else "")
    fig.suptitle(f"{head}\n{sub}")


def _positive(values: np.ndarray) -> np.ndarray:
    """``values`` with zeros (and negatives) masked as NaN, for log axes."""
    values = np.asarray(values, dtype=float).copy()
    values[~(values > 0)] = np.nan
    return values


# -- the figures -------------------------------------------------------------------------------
def _equal_box(ax3d, points: np.ndarray | None = None) -> None:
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


def _fig03(fig: Figure, data: _RunData) -> None:
    ax_pos, ax_rpy = fig.subplots(2, 1, sharex=True)
    _plot_components(ax_pos, data, data.ee_m, [f"$x_e$ ({n})" for n in AXIS_NAMES])
    if data.run.ee_desired_m is not None:
        for k in range(3):
            ax_pos.plot(data.physics.t, data.run.ee_desired_m[:, k], **REFERENCE)
    _panel(ax_pos, "a", "end-effector position $x_e$")
    ax_pos.set_ylabel("position [m]")
    _legend(ax_pos, data, "desired path", outside=True)

    _plot_components(ax_rpy, data, lambda tr: _ee_rpy_deg(data.robot, tr.q), list(RPY_NAMES))
    target = data.run.scenario.plan.get("ee_target_rpy_deg")
    if target is not None:
        final = _ee_rpy_deg(data.robot, data.physics.q)[-1]
        for k, value in enumerate(target):
            # the same attitude may be reached with rpy values 360 deg apart
            value = value + 360.0 * np.round((final[k] - value) / 360.0)
            ax_rpy.plot(
                data.physics.t[-1], value, marker="X", markersize=10, color=COLORS[k], linestyle="none"
            )
        ax_rpy.plot([], [], marker="X", markersize=10, color="0.3", linestyle="none", label="target attitude")
    _panel(ax_rpy, "b", r"end-effector attitude $\Psi_e$ (roll, pitch, yaw; pin.rpy)")
    ax_rpy.set_ylabel("angle [deg]")
    _time_axis(ax_rpy)
    _legend(ax_rpy, data, outside=True)


def _path_figure(fig: Figure, data: _RunData) -> None:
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
    _equal_box(ax3d, np.vstack(drawn))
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
                _positive(error),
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
                _positive(gap),
                color=COLORS[3],
                linestyle="-.",
                linewidth=1.6,
                label=f"physics - plan: max {np.nanmax(gap):.2e} m",
            )
    ax_err.set_title("(b) distance of the end-effector from the desired path", loc="left")
    ax_err.set_ylabel("distance [m] (log scale)")
    _time_axis(ax_err)
    ax_err.legend(loc="lower right")


def _joint_figure(fig: Figure, data: _RunData, joints, highlight, reference: bool) -> None:
    """Figs 5, 6, 7: joint angles and velocities vs time."""
    ax_q, ax_v = fig.subplots(2, 1, sharex=True)
    _plot_joints(ax_q, data, joints, data.angles_deg, highlight)
    _plot_joints(ax_v, data, joints, data.rates_deg, highlight)
    ref_label = None
    if reference and data.reference is not None:
        _plot_reference(ax_q, data, data.reference[0], data.passive)
        _plot_reference(ax_v, data, data.reference[1], data.passive)
        ref_label = "passive reference"
        _plot_targets(ax_q, data)
    _panel(ax_q, "a", "joint angles $\\theta$")
    ax_q.set_ylabel("angle [deg]")
    _panel(ax_v, "b", "joint velocities $\\dot\\theta$")
    ax_v.set_ylabel("velocity [deg/s]")
    _time_axis(ax_v)
    _legend(ax_q, data, ref_label, outside=True)
    _legend(ax_v, data, ref_label, outside=True)


def _fig05(fig: Figure, data: _RunData) -> None:
    joints = tuple(data.robot.joint_numbers)
    _joint_figure(fig, data, joints, data.passive, reference=False)


def _fig06(fig: Figure, data: _RunData) -> None:
    _joint_figure(fig, data, data.passive, data.passive, reference=True)


def _fig07(fig: Figure, data: _RunData) -> None:
    _joint_figure(fig, data, data.active, (), reference=False)


def _passive_angle_panel(ax, data: _RunData, letter: str) -> None:
    _plot_joints(ax, data, data.passive, data.angles_deg)
    ref_label = None
    if data.reference is not None:
        _plot_reference(ax, data, data.reference[0], data.passive)
        ref_label = "passive reference"
    _plot_targets(ax, data)
    _panel(ax, letter, "passive joint angle $\\theta_P$")
    ax.set_ylabel("angle [deg]")
    _legend(ax, data, ref_label, outside=True)


def _fig08(fig: Figure, data: _RunData) -> None:
    ax_pos, ax_p = fig.subplots(2, 1, sharex=True)
    _plot_components(ax_pos, data, data.ee_m, [f"$x_e$ ({n})" for n in AXIS_NAMES])
    if data.run.ee_desired_m is not None:
        for k in range(3):
            ax_pos.plot(data.physics.t, data.run.ee_desired_m[:, k], **REFERENCE)
    _panel(ax_pos, "a", "end-effector position $x_e$")
    ax_pos.set_ylabel("position [m]")
    _legend(ax_pos, data, "desired path", outside=True)
    _passive_angle_panel(ax_p, data, "b")
    _time_axis(ax_p)


def _fig10(fig: Figure, data: _RunData) -> None:
    ax_p, ax_b, ax_d = fig.subplots(3, 1, sharex=True)
    _passive_angle_panel(ax_p, data, "a")
    _plot_components(ax_b, data, lambda tr: _base_rpy_deg(tr.q), list(RPY_NAMES))
    _panel(ax_b, "b", "base attitude $\\Psi_0$ (roll, pitch, yaw; pin.rpy)")
    ax_b.set_ylabel("angle [deg]")
    _legend(ax_b, data, outside=True)
    for track in data.tracks:
        deflection = _deflection_deg(track.q)
        ax_d.semilogy(
            track.t,
            _positive(deflection),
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
    _panel(ax_d, "c", "base attitude deflection: rotation angle from the initial attitude")
    ax_d.set_ylabel("|deflection| [deg] (log)")
    _time_axis(ax_d)
    ax_d.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


def _closed_form(data: _RunData):
    """Closed-form theta_P, thetaddot_P [deg, deg/s^2] of e'' + kd e' + kp e = 0 (N, p)."""
    run = data.run
    kp, kd = run.summary["pd"]["kp"], run.summary["pd"]["kd"]
    t = data.physics.t
    q0 = data.physics.q[0, [data.robot.q_index(j) for j in data.passive]]
    v0 = data.physics.v[0, [data.robot.v_index(j) for j in data.passive]]
    targets = np.radians(run.scenario.pd["passive_target_deg"])
    angle, accel = [], []
    for target, theta0, rate0 in zip(targets, q0, v0, strict=True):
        e0, edot0 = target - theta0, -rate0
        # derivatives of a solution of a constant-coefficient linear ODE solve it too
        eddot0 = -kd * edot0 - kp * e0
        e3dot0 = -kd * eddot0 - kp * edot0
        angle.append(target - pd_error_closed_form(t, e0, edot0, kp, kd))
        accel.append(-pd_error_closed_form(t, eddot0, e3dot0, kp, kd))
    return np.degrees(np.array(angle).T), np.degrees(np.array(accel).T)


def _fig12(fig: Figure, data: _RunData) -> None:
    ax_q, ax_a, ax_e = fig.subplots(3, 1, sharex=True)
    t = data.physics.t
    pd_summary = data.run.summary["pd"]
    closed_angle, closed_accel = _closed_form(data)
    closed = {"linestyle": "--", "linewidth": 2.0, "color": "black"}
    closed_label = (
        f"closed form of $\\ddot e + K_D \\dot e + K_P e = 0$ ($K_P$ = {pd_summary['kp']:g}, "
        f"$K_D$ = {pd_summary['kd']:g})"
    )

    physics_angle = data.angles_deg(data.physics, data.passive)
    for k, joint in enumerate(data.passive):
        color = COLORS[k % len(COLORS)]
        ax_q.plot(t, physics_angle[:, k], color=color, **PHYSICS, label=f"{_joint_label(joint)}: physics")
        ax_q.plot(t, closed_angle[:, k], **closed, label=closed_label if k == 0 else None)
    _plot_targets(ax_q, data)
    band = pd_summary.get("settle_band_deg")
    for k, (ts, tc) in enumerate(
        zip(pd_summary["settling_time_s"], pd_summary["closed_form_settling_time_s"], strict=True)
    ):
        if ts is not None:
            ax_q.axvline(
                ts,
                color=COLORS[k % len(COLORS)],
                linestyle="-.",
                linewidth=1.3,
                label=f"settled (within {band:g} deg), physics: {ts:.2f} s",
            )
        if tc is not None:
            ax_q.axvline(
                tc, color="0.4", linestyle=":", linewidth=1.3, label=f"settled, closed form: {tc:.2f} s"
            )
    ax_q.axvline(
        28.1, color=COLORS[3], linestyle=(0, (1, 3)), linewidth=1.3, label="paper: settled at 28.1 s"
    )
    _panel(ax_q, "a", "passive joint angle $\\theta_P$")
    ax_q.set_ylabel("angle [deg]")
    ax_q.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)

    physics_accel = data.accels_deg(data.physics, data.passive)
    for k, joint in enumerate(data.passive):
        ax_a.plot(
            t,
            physics_accel[:, k],
            color=COLORS[k % len(COLORS)],
            **PHYSICS,
            label=f"{_joint_label(joint)}: physics",
        )
        ax_a.plot(t, closed_accel[:, k], **closed, label="closed form" if k == 0 else None)
    _panel(ax_a, "b", "passive joint acceleration $\\ddot\\theta_P$")
    ax_a.set_ylabel("acceleration [deg/s$^2$]")
    ax_a.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)

    for k, joint in enumerate(data.passive):
        deviation = physics_angle[:, k] - closed_angle[:, k]
        ax_e.plot(
            t,
            deviation,
            color=COLORS[k % len(COLORS)],
            **PHYSICS,
            label=f"{_joint_label(joint)}: max |dev| {np.abs(deviation).max():.2e} deg",
        )
    _panel(ax_e, "c", "physics minus closed form (where the controller's model and the physics part)")
    ax_e.set_ylabel("deviation [deg]")
    _time_axis(ax_e)
    ax_e.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


def _fig13(fig: Figure, data: _RunData) -> None:
    ax_q, ax_a, ax_tau = fig.subplots(3, 1, sharex=True)
    _plot_joints(ax_q, data, data.active, data.angles_deg)
    _panel(ax_q, "a", "active joint angles $\\theta_A$")
    ax_q.set_ylabel("angle [deg]")
    _plot_joints(ax_a, data, data.active, data.accels_deg)
    _panel(ax_a, "b", "active joint accelerations $\\ddot\\theta_A$")
    ax_a.set_ylabel("acceleration [deg/s$^2$]")
    torque_index = [data.robot.v_index(j) for j in data.active]
    tau = data.run.physics.tau[:, torque_index]
    for k, joint in enumerate(data.active):
        ax_tau.plot(
            data.physics.t, tau[:, k], color=COLORS[k % len(COLORS)], **PHYSICS, label=_joint_label(joint)
        )
    _panel(ax_tau, "c", "active joint torques $\\tau_A$")
    ax_tau.set_ylabel("torque [N m]")
    _time_axis(ax_tau)
    for ax in (ax_q, ax_a, ax_tau):
        _legend(ax, data, outside=True)


def _plan_momentum(data: _RunData) -> np.ndarray | None:
    if data.plan is None:
        return None
    return np.array([momentum_world(data.robot, q, v) for q, v in zip(data.plan.q, data.plan.v, strict=True)])


def _physics_check(fig: Figure, data: _RunData) -> None:
    ax_p, ax_l, ax_tau = fig.subplots(3, 1, sharex=True)
    mon = data.monitor
    momentum = {"physics": mon["momentum"], "plan": _plan_momentum(data)}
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
    _panel(ax_p, "a", "total linear momentum P, inertial frame")
    _panel(ax_l, "b", "total angular momentum L about the inertial origin")

    passive_tau = mon["passive_torque_Nm"]
    for k, joint in enumerate(data.passive):
        ax_tau.plot(
            data.physics.t,
            passive_tau[:, k],
            color=COLORS[k % len(COLORS)],
            **PHYSICS,
            label=f"{_joint_label(joint)}, physics: max {np.abs(passive_tau[:, k]).max():.1e} N m",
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
                label=f"{_joint_label(joint)}, torque the plan needs (rnea): "
                f"max {np.abs(needed[:, k]).max():.1e} N m",
            )
    _panel(ax_tau, "c", "passive joint torque $\\tau_P$ (zero for a free-swinging joint)")
    ax_tau.set_ylabel("torque [N m]")
    _time_axis(ax_tau)
    ax_tau.legend(loc="upper left", bbox_to_anchor=(1.01, 1.0), borderaxespad=0.0)


_BUILDERS: dict[str, Callable[[Figure, _RunData], None]] = {
    "fig03_ee_pose.png": _fig03,
    "fig04_ee_path.png": _path_figure,
    "fig05_joints.png": _fig05,
    "fig06_passive_joints.png": _fig06,
    "fig07_active_joints.png": _fig07,
    "fig08_ee_position_passive.png": _fig08,
    "fig09_ee_path.png": _path_figure,
    "fig10_passive_base_attitude.png": _fig10,
    "fig12_passive_pd.png": _fig12,
    "fig13_active_pd.png": _fig13,
    "physics_check.png": _physics_check,
}
_QUANTITY: dict[str, str] = {
    "fig03_ee_pose.png": "end-effector position and attitude vs time (trajectory tracking)",
    "fig04_ee_path.png": "actual vs desired end-effector path (trajectory tracking)",
    "fig05_joints.png": "joint angles and velocities vs time (trajectory tracking)",
    "fig06_passive_joints.png": "passive joint angles and velocities vs time (passive regulation)",
    "fig07_active_joints.png": "active joint angles and velocities vs time (passive regulation)",
    "fig08_ee_position_passive.png": "end-effector position and passive joint angle vs time (combination task)",
    "fig09_ee_path.png": "actual vs desired end-effector path (combination task)",
    "fig10_passive_base_attitude.png": "passive joint angle and base attitude vs time (base attitude held)",
    "fig12_passive_pd.png": "passive joint motion with the PD controller (eq 82)",
    "fig13_active_pd.png": "active joint angles, accelerations and torques with the PD controller",
    "physics_check.png": "Zero-torque physics: momentum and passive torque",
}
