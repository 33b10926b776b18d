"""Simulation under the zero-torque physics: the torque- and motion-driven simulator, its
setup and monitors (conservation, torques, joint limits), sample-and-hold control, results and
their file format, the physics replay of plans, the execution of optimal-control plans with
feedback, runs whose joints switch mode (active, free, locked) at events, and the only motion
that tracks a task without redundancy exactly.
"""

from fsjf.lazy_exports import exports_by_module, lazy_attributes

#: Public name -> the module that defines it, imported on first use (so that ``import fsjf.sim``
#: imports none of them; every name of ``__all__`` resolves, and ``dir()`` lists it).
_LAZY = exports_by_module(
    {
        "fsjf.sim.event_result": ("EventResult", "ModeChange"),
        "fsjf.sim.exact_tracking": ("ExactTracking", "exact_tracking_motion", "structural_rank_loss"),
        "fsjf.sim.events": ("simulate_with_events",),
        "fsjf.sim.joint_modes": ("JOINT_MODES", "ModeEvent", "ModeSchedule"),
        "fsjf.sim.limit_monitor": ("LimitReport", "LimitViolation", "monitor_limits"),
        "fsjf.sim.monitors": ("monitor",),
        "fsjf.sim.ocp_execution": ("execute_ocp",),
        "fsjf.sim.replay": ("ReplayReport", "replay_plan"),
        "fsjf.sim.results": ("SimulationResult", "load_result", "save_result"),
        "fsjf.sim.sampled": ("simulate_sampled",),
        "fsjf.sim.simulate": ("simulate_motion", "simulate_torque"),
    }
)


__getattr__, __dir__ = lazy_attributes(__name__, globals(), _LAZY)


#: Every name of the table above.
__all__ = sorted(_LAZY)
