"""Linear algebra over stacks of small matrices: (N, r, c) arrays, one matrix per state.

No per-matrix Python loop and no SVD where a cheaper backward-stable route exists:

- :func:`manipulability_batch`, the product of the singular values (0 when rows > cols):
  1 row -> its norm; square -> ``|det|`` (LU); otherwise ``|prod diag R|`` of the QR of
  ``A^T``.  All are backward stable, so they agree with the SVD product to ~eps cond(A).
- :func:`pinv_full_rank`, the pseudo-inverse of full-rank matrices through the normal
  equations of the row-normalized matrix (unit-diagonal Gram), with a rank guard: where
  that Gram is near singular (``det < r^r PINV_GUARD``, i.e. condition above ~1e6) or a row
  is (near) zero, those matrices -- only those -- use ``np.linalg.pinv`` (batched).
"""

from __future__ import annotations

import numpy as np

from fsjf.errors import ShapeError

#: Rank guard of the normal-equation pseudo-inverses: ``det(unit-diagonal Gram) < r^r GUARD``.
PINV_GUARD = 1e-6


def transpose(a: np.ndarray) -> np.ndarray:
    """(..., c, r): every matrix of ``a`` (..., r, c) transposed."""
    return np.swapaxes(a, -1, -2)


def symmetrize_upper(m: np.ndarray) -> np.ndarray:
    """(N, n, n) symmetric matrices from the upper triangles of ``m`` (CRBA fills only those)."""
    upper = np.triu(np.ones(m.shape[-2:], dtype=bool))
    return np.where(upper, m, transpose(m))


def manipulability_batch(a: np.ndarray) -> np.ndarray:
    """(N,) product of the singular values of each (r, c) matrix of ``a`` (N, r, c).

    Exactly 0 when r > c (``A A^T`` is singular by shape) or the matrix is empty, as
    :func:`fsjf.coupling.indices.manipulability`.  No SVD: 1 row -> norm, square -> ``|det|``,
    else ``|prod diag R|`` of ``qr(A^T)``.
    """
    a = np.asarray(a, dtype=float)
    if a.ndim != 3:
        raise ShapeError("a", a.shape, "(N, rows, cols)")
    n, rows, cols = a.shape
    if rows > cols or rows == 0 or cols == 0:
        return np.zeros(n)
    if rows == 1:
        return np.linalg.norm(a[:, 0, :], axis=-1)
    if rows == cols:
        return np.abs(np.linalg.det(a))
    r = np.linalg.qr(transpose(a), mode="r")
    return np.abs(np.prod(np.diagonal(r, axis1=-2, axis2=-1), axis=-1))


def _pinv_wide(x: np.ndarray) -> np.ndarray:
    """(N, c, r) pseudo-inverse of (N, r, c) matrices with r <= c, full row rank expected.

    Normal equations of the row-normalized matrix U = D^-1 X (unit-diagonal Gram
    G = U U^T): pinv(X) = U^T G^-1 D^-1.  Rank guard: states with a (relatively) zero row
    or ``det(G) < r^r PINV_GUARD`` (condition of G above ~1/PINV_GUARD) use
    ``np.linalg.pinv`` (batched over those states), as the single-state path does.
    """
    n, rows, _ = x.shape
    norms = np.linalg.norm(x, axis=-1)  # (N, r)
    top = norms.max(axis=-1, keepdims=True)
    ok = np.all(norms > 1e-13 * top, axis=-1) & (top[:, 0] > 0.0)
    safe = np.where(norms > 0.0, norms, 1.0)
    u = x / safe[:, :, None]
    if rows == 1:
        out = transpose(u) / safe[:, None, :]
    else:
        gram = u @ transpose(u)
        det = np.linalg.det(gram)
        ok &= det > rows**rows * PINV_GUARD
        gram[~ok] = np.eye(rows)
        out = (transpose(u) @ np.linalg.inv(gram)) / safe[:, None, :]
    if not np.all(ok):
        bad = ~ok
        out[bad] = np.linalg.pinv(x[bad])
    return out


def pinv_full_rank(x: np.ndarray) -> np.ndarray:
    """(N, c, r) pseudo-inverse of the wide or tall (N, r, c) matrices ``x``, full rank
    expected (rank-deficient ones fall back to ``np.linalg.pinv``; module docstring)."""
    if x.shape[-2] <= x.shape[-1]:
        return _pinv_wide(x)
    return transpose(_pinv_wide(transpose(x)))


def solve(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Batched ``a^-1 b`` for ``a`` (N, k, k) and ``b`` (N, k, m); a division when k = 1."""
    if a.shape[-1] == 1:
        return b / a
    return np.linalg.solve(a, b)


def inv(a: np.ndarray) -> np.ndarray:
    """Batched ``a^-1`` for ``a`` (N, k, k); a reciprocal when k = 1."""
    if a.shape[-1] == 1:
        return 1.0 / a
    return np.linalg.inv(a)


__all__ = [
    "PINV_GUARD",
    "inv",
    "manipulability_batch",
    "pinv_full_rank",
    "solve",
    "symmetrize_upper",
    "transpose",
]
