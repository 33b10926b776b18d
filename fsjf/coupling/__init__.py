"""Coupling between base, passive joints, active joints and end-effector, at one state or
batched over many.

- :mod:`~fsjf.coupling.partition`: the failure set (base, passive, active) and its blocks;
- :mod:`~fsjf.coupling.terms`: M, c, the ee Jacobian and the momentum at a state;
- :mod:`~fsjf.coupling.conservation`, :mod:`~fsjf.coupling.structural_conservation`: does a
  free-swinging joint conserve its generalized momentum?
- :mod:`~fsjf.coupling.first_order`, :mod:`~fsjf.coupling.second_order`: the coupling
  matrices in both forms (:mod:`~fsjf.coupling.forms`);
- :mod:`~fsjf.coupling.indices`: local coupling indices;
- :mod:`~fsjf.coupling.labels`: what each matrix's rows and columns stand for (joint numbers);
- :mod:`~fsjf.coupling.batch`: the same indices over stacks of states (numpy, no loop).
"""

from fsjf.lazy_exports import exports_by_module, lazy_attributes

#: Public name -> the module that defines it, imported on first use (so that ``import fsjf.coupling``
#: imports none of them; every name of ``__all__`` resolves, and ``dir()`` lists it).
_LAZY = exports_by_module(
    {
        "fsjf.coupling.batch": ("BatchIndices", "batch_indices"),
        "fsjf.coupling.conservation": ("ConservationCheck", "momentum_conservation"),
        "fsjf.coupling.first_order": ("FirstOrderCoupling", "first_order_coupling"),
        "fsjf.coupling.forms": ("FORMS",),
        "fsjf.coupling.indices": (
            "INDEX_NAMES",
            "LocalIndices",
            "index_terms",
            "local_indices",
            "manipulability",
        ),
        "fsjf.coupling.labels": ("BASE_ROWS", "EE_ROWS"),
        "fsjf.coupling.partition": ("Partition",),
        "fsjf.coupling.second_order": ("SecondOrderCoupling", "active_elimination", "second_order_coupling"),
        "fsjf.coupling.structural_conservation": ("structurally_conserving",),
        "fsjf.coupling.terms": (
            "StateTerms",
            "bias_forces",
            "ee_jacobian",
            "mass_matrix",
            "momentum_matrix",
            "momentum_world",
        ),
    }
)


__getattr__, __dir__ = lazy_attributes(__name__, globals(), _LAZY)


#: Every name of the table above.
__all__ = sorted(_LAZY)
