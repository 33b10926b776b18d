"""fsjf: free-floating space manipulators with free-swinging (zero-torque) joint failures.

Quick use (every task-level function and type is here, ``fsjf.<name>``; see ``__all__``)::

    import fsjf
    robot = fsjf.load_robot("ssrms", base="paper-light")        # 100 kg, diag(100) kg m^2
    part = fsjf.Partition.for_robot(robot, passive=[4])
    q = fsjf.make_configuration(robot, joint_angles_deg=[-50, -170, 150, -60, 130, 170, 0])
    fsjf.local_indices(robot, part, q)["w_pA"]

Conventions at every edge: a robot is a :class:`Robot`, a catalogue name
(:func:`known_robots`) or a URDF path; a scenario is a :class:`Scenario`, a name
(:func:`known_scenarios`) or a ``.toml`` path; joints are numbered 1..n (per-joint inputs may
be ``{joint number: value}`` mappings); SI units and radians, degrees only in ``_deg`` names;
every error is an :class:`FsjfError` naming the argument.  The submodules below are the
implementation: their names may move; the names here stay.

Layers, in the order the data flows (a layer imports only layers before it; the test
``tests/test_layers.py`` reads this list and enforces it):

1. ``errors``: the one exception hierarchy;
2. ``validation``, ``fileio``, ``interrupts``, ``lazy_exports``, ``robots``: what every
   layer uses (``lazy_exports``: the packages' lazy names; ``robots``: the shipped robot files);
3. ``robot``: description, model, state conventions;
4. ``coupling``: partition, terms at a state, first and second order, indices;
5. ``analysis`` | ``motion`` | ``diagnosis`` | ``identify``: global indices and sweeps |
   trajectories, planners, controllers | fault detection and isolation from telemetry (the
   momentum residual) | inertial parameters (a payload) from the momentum regressor;
6. ``sim``: the zero-torque simulator, results, physics replay;
7. ``scenarios``: the Section 5 tasks, their runner, figures and files;
8. ``viz``: the meshcat scene, live viewer, offline page, other figures;
9. ``cli``: the ``fsjf`` command.
"""

from __future__ import annotations

import importlib
import warnings

from fsjf.errors import (
    FrameNotFoundError,
    FsjfError,
    IncompleteBaseError,
    InvalidArgumentError,
    InvalidInertiaError,
    InvalidMassError,
    JointNumberError,
    NoDenseOutputError,
    NoExactFirstOrderRelation,
    NonFiniteError,
    PartitionError,
    ResultFileError,
    RobotFileError,
    ScenarioError,
    ShapeError,
    TimeSpanError,
    UnknownScenarioError,
    ViewerError,
)
from fsjf.lazy_exports import lazy_attributes

