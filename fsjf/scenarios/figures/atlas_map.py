"""The failure atlas as a PNG heat map: scenarios (rows) by failure sets (columns).

Each cell is coloured by its status (:data:`STATUS_COLORS`: met / missed / infeasible /
failed, with a legend) and labelled with the worst error / tolerance under the physics
(``%.2g``) of the task's targets (``-`` where one was not judged), over the planner used
and ``+limits`` where a joint limit was crossed too; the reason's kind for cells not run
(``rows``, ``reach``, ``no_plan``) or ``failed``.  The title names the robot and the planner.  Agg canvas only, the style of :mod:`fsjf.scenarios.figures.style`.
"""

from __future__ import annotations

import io

import matplotlib
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import ListedColormap
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from fsjf.scenarios.figures.style import DPI, STYLE

#: Colour of each status, in the atlas's order (met, missed, infeasible, failed).
STATUS_COLORS = {"met": "#4daf4a", "missed": "#ff7f00", "infeasible": "#bdbdbd", "failed": "#984ea3"}


def cell_label(record: dict) -> str:
    """The text printed in a cell (module docstring)."""
    if record["status"] == "failed":
        return "failed"
    if record["status"] == "infeasible" or (record.get("planner") is None and record["reason_kinds"]):
        return record["reason_kinds"][0]  # not run: rows, reach, no_plan
    ratio = record.get("worst_task_ratio", record["worst_ratio"])
    return "-" if ratio is None else f"{ratio:.2g}"


def tube_note(record: dict) -> str:
    """``"feasible at 3.2 cm"`` for a cell not met whose constrained OCP was feasible only in a
    tube wider than its path tolerance (``smallest_feasible_tube_m``), ``"no tube feasible"``
    where the search found none, ``"tube search cut by budget"`` where the wall-time budget
    stopped it first, ``"nearly feasible"`` where no tube was searched because CSQP's nearly
    feasible last iterate ran (``executed_plan``), else ``""``."""
    tube, tolerance = record.get("smallest_feasible_tube_m"), record.get("tube_tolerance_m")
    if record["status"] != "missed" or tolerance is None:
        return ""
    if record.get("executed_plan") == "csqp-nearly-feasible":
        return "nearly feasible"
    if tube is None:
        return "tube search cut by budget" if record.get("tube_search_stopped") else "no tube feasible"
    return f"feasible at {100.0 * tube:.2g} cm" if tube > tolerance else ""


def cell_note(record: dict) -> str:
    """The small line under the label: the planner used, ``+limits`` where a joint limit was
    crossed, and :func:`tube_note`."""
    crossed = "+limits" if record.get("limits_met") is False else ""
    return " ".join(x for x in (record.get("planner") or "", crossed, tube_note(record)) if x)


def status_grid(report: dict) -> tuple[np.ndarray, list[list[str]]]:
    """(rows, cols) status codes (index into :data:`STATUS_COLORS`, -1 where no cell) and labels."""
    codes = {s: k for k, s in enumerate(STATUS_COLORS)}
    sets = [tuple(s) for s in report["failure_sets"]]
    grid = np.full((len(report["scenarios"]), len(sets)), -1)
    labels = [[""] * len(sets) for _ in report["scenarios"]]
    for r in report["cells"]:
        i, j = report["scenarios"].index(r["scenario"]), sets.index(tuple(r["failure_set"]))
        grid[i, j] = codes[r["status"]]
        labels[i][j] = cell_label(r)
    return grid, labels


def atlas_figure(report: dict) -> bytes:
    """PNG bytes of the heat map of ``report`` (:func:`fsjf.scenarios.studies.atlas_report.atlas_report`)."""
    grid, labels = status_grid(report)
    rows, cols = grid.shape
    notes = [[""] * cols for _ in range(rows)]
    sets = [tuple(x) for x in report["failure_sets"]]
    for r in report["cells"]:
        notes[report["scenarios"].index(r["scenario"])][sets.index(tuple(r["failure_set"]))] = cell_note(r)
    with matplotlib.rc_context({**STYLE, "axes.grid": False}):
        fig = Figure(figsize=(max(8.0, 2.4 + 0.8 * cols), 2.0 + 0.6 * rows), dpi=DPI, layout="constrained")
        FigureCanvasAgg(fig)
        ax = fig.add_subplot()
        cmap = ListedColormap(["white", *STATUS_COLORS.values()])
        ax.imshow(grid + 1, cmap=cmap, vmin=0, vmax=len(STATUS_COLORS), aspect="auto")
        for i in range(rows):
            for j in range(cols):
                ax.text(j, i, labels[i][j], ha="center", va="center", fontsize=9)
                if notes[i][j]:
                    ax.text(j, i + 0.3, notes[i][j], ha="center", va="center", fontsize=7, color="#333333")
        ax.set_xticks(range(cols), [",".join(map(str, s)) for s in report["failure_sets"]])
        ax.set_yticks(range(rows), report["scenarios"])
        ax.set_xticks(np.arange(cols + 1) - 0.5, minor=True)
        ax.set_yticks(np.arange(rows + 1) - 0.5, minor=True)
        ax.grid(which="minor", color="white", linewidth=2)
        ax.tick_params(which="minor", length=0)
        ax.set_xlabel("failure set (free-swinging joints)")
        counts = ", ".join(f"{n} {s}" for s, n in report["counts"].items())
        fig.suptitle(
            f"Failure atlas: robot {report['robot']}, planner {report['planner']} ({counts})\n"
            "in each cell: the worst error / tolerance under the zero-torque physics, the planner used"
        )
        handles = [Patch(color=c, label=s) for s, c in STATUS_COLORS.items()]
        fig.legend(handles=handles, loc="outside lower center", ncols=len(handles))
        buffer = io.BytesIO()
        fig.savefig(buffer, format="png", dpi=DPI)
    return buffer.getvalue()


__all__ = ["STATUS_COLORS", "atlas_figure", "cell_label", "cell_note", "status_grid"]
