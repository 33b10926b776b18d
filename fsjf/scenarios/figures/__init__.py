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
joint-mode events         ``events_joints.png``, ``events_momentum_energy.png`` (instead)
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

Modules: :mod:`~fsjf.scenarios.figures.data` (the numbers of a run, in the figures' units),
:mod:`~fsjf.scenarios.figures.drawing` (style, line styles, drawing helpers),
:mod:`~fsjf.scenarios.figures.plan_figures` (Figs 3-10), :mod:`~fsjf.scenarios.figures.pd_figures`
(Figs 12-13) and :mod:`~fsjf.scenarios.figures.physics_check`; this module names the files
and renders them.
"""

from __future__ import annotations

import io
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING

import matplotlib
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from fsjf.fileio import atomic_write_bytes
from fsjf.scenarios.figures.data import RunData
from fsjf.scenarios.figures.drawing import DPI, STYLE, figure_title
from fsjf.scenarios.figures.event_figures import events_joints, events_momentum_energy
from fsjf.scenarios.figures.pd_figures import fig12, fig13
from fsjf.scenarios.figures.physics_check import physics_check
from fsjf.scenarios.figures.plan_figures import fig03, fig05, fig06, fig07, fig08, fig10, path_figure

if TYPE_CHECKING:
    from fsjf.scenarios.runner import ScenarioRun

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
    "events_joints.png": (None, (11.0, 6.0)),
    "events_momentum_energy.png": (None, (11.0, 9.0)),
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
#: The figures of a run with joint-mode events (instead of the task's paper figures).
EVENT_FIGURES = ("events_joints.png", "events_momentum_energy.png")


def figure_names(run: ScenarioRun) -> list[str]:
    """File names :func:`scenario_figures` writes for ``run`` (in that order)."""
    scenario = run.scenario
    if "events" in run.summary:  # a run with joint-mode events (fsjf.scenarios.events.event_task)
        return [*EVENT_FIGURES, CHECK_FIGURE]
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
    data = RunData(run)
    written = []
    for name in figure_names(run):
        number, size = FIGURES[name]
        with matplotlib.rc_context(STYLE):
            fig = Figure(figsize=size, dpi=DPI, layout="constrained")
            FigureCanvasAgg(fig)
            _BUILDERS[name](fig, data)
            figure_title(fig, data, number, _QUANTITY[name])
            buffer = io.BytesIO()
            fig.savefig(buffer, format="png", dpi=DPI)
        written.append(atomic_write_bytes(out / name, buffer.getvalue()))
    return written


_BUILDERS: dict[str, Callable[[Figure, RunData], None]] = {
    "events_joints.png": events_joints,
    "events_momentum_energy.png": events_momentum_energy,
    "fig03_ee_pose.png": fig03,
    "fig04_ee_path.png": path_figure,
    "fig05_joints.png": fig05,
    "fig06_passive_joints.png": fig06,
    "fig07_active_joints.png": fig07,
    "fig08_ee_position_passive.png": fig08,
    "fig09_ee_path.png": path_figure,
    "fig10_passive_base_attitude.png": fig10,
    "fig12_passive_pd.png": fig12,
    "fig13_active_pd.png": fig13,
    "physics_check.png": physics_check,
}
_QUANTITY: dict[str, str] = {
    "events_joints.png": "joint angles with the joint-mode events",
    "events_momentum_energy.png": "momentum and kinetic energy across the joint-mode events",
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


__all__ = [
    "CHECK_FIGURE",
    "DPI",
    "FIGURES",
    "STYLE",
    "TASK_FIGURES",
    "figure_names",
    "figure_size_px",
    "scenario_figures",
]
