"""Analysis over the state space: sampling domains and samplers, executors, global
indices (eq 79) and their report, sweeps (mass, active-joint selection), and the
reproduction of the paper's Tables 3 and 4.
"""

from fsjf.lazy_exports import exports_by_module, lazy_attributes

#: Public name -> the module that defines it, imported on first use (so that ``import fsjf.analysis``
#: imports none of them; every name of ``__all__`` resolves, and ``dir()`` lists it).
_LAZY = exports_by_module(
    {
        "fsjf.analysis.domain": ("SamplingDomain", "unit_samples"),
        "fsjf.analysis.executors": ("run_tasks",),
        "fsjf.analysis.global_report": ("GlobalReport",),
        "fsjf.analysis.reproduction": ("reproduce_table",),
        "fsjf.analysis.sampling": ("global_indices",),
        "fsjf.analysis.sweeps": ("MassSweep", "mass_sweep", "select_active"),
    }
)


__getattr__, __dir__ = lazy_attributes(__name__, globals(), _LAZY)


#: Every name of the table above.
__all__ = sorted(_LAZY)
