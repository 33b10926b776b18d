"""Simulation under the zero-torque physics: the torque- and motion-driven simulator, its
setup and monitors (conservation, torques, joint limits), results and their file format, and the physics replay of plans.
"""

from fsjf.sim.limit_monitor import LimitReport, LimitViolation, monitor_limits
from fsjf.sim.monitors import monitor
from fsjf.sim.replay import ReplayReport, replay_plan
from fsjf.sim.results import SimulationResult, load_result, save_result
from fsjf.sim.simulate import simulate_motion, simulate_torque

__all__ = [
    "LimitReport",
    "LimitViolation",
    "load_result",
    "monitor",
    "monitor_limits",
    "replay_plan",
    "ReplayReport",
    "save_result",
    "simulate_motion",
    "simulate_torque",
    "SimulationResult",
]
