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

from fsjf.coupling.batch import BatchIndices, batch_indices
from fsjf.coupling.conservation import ConservationCheck, momentum_conservation
from fsjf.coupling.first_order import FirstOrderCoupling, first_order_coupling
from fsjf.coupling.forms import FORMS
from fsjf.coupling.indices import INDEX_NAMES, LocalIndices, index_terms, local_indices, manipulability
from fsjf.coupling.labels import BASE_ROWS, EE_ROWS
from fsjf.coupling.partition import Partition
from fsjf.coupling.second_order import SecondOrderCoupling, active_elimination, second_order_coupling
from fsjf.coupling.structural_conservation import structurally_conserving
from fsjf.coupling.terms import (
    StateTerms,
    bias_forces,
    ee_jacobian,
    mass_matrix,
    momentum_matrix,
    momentum_world,
)

__all__ = [
    "BASE_ROWS",
    "EE_ROWS",
    "StateTerms",
    "index_terms",
    "active_elimination",
    "batch_indices",
    "BatchIndices",
    "bias_forces",
    "ConservationCheck",
    "ee_jacobian",
    "first_order_coupling",
    "FirstOrderCoupling",
    "FORMS",
    "INDEX_NAMES",
    "local_indices",
    "LocalIndices",
    "manipulability",
    "mass_matrix",
    "momentum_conservation",
    "momentum_matrix",
    "momentum_world",
    "Partition",
    "second_order_coupling",
    "SecondOrderCoupling",
    "structurally_conserving",
]
