"""fsjf: free-floating space manipulators with free-swinging (zero-torque) joint failures.

Quick use::

    import fsjf
    robot = fsjf.load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100, 100, 100])
    part = fsjf.Partition.for_robot(robot, passive=[1])
    q = fsjf.make_configuration(robot, np.radians([-50, -170, 150, -60, 130, 170, 0]))

Layers, in the order the data flows (a layer imports only layers before it; the test
``tests/test_layers.py`` reads this list and enforces it):

1. ``errors``: the one exception hierarchy;
2. ``validation``, ``fileio``, ``robots``: what every layer uses (``robots``: the shipped
   robot files);
3. ``robot``: description, model, state conventions;
4. ``coupling``: partition, terms at a state, first and second order, indices;
5. ``analysis`` | ``motion``: global indices and sweeps | trajectories, planners, controllers;
6. ``sim``: the zero-torque simulator, results, physics replay;
7. ``scenarios``: the Section 5 tasks, their runner, figures and files;
8. ``viz``: the meshcat scene, live viewer, offline page, other figures;
9. ``cli``: the ``fsjf`` command.
"""

from __future__ import annotations

import importlib
import warnings

from fsjf.coupling.partition import Partition
from fsjf.errors import FsjfError
from fsjf.robot.model import Robot, load_robot
from fsjf.robot.state import PaperState, make_configuration, paper_from_pinocchio, pinocchio_from_paper

#: The layers of the package, lowest first (see the module docstring).  Entries of one
#: tuple are siblings: neither may import the other.
LAYERS = (
    ("errors",),
    ("validation", "fileio", "robots"),
    ("robot",),
    ("coupling",),
    ("analysis", "motion"),
    ("sim",),
    ("scenarios",),
    ("viz",),
    ("cli",),
)

#: Old flat module names kept for one release: ``fsjf.<old>`` -> the modules whose public
#: names it offered (a :class:`DeprecationWarning` says where they went).
_MOVED = {
    "dynamics": ("fsjf.coupling.second_order", "fsjf.coupling.terms", "fsjf.coupling.forms"),
    "kinematics": ("fsjf.coupling.first_order", "fsjf.coupling.terms", "fsjf.coupling.conservation"),
}


def __getattr__(name: str):
    if name in _MOVED:
        targets = _MOVED[name]
        warnings.warn(
            f"fsjf.{name} moved to {', '.join(targets)}; the alias goes in the next release",
            DeprecationWarning,
            stacklevel=2,
        )
        return _namespace(name, targets)
    raise AttributeError(f"module 'fsjf' has no attribute {name!r}")


def _namespace(name: str, targets: tuple[str, ...]):
    import types

    namespace = types.ModuleType(f"fsjf.{name}", f"Deprecated alias of {', '.join(targets)}.")
    for target in reversed(targets):  # the first target wins on a shared name
        module = importlib.import_module(target)
        for attr in dir(module):
            if not attr.startswith("__"):
                setattr(namespace, attr, getattr(module, attr))
    return namespace


__all__ = [
    "FsjfError",
    "LAYERS",
    "PaperState",
    "Partition",
    "Robot",
    "load_robot",
    "make_configuration",
    "paper_from_pinocchio",
    "pinocchio_from_paper",
]
__version__ = "0.1.0"
