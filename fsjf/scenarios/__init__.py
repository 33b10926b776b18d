"""Scenarios: the paper's Section 5 tasks as TOML data, their loader, runner, figures and files.

- :mod:`~fsjf.scenarios.spec` (tables in :mod:`~fsjf.scenarios.spec_tables`): the schema
  and loader (:func:`load_scenario`);
- :mod:`~fsjf.scenarios.runner`: plan or control, physics, summary (:func:`run_scenario`);
- :mod:`~fsjf.scenarios.planners`: each planner's branch (``exact``/``paper``, ``ocp``,
  ``task-pd``) and ``auto``'s choice;
- :mod:`~fsjf.scenarios.events`: failures during a task, and recovery;
- :mod:`~fsjf.scenarios.targets` and :mod:`~fsjf.scenarios.limit_targets`: every target
  judged under the physics (``task``, ``task_met``), joint limits included;
- :mod:`~fsjf.scenarios.studies`: the failure atlas and the robustness Monte Carlo;
- :mod:`~fsjf.scenarios.figures`: the figures in the style of the paper's;
- :mod:`~fsjf.scenarios.outputs`: the files of a run (:func:`write_outputs`).
"""

import importlib
import importlib.util

#: Public name -> the module that defines it, imported on first use (so that ``import fsjf.scenarios``
#: imports none of them; every name of ``__all__`` resolves, and ``dir()`` lists it).
_LAZY = {
    name: module
    for module, names in {
        "fsjf.scenarios.outputs": ("write_outputs",),
        "fsjf.scenarios.runner": ("PLANNERS", "ScenarioRun", "run_scenario"),
        "fsjf.scenarios.spec": (
            "Scenario",
            "as_scenario",
            "known_scenarios",
            "load_scenario",
            "scenario_from_dict",
        ),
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
    "PLANNERS",
    "Scenario",
    "ScenarioRun",
    "as_scenario",
    "known_scenarios",
    "load_scenario",
    "run_scenario",
    "scenario_from_dict",
    "write_outputs",
]
