"""Coupling results name what their rows and columns stand for (joint numbers, axis names)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import PAPER_Q_DEG, random_state

from fsjf.coupling.first_order import first_order_coupling
from fsjf.coupling.indices import local_indices
from fsjf.coupling.labels import AXES, BASE_ROWS, EE_ROWS, col_labels, row_labels
from fsjf.coupling.partition import Partition
from fsjf.coupling.second_order import second_order_coupling
from fsjf.coupling.terms import mass_matrix
from fsjf.errors import InvalidArgumentError
from fsjf.robot.state import make_configuration


def test_joint_4_passive(ssrms_light, rng):
    part = Partition.for_robot(ssrms_light, [4])
    q, v = random_state(ssrms_light, rng)
    second = second_order_coupling(ssrms_light, part, q, v)
    assert second.rows("M_PA") == (4,) and second.cols("M_PA") == (1, 2, 3, 5, 6, 7)
    assert second.rows("M_btau") == BASE_ROWS and second.rows("M_etau") == EE_ROWS
    assert second.rows("M_ttau") == (*BASE_ROWS, 4, *EE_ROWS) and second.cols("C_ttau") == ()
    np.testing.assert_array_equal(second.q, q)
    np.testing.assert_array_equal(second.v, v)
    assert second.partition is part


def test_labels_match_the_shapes_and_the_mass_matrix(ssrms_light, rng):
    """Each label count equals the array's size; and the labels pick the right M entries:
    M_tauA (eq 58) at zero passive coupling reduces to M[A, A] - what the labels name."""
    part = Partition.for_robot(ssrms_light, [2, 5])
    q, v = random_state(ssrms_light, rng)
    second = second_order_coupling(ssrms_light, part, q, v)
    for name in AXES:
        if name.startswith("J_"):
            continue
        value = getattr(second, name)
        assert value.shape[0] == len(second.rows(name)), name
        assert (value.shape[1] if value.ndim == 2 else 0) == len(second.cols(name)), name
    m = mass_matrix(ssrms_light, q)
    idx = [ssrms_light.v_index(j) for j in second.cols("M_tauA")]
    bp = part.base_passive_indices
    expected = m[np.ix_(idx, idx)] - m[np.ix_(idx, bp)] @ np.linalg.solve(
        m[np.ix_(bp, bp)], m[np.ix_(bp, idx)]
    )
    np.testing.assert_allclose(second.M_tauA, expected, rtol=1e-10, atol=1e-9 * np.abs(expected).max())


def test_first_order_and_indices_carry_their_state(ssrms_light):
    part = Partition.for_robot(ssrms_light, [1])
    q = make_configuration(ssrms_light, np.radians(PAPER_Q_DEG))
    first = first_order_coupling(ssrms_light, part, q)
    assert first.rows("J_PA") == (1,) and first.cols("J_PA") == (2, 3, 4, 5, 6, 7)
    assert first.J_t.shape[0] == len(first.rows("J_t"))
    idx = local_indices(ssrms_light, part, q, "paper")
    assert idx.partition is part and np.array_equal(idx.q, q) and idx.form == "paper"
    missing = first_order_coupling(ssrms_light, Partition.for_robot(ssrms_light, [4]), q)
    assert not missing.exists and missing.rows("J_PA") == (4,)  # labels exist without the matrix


def test_unknown_quantity_is_refused(ssrms_light):
    part = Partition.for_robot(ssrms_light, [1])
    with pytest.raises(InvalidArgumentError, match="M_AP"):
        row_labels(part, "M_AP")
    with pytest.raises(InvalidArgumentError):
        col_labels(part, "w_pA")
