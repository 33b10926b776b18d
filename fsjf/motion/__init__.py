"""Motion: trajectories, first-order planners (eqs 34, 40-44), second-order control of
the passive joints (eq 82), the optimal-control planners (Crocoddyl FDDP; hard constraints by mim-solvers CSQP) and reachability.
"""

from fsjf.motion.first_order_planner import Plan, plan_first_order
from fsjf.motion.ocp import OcpPlan, OcpStatus, OcpTask, OcpWeights, plan_ocp
from fsjf.motion.ocp_constrained import (
    CsqpOptions,
    CsqpStatus,
    TwoStagePlan,
    plan_ocp_constrained,
    plan_two_stage,
)
from fsjf.motion.ocp_constraints import HardConstraints
from fsjf.motion.passive_pd import PassivePD, pd_error_closed_form, settling_time
from fsjf.motion.reachability import ReachabilityReport, check_ee_reachability, reach_bound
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
    "check_ee_reachability",
    "CsqpOptions",
    "CsqpStatus",
    "GeodesicOrientation",
    "HardConstraints",
    "LinePath",
    "OcpPlan",
    "OcpStatus",
    "OcpTask",
    "OcpWeights",
    "PassivePD",
    "pd_error_closed_form",
    "Plan",
    "plan_first_order",
    "plan_ocp",
    "plan_ocp_constrained",
    "plan_two_stage",
    "QuarticSpeedProfile",
    "QuinticProfile",
    "reach_bound",
    "ReachabilityReport",
    "settling_time",
    "Trajectory",
    "TwoStagePlan",
]
