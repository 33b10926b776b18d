"""Simulation under the zero-torque physics: the torque- and motion-driven simulator, its
setup and monitors, results and their file format, and the physics replay of plans.
"""

from fsjf.sim.monitors import monitor
from fsjf.sim.replay import ReplayReport, replay_plan
from fsjf.sim.results import SimulationResult, load_result, save_result
from fsjf.sim.simulate import simulate_motion, simulate_torque

__all__ = [
    "load_result",
    "monitor",
    "replay_plan",
    "ReplayReport",
    "save_result",
    "simulate_motion",
    "simulate_torque",
    "SimulationResult",
]
