"""Motion: trajectories, first-order planners (eqs 34, 40-44) and second-order control of
the passive joints (eq 82).
"""

from fsjf.motion.first_order_planner import Plan, plan_first_order
from fsjf.motion.passive_pd import PassivePD, pd_error_closed_form, settling_time
from fsjf.motion.trajectories import (
    ArcPath,
    GeodesicOrientation,
    LinePath,
    QuarticSpeedProfile,
    QuinticProfile,
    Trajectory,
)

__all__ = [
    "ArcPath",
    "GeodesicOrientation",
    "LinePath",
    "PassivePD",
    "pd_error_closed_form",
    "Plan",
    "plan_first_order",
    "QuarticSpeedProfile",
    "QuinticProfile",
    "settling_time",
    "Trajectory",
]
