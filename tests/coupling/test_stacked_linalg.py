"""Linear algebra over stacks of matrices against numpy's per-matrix SVD routes."""

from __future__ import annotations

import numpy as np
import pytest

from fsjf.coupling.indices import manipulability
from fsjf.coupling.stacked_linalg import inv, manipulability_batch, pinv_full_rank, solve, symmetrize_upper
from fsjf.errors import ShapeError


@pytest.mark.parametrize("shape", [(1, 6), (2, 5), (3, 7), (6, 6), (6, 4), (4, 4)])
def test_manipulability_batch_matches_svd(shape):
    rng = np.random.default_rng(8)
    a = rng.normal(size=(20, *shape)) * rng.uniform(0.1, 10.0, size=(20, 1, 1))
    got = manipulability_batch(a)
    want = np.array([manipulability(x).value for x in a])
    np.testing.assert_allclose(got, want, rtol=1e-12)
    if shape[0] > shape[1]:
        assert np.all(got == 0.0)


def test_manipulability_batch_wants_a_stack():
    with pytest.raises(ShapeError):
        manipulability_batch(np.ones((3, 3)))


def test_pinv_rank_guard_falls_back_to_svd():
    rng = np.random.default_rng(9)
    good = rng.normal(size=(3, 2, 6))
    parallel = np.repeat(rng.normal(size=(1, 1, 6)), 2, axis=1)  # rank 1
    zero_row = np.vstack([rng.normal(size=(1, 6)), np.zeros((1, 6))])[None]
    x = np.concatenate([good, parallel, zero_row])
    np.testing.assert_allclose(pinv_full_rank(x), np.linalg.pinv(x), rtol=1e-10, atol=1e-12)
    tall = np.swapaxes(x, 1, 2)
    np.testing.assert_allclose(pinv_full_rank(tall), np.linalg.pinv(tall), rtol=1e-10, atol=1e-12)


def test_solve_inv_and_symmetrize_match_numpy():
    rng = np.random.default_rng(12)
    for k in (1, 3):
        a = rng.normal(size=(5, k, k)) + 3.0 * np.eye(k)
        b = rng.normal(size=(5, k, 2))
        np.testing.assert_allclose(solve(a, b), np.linalg.solve(a, b), rtol=1e-12)
        np.testing.assert_allclose(inv(a), np.linalg.inv(a), rtol=1e-12)
    m = rng.normal(size=(4, 3, 3))
    sym = symmetrize_upper(m)
    np.testing.assert_array_equal(sym, np.swapaxes(sym, 1, 2))
    np.testing.assert_array_equal(np.triu(sym), np.triu(m))
