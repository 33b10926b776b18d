"""Analysis over the state space: sampling domains and samplers, executors, global
indices (eq 79) and their report, sweeps (mass, active-joint selection), and the
reproduction of the paper's Tables 3 and 4.
"""

import importlib
import importlib.util

#: Public name -> the module that defines it, imported on first use (so that ``import fsjf.analysis``
#: imports none of them; every name of ``__all__`` resolves, and ``dir()`` lists it).
_LAZY = {
    name: module
    for module, names in {
        "fsjf.analysis.domain": ("SamplingDomain", "unit_samples"),
        "fsjf.analysis.executors": ("run_tasks",),
        "fsjf.analysis.global_report": ("GlobalReport",),
        "fsjf.analysis.reproduction": ("reproduce_table",),
        "fsjf.analysis.sampling": ("global_indices",),
        "fsjf.analysis.sweeps": ("MassSweep", "mass_sweep", "select_active"),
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
