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

from fsjf.lazy_exports import exports_by_module, lazy_attributes

#: Public name -> the module that defines it, imported on first use (so that ``import fsjf.scenarios``
#: imports none of them; every name of ``__all__`` resolves, and ``dir()`` lists it).
_LAZY = exports_by_module(
    {
        "fsjf.scenarios.outputs": ("write_outputs",),
        "fsjf.scenarios.runner": ("PLANNERS", "ScenarioRun", "run_scenario"),
        "fsjf.scenarios.spec": (
            "Scenario",
            "as_scenario",
            "known_scenarios",
            "load_scenario",
            "scenario_from_dict",
        ),
    }
)


__getattr__, __dir__ = lazy_attributes(__name__, globals(), _LAZY)


#: Every name of the table above.
__all__ = sorted(_LAZY)
