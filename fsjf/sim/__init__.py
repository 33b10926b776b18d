"""Simulation under the zero-torque physics: the torque- and motion-driven simulator, its
setup and monitors (conservation, torques, joint limits), sample-and-hold control, results and
their file format, the physics replay of plans, the execution of optimal-control plans with
feedback, and runs whose joints switch mode (active, free, locked) at events.
"""

import importlib
import importlib.util

#: Public name -> the module that defines it, imported on first use (so that ``import fsjf.sim``
#: imports none of them; every name of ``__all__`` resolves, and ``dir()`` lists it).
_LAZY = {
    name: module
    for module, names in {
        "fsjf.sim.event_result": ("EventResult", "ModeChange"),
        "fsjf.sim.events": ("simulate_with_events",),
        "fsjf.sim.joint_modes": ("JOINT_MODES", "ModeEvent", "ModeSchedule"),
        "fsjf.sim.limit_monitor": ("LimitReport", "LimitViolation", "monitor_limits"),
        "fsjf.sim.monitors": ("monitor",),
        "fsjf.sim.ocp_execution": ("execute_ocp",),
        "fsjf.sim.replay": ("ReplayReport", "replay_plan"),
        "fsjf.sim.results": ("SimulationResult", "load_result", "save_result"),
        "fsjf.sim.sampled": ("simulate_sampled",),
        "fsjf.sim.simulate": ("simulate_motion", "simulate_torque"),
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
    "EventResult",
    "JOINT_MODES",
    "LimitReport",
    "LimitViolation",
    "execute_ocp",
    "load_result",
    "ModeChange",
    "ModeEvent",
    "ModeSchedule",
    "monitor",
    "monitor_limits",
    "replay_plan",
    "ReplayReport",
    "save_result",
    "simulate_motion",
    "simulate_sampled",
    "simulate_torque",
    "simulate_with_events",
    "SimulationResult",
]
