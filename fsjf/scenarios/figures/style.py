"""Style constants of every scenario figure: resolution, fonts, line styles and colours.

The first-order PLAN is dashed, the PHYSICS (the zero-torque simulation) is solid,
references and desired paths are dotted black; one colour per component.
"""

from __future__ import annotations

import matplotlib

#: Resolution of every figure [dots per inch]; sizes are in inches.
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
