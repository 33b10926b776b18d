"""Simulation under the zero-torque physics: the torque- and motion-driven simulator, its
setup and monitors, sample-and-hold control, results and their file format, the physics
replay of plans, and the execution of optimal-control plans with feedback.
"""

from fsjf.sim.monitors import monitor
from fsjf.sim.ocp_execution import execute_ocp
from fsjf.sim.replay import ReplayReport, replay_plan
from fsjf.sim.results import SimulationResult, load_result, save_result
from fsjf.sim.sampled import simulate_sampled
from fsjf.sim.simulate import simulate_motion, simulate_torque

__all__ = [
    "execute_ocp",
    "load_result",
    "monitor",
    "replay_plan",
    "ReplayReport",
    "save_result",
    "simulate_motion",
    "simulate_sampled",
    "simulate_torque",
    "SimulationResult",
]
