"""Motion: trajectories, first-order planners (eqs 34, 40-44), second-order control of
the passive joints (eq 82), the optimal-control planners (Crocoddyl FDDP; hard constraints by mim-solvers CSQP) and reachability.
"""

from fsjf.lazy_exports import exports_by_module, lazy_attributes

#: Public name -> the module that defines it, imported on first use (so that ``import fsjf.motion``
#: imports none of them; every name of ``__all__`` resolves, and ``dir()`` lists it).
_LAZY = exports_by_module(
    {
        "fsjf.motion.first_order_planner": ("Plan", "plan_first_order"),
        "fsjf.motion.ocp": ("OcpPlan", "OcpStatus", "OcpTask", "OcpWeights", "plan_ocp"),
        "fsjf.motion.ocp_constrained": ("CsqpOptions", "CsqpStatus", "plan_ocp_constrained"),
        "fsjf.motion.ocp_gains": ("riccati_gains",),
        "fsjf.motion.ocp_two_stage": ("TwoStagePlan", "plan_two_stage"),
        "fsjf.motion.ocp_fine": ("FinePlan", "plan_fine", "resample_plan"),
        "fsjf.motion.passive_spin": (
            "SpinAxis",
            "TurnBound",
            "conserved_spin_axis",
            "orientation_tube_turn_bound",
        ),
        "fsjf.motion.ocp_constraints": ("HardConstraints",),
        "fsjf.motion.ocp_homotopy": ("HomotopyStart", "passive_homotopy"),
        "fsjf.motion.passive_pd": ("PassivePD", "pd_error_closed_form", "settling_time"),
        "fsjf.motion.reachability": ("ReachabilityReport", "check_ee_reachability", "reach_bound"),
        "fsjf.motion.trajectories": (
            "ArcPath",
            "GeodesicOrientation",
            "LinePath",
            "QuarticSpeedProfile",
            "QuinticProfile",
            "Trajectory",
        ),
    }
)


__getattr__, __dir__ = lazy_attributes(__name__, globals(), _LAZY)


#: Every name of the table above.
__all__ = sorted(_LAZY)
