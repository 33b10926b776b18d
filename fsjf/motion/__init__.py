"""Motion: trajectories, first-order planners (eqs 34, 40-44), second-order control of
the passive joints (eq 82), the optimal-control planners (Crocoddyl FDDP; hard constraints by mim-solvers CSQP) and reachability.
"""

import importlib
import importlib.util

#: Public name -> the module that defines it, imported on first use (so that ``import fsjf.motion``
#: imports none of them; every name of ``__all__`` resolves, and ``dir()`` lists it).
_LAZY = {
    name: module
    for module, names in {
        "fsjf.motion.first_order_planner": ("Plan", "plan_first_order"),
        "fsjf.motion.ocp": ("OcpPlan", "OcpStatus", "OcpTask", "OcpWeights", "plan_ocp"),
        "fsjf.motion.ocp_constrained": (
            "CsqpOptions",
            "CsqpStatus",
            "TwoStagePlan",
            "plan_ocp_constrained",
            "plan_two_stage",
        ),
        "fsjf.motion.ocp_constraints": ("HardConstraints",),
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
    }.items()
    for name in names
}


def __getattr__(name: str):
    if name in _LAZY:
        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value  # later look-ups are plain attribute reads
        return value
    if not name.startswith("_") and importlib.util.find_spec(f"{__name__}.{name}") is not None:
        return importlib.import_module(f"{__name__}.{name}")  # a submodule, as an eager import left it
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))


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
