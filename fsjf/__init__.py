"""fsjf: free-floating space manipulators with free-swinging (zero-torque) joint failures.

Quick use::

    import fsjf
    robot = fsjf.load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100, 100, 100])
    part = fsjf.Partition.for_robot(robot, passive=[1])
    q = fsjf.make_configuration(robot, np.radians([-50, -170, 150, -60, 130, 170, 0]))
"""

from fsjf import dynamics, kinematics
from fsjf.errors import FsjfError
from fsjf.model import Robot, load_robot
from fsjf.partition import Partition
from fsjf.state import PaperState, make_configuration, paper_from_pinocchio, pinocchio_from_paper

__all__ = [
    "FsjfError",
    "dynamics",
    "kinematics",
    "PaperState",
    "Partition",
    "Robot",
    "load_robot",
    "make_configuration",
    "paper_from_pinocchio",
    "pinocchio_from_paper",
]
__version__ = "0.1.0"
