"""Drawing helpers of the scenario figures: line styles, labels, legends, log-axis masking."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from fsjf.scenarios.figures import drawing
from fsjf.scenarios.figures.data import RunData


def _axes():
    fig = Figure()
    FigureCanvasAgg(fig)
    return fig.add_subplot()


def test_positive_masks_what_a_log_axis_cannot_show():
    values = np.array([1e-3, 0.0, -2.0, 5.0])
    out = drawing.positive(values)
    assert np.array_equal(out[[0, 3]], values[[0, 3]]) and np.isnan(out[[1, 2]]).all()
    assert values[1] == 0.0  # the input is not modified


def test_joints_are_labelled_with_the_paper_numbers(closed_loop_run):
    assert drawing.joint_label(3) == "joint 3" and drawing.joint_label(1, passive=True) == "joint 1 (passive)"
    data = RunData(closed_loop_run)
    ax = _axes()
    drawing.plot_joints(ax, data, (1, 2, 3), data.positions, highlight=(1,))
    lines = ax.get_lines()
    assert [line.get_label() for line in lines] == ["joint 1 (passive)", "joint 2", "joint 3"]
    assert [line.get_linewidth() for line in lines] == [3.2, 1.6, 1.6]  # the passive joint stands out
    assert all(line.get_linestyle() == drawing.PHYSICS["linestyle"] for line in lines)
    assert [line.get_color() for line in lines] == list(drawing.COLORS[:3])
    assert np.array_equal(lines[1].get_ydata(), np.degrees(closed_loop_run.physics.q[:, 8]))
    drawing.add_legend(ax, data, "reference", outside=True)
    texts = [text.get_text() for text in ax.get_legend().get_texts()]
    assert texts[:3] == ["joint 1 (passive)", "joint 2", "joint 3"] and texts[-1] == "reference"
    drawing.panel_title(ax, "b", "angles")
    assert ax.get_title(loc="left") == "(b) angles"


def test_limits_are_drawn_near_the_data_only(closed_loop_run):
    from types import SimpleNamespace

    from fsjf.robot.limits import JointLimits

    data = RunData(closed_loop_run)
    ax = _axes()
    drawing.plot_joints(ax, data, (2, 3), data.positions)
    drawing.plot_limits(ax, data, (2, 3), "position")  # SSRMS: the paper's [-180, 180] deg
    limit_lines = ax.get_lines()[2:]
    assert sorted(line.get_ydata()[0] for line in limit_lines) == [-180.0, -180.0, 180.0, 180.0]
    assert [line.get_color() for line in limit_lines] == [drawing.COLORS[0]] * 2 + [drawing.COLORS[1]] * 2
    drawing.plot_limits(ax, data, (2, 3), "effort")  # unbounded: nothing drawn
    assert len(ax.get_lines()) == 6
    # a limit far from the data is left out; a near one is drawn
    limits = JointLimits.create((1,), ("j",), ("revolute",), [-np.pi], [0.01], [1.0], [0.3])
    fake = SimpleNamespace(
        robot=SimpleNamespace(limits=limits, joint_numbers=(1,), joint_types=("revolute",))
    )
    ax = _axes()
    ax.plot([0.0, 1.0], [0.0, 1.0])
    drawing.plot_limits(ax, fake, (1,), "position")
    assert [line.get_ydata()[0] for line in ax.get_lines()[1:]] == [np.degrees(0.01)]
    drawing.plot_limits(ax, fake, (1,), "effort")
    assert [line.get_ydata()[0] for line in ax.get_lines()[2:]] == [-0.3, 0.3]
