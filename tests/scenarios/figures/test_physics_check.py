"""The physics check figure draws the monitors' momentum and passive torque, and their drifts."""

from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from fsjf.scenarios.figures.data import RunData
from fsjf.scenarios.figures.physics_check import physics_check, plan_momentum
from fsjf.sim.monitors import monitor


def test_lines_are_the_monitored_momentum_and_passive_torque(closed_loop_run):
    data = RunData(closed_loop_run)
    assert plan_momentum(data) is None  # no plan in a closed-loop run
    fig = Figure()
    FigureCanvasAgg(fig)
    physics_check(fig, data)
    ax_p, ax_l, ax_tau = fig.axes
    mon = monitor(closed_loop_run.robot, closed_loop_run.physics)
    for ax, part in ((ax_p, slice(0, 3)), (ax_l, slice(3, 6))):
        drawn = np.column_stack([line.get_ydata() for line in ax.get_lines()])
        assert np.array_equal(drawn, mon["momentum"][:, part])
        drift = np.abs(mon["momentum"][:, part] - mon["momentum"][:1, part]).max()
        assert f"drift {drift:.1e}" in ax.get_legend().get_texts()[-1].get_text()
    (torque,) = ax_tau.get_lines()
    assert np.array_equal(torque.get_ydata(), mon["passive_torque_Nm"][:, 0])
    assert torque.get_label().startswith("joint 1, physics")