#: The layers of the package, lowest first (see the module docstring).  Entries of one
#: tuple are siblings: neither may import the other.
LAYERS = (
    ("errors",),
    ("validation", "fileio", "interrupts", "lazy_exports", "robots"),
    ("robot",),
    ("coupling",),
    ("analysis", "motion", "diagnosis", "identify"),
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


#: Front-door names imported on first use (so that ``import fsjf`` imports neither Pinocchio
#: nor numpy, and the ``fsjf`` command starts fast): name -> module.  Only the errors are eager.
_LAZY = {
    "BASE_PRESETS": "fsjf.robot.base",
    "known_robots": "fsjf.robot.catalog",
    "Robot": "fsjf.robot.model",
    "load_robot": "fsjf.robot.model",
    "PaperState": "fsjf.robot.state",
    "make_configuration": "fsjf.robot.state",
    "paper_from_pinocchio": "fsjf.robot.state",
    "pinocchio_from_paper": "fsjf.robot.state",
    "Partition": "fsjf.coupling.partition",
    "as_robot": "fsjf.robot.resolve",
    "RobotSpec": "fsjf.robot.robot_spec",
    "first_order_coupling": "fsjf.coupling.first_order",
    "FirstOrderCoupling": "fsjf.coupling.first_order",
    "second_order_coupling": "fsjf.coupling.second_order",
    "SecondOrderCoupling": "fsjf.coupling.second_order",
    "momentum_conservation": "fsjf.coupling.conservation",
    "ConservationCheck": "fsjf.coupling.conservation",
    "local_indices": "fsjf.coupling.indices",
    "LocalIndices": "fsjf.coupling.indices",
    "global_indices": "fsjf.analysis.sampling",
    "GlobalReport": "fsjf.analysis.global_report",
    "simulate_torque": "fsjf.sim.simulate",
    "simulate_motion": "fsjf.sim.simulate",
    "SimulationResult": "fsjf.sim.results",
    "load_result": "fsjf.sim.results",
    "save_result": "fsjf.sim.results",
    "monitor": "fsjf.sim.monitors",
    "ModeEvent": "fsjf.sim.joint_modes",
    "ModeSchedule": "fsjf.sim.joint_modes",
    "simulate_with_events": "fsjf.sim.events",
    "EventResult": "fsjf.sim.event_result",
    "momentum_residual": "fsjf.diagnosis.observer",
    "diagnose_record": "fsjf.diagnosis.record",
    "RecordSettings": "fsjf.diagnosis.record",
    "DiagnosisReport": "fsjf.diagnosis.report",
    "stacked_regressor": "fsjf.identify.regressor",
    "with_parameters": "fsjf.identify.regressor",
    "identifiable_parameters": "fsjf.identify.base_parameters",
    "estimate_parameters": "fsjf.identify.estimate",
    "payload_from_estimate": "fsjf.identify.estimate",
    "ParameterEstimate": "fsjf.identify.estimate",
    "PayloadEstimate": "fsjf.identify.estimate",
    "estimate_combinations": "fsjf.identify.combinations",
    "Excitation": "fsjf.identify.excitation",
    "ExcitationTracker": "fsjf.identify.excitation",
    "identify_run": "fsjf.scenarios.studies.identification",
    "IdentificationSettings": "fsjf.scenarios.studies.identification",
    "ModeChange": "fsjf.sim.event_result",
    "Scenario": "fsjf.scenarios.spec",
    "load_scenario": "fsjf.scenarios.spec",
    "known_scenarios": "fsjf.scenarios.spec",
    "run_scenario": "fsjf.scenarios.runner",
    "ScenarioRun": "fsjf.scenarios.runner",
    "write_outputs": "fsjf.scenarios.outputs",
    "write_replay_html": "fsjf.viz.page",
    "robot_for_result": "fsjf.viz.replay_data",
}


_lazy_getattr, __dir__ = lazy_attributes("fsjf", globals(), _LAZY)


def __getattr__(name: str):
    if name in _MOVED:
        targets = _MOVED[name]
        warnings.warn(
            f"fsjf.{name} moved to {', '.join(targets)}; the alias goes in the next release",
            DeprecationWarning,
            stacklevel=2,
        )
        return _namespace(name, targets)
    return _lazy_getattr(name)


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
    # robots, states, partitions, coupling, indices, simulation, results, scenarios, replay
    "BASE_PRESETS",
    "LAYERS",
    "PaperState",
    "Partition",
    "Robot",
    "known_robots",
    "load_robot",
    "make_configuration",
    "paper_from_pinocchio",
    "pinocchio_from_paper",
    "ConservationCheck",
    "FirstOrderCoupling",
    "GlobalReport",
    "LocalIndices",
    "RobotSpec",
    "Scenario",
    "ScenarioRun",
    "SecondOrderCoupling",
    "SimulationResult",
    "EventResult",
    "ModeChange",
    "ModeEvent",
    "ModeSchedule",
    "as_robot",
    "first_order_coupling",
    "global_indices",
    "known_scenarios",
    "load_result",
    "load_scenario",
    "local_indices",
    "momentum_conservation",
    "monitor",
    "robot_for_result",
    "run_scenario",
    "save_result",
    "second_order_coupling",
    "simulate_motion",
    "simulate_torque",
    "simulate_with_events",
    "write_outputs",
    "write_replay_html",
    # fault detection and isolation
    "DiagnosisReport",
    "RecordSettings",
    "diagnose_record",
    "momentum_residual",
    # identification from momentum
    "estimate_combinations",
    "estimate_parameters",
    "Excitation",
    "ExcitationTracker",
    "identifiable_parameters",
    "IdentificationSettings",
    "identify_run",
    "ParameterEstimate",
    "payload_from_estimate",
    "PayloadEstimate",
    "stacked_regressor",
    "with_parameters",
    # errors
    "FrameNotFoundError",
    "FsjfError",
    "IncompleteBaseError",
    "InvalidArgumentError",
    "InvalidInertiaError",
    "InvalidMassError",
    "JointNumberError",
    "NoDenseOutputError",
    "NoExactFirstOrderRelation",
    "NonFiniteError",
    "PartitionError",
    "ResultFileError",
    "RobotFileError",
    "ScenarioError",
    "ShapeError",
    "TimeSpanError",
    "UnknownScenarioError",
    "ViewerError",
]
__version__ = "0.1.0"
