"""Simulation under the zero-torque physics: the torque- and motion-driven simulator, its
setup and monitors (conservation, torques, joint limits), sample-and-hold control, results and
their file format, the physics replay of plans, the execution of optimal-control plans with
feedback, and runs whose joints switch mode (active, free, locked) at events.
"""

from fsjf.sim.event_result import EventResult, ModeChange
from fsjf.sim.events import simulate_with_events
from fsjf.sim.joint_modes import JOINT_MODES, ModeEvent, ModeSchedule
from fsjf.sim.limit_monitor import LimitReport, LimitViolation, monitor_limits
from fsjf.sim.monitors import monitor
from fsjf.sim.ocp_execution import execute_ocp
from fsjf.sim.replay import ReplayReport, replay_plan
from fsjf.sim.results import SimulationResult, load_result, save_result
from fsjf.sim.sampled import simulate_sampled
from fsjf.sim.simulate import simulate_motion, simulate_torque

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
