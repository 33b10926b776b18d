"""Analysis over the state space: sampling domains and samplers, executors, global
indices (eq 79) and their report, sweeps (mass, active-joint selection), and the
reproduction of the paper's Tables 3 and 4.
"""

from fsjf.analysis.domain import SamplingDomain, unit_samples
from fsjf.analysis.executors import run_tasks
from fsjf.analysis.global_report import GlobalReport
from fsjf.analysis.reproduction import reproduce_table
from fsjf.analysis.sampling import global_indices
from fsjf.analysis.sweeps import MassSweep, mass_sweep, select_active

__all__ = [
    "global_indices",
    "GlobalReport",
    "mass_sweep",
    "MassSweep",
    "reproduce_table",
    "run_tasks",
    "SamplingDomain",
    "select_active",
    "unit_samples",
]
