"""Plan figures: the 3D path view keeps equal axes and looks across the plane of the paths."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from fsjf.scenarios.figures.plan_figures import equal_box


def _axes3d():
    fig = Figure()
    FigureCanvasAgg(fig)
    return fig.add_subplot(projection="3d")


def test_equal_box_gives_equal_spans_and_views_along_the_normal():
    # a circle of radius 0.5 m in the plane z = 2 m, drawn with very unequal axis ranges
    s = np.linspace(0.0, 2.0 * np.pi, 50)
    points = np.column_stack([1.0 + 0.5 * np.cos(s), -3.0 + 0.5 * np.sin(s), np.full_like(s, 2.0)])
    ax = _axes3d()
    ax.plot(*points.T)
    ax.set_zlim3d(1.9, 2.1)
    equal_box(ax, points)
    spans = [np.ptp(lim) for lim in (ax.get_xlim3d(), ax.get_ylim3d(), ax.get_zlim3d())]
    assert spans == pytest.approx([spans[0]] * 3) and spans[0] >= 1.0
    assert np.mean(ax.get_zlim3d()) == pytest.approx(2.0)
    # normal +z: elevation 90 - 20 deg, clipped to 70; azimuth atan2(0, 0) + 30 deg
    assert ax.elev == pytest.approx(70.0) and ax.azim == pytest.approx(30.0)


def test_equal_box_keeps_the_view_of_a_straight_path():
    points = np.outer(np.linspace(0.0, 1.0, 10), [1.0, 2.0, 3.0])
    ax = _axes3d()
    ax.plot(*points.T)
    elev, azim = ax.elev, ax.azim
    equal_box(ax, points)
    assert (ax.elev, ax.azim) == (elev, azim)
