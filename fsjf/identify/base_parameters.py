"""Which inertial parameters a stacked momentum regressor identifies: rank, base parameters, null space.

``Y`` (6N, P) is :func:`fsjf.identify.regressor.stacked_regressor`'s; ``pi`` (P,) the
parameters (that module's docstring: layout, units, frames).  Some columns of Y are linear
combinations of others for every motion (structurally): e.g. a mass element on a revolute
joint's axis moves alike with the parent and the child body, so only their sum shows.  Such
parameters are not identifiable one by one, only in the *base parameters*
``pi_B = pi_ind + beta pi_dep`` (Gautier and Khalil's term).  And the momentum equation
``Y pi = 0`` is homogeneous, so on zero-momentum samples ``pi`` itself is in the null space
(the overall scale is never identified: one parameter must be known).

Method: QR with column pivoting of the *scaled* columns, ``Y_s = Y D`` with ``D`` the typical
magnitude of each parameter (:func:`typical_scale`: the body's mass, first moments ``m L``,
second moments ``m L^2``, L the rms distance of the body's mass from its frame origin), so
that a kg column and a kg m^2 column compare (else the rank would depend on the units)::

    Y_s[:, perm] = Q [R_1  R_2],   |R_11| >= |R_22| >= ...,

rank ``r = #{i : |R_ii| > rtol |R_11|}``; independent columns ``perm[:r]``, dependent
``perm[r:]`` with ``Y_s,dep = Y_s,ind beta_s``, ``beta_s = R_1^-1 R_2``, back in SI units ``beta = D_ind beta_s D_dep^-1``; null space: for each dependent
column j, ``dpi_dep,j = 1, dpi_ind = -beta[:, j]``.

Rank tolerance ``rtol`` (default :data:`RANK_RTOL` = 1e-10), *relative* to the largest
``|R_ii|`` so that the rank does not change with the number of samples or the units of the
rows.  Measured on zero-momentum samples of SSRMS (1e6 kg and 100 kg bases) and UR5 with
1..1500 samples: the structurally dependent columns have ``|R_ii| / |R_11|`` of 1e-17 to 4e-15
(rounding, about ``sqrt(rows) eps``), the weakest identifiable ones 2e-7 or more.  1e-10 sits
in that gap with a margin of 1e4 over rounding up to millions of rows; a combination weaker
than that would need the momentum to better than 1e-10 relative to be estimated to 1 %, which
no telemetry gives.  The condition number of ``Y_s[:, ind]`` says how well the identifiable
combinations are excited (noise amplification).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
import scipy.linalg

from fsjf.errors import InvalidArgumentError, ShapeError
from fsjf.identify.regressor import body_columns, parameter_names, parameter_vector
from fsjf.validation import as_finite_array

#: Default rank tolerance: ``|R_ii| > RANK_RTOL |R_11|`` (module docstring for why).
RANK_RTOL = 1e-10
#: Terms of a named combination below this (in scaled, dimensionless units) are left out.
_SHOWN = 1e-8


@dataclass(frozen=True)
class Identifiability:
    """What a stacked regressor identifies among the analysed columns (module docstring).

    Attributes:
        columns: (n,) the analysed columns' indices into ``pi`` (in the order given).
        names: (n,) their names.
        rank: r, the number of identifiable combinations.
        independent_columns: (r,) indices into ``pi`` of the independent columns (pivot order).
        independent: (r,) their names.
        dependent_columns: (n - r,) indices into ``pi`` of the dependent ones.
        dependent: (n - r,) their names (not identifiable on their own).
        beta: (r, n - r) SI: ``Y[:, dependent_columns] = Y[:, independent_columns] @ beta``;
            the base parameters are ``pi[ind] + beta @ pi[dep]``.
        base_parameter_names: (r,) those combinations, e.g. ``"link 2 (joint2) m c_x + 0.4 link 3 (joint3) m"``.
        null_space: (n, n - r) directions ``dpi`` over ``columns`` (SI) with ``Y[:, columns] @ dpi = 0``.
        null_directions: (n - r,) those directions named (coefficient 1 on a dependent column).
        condition: 2-norm condition number of the scaled independent columns.
        r_ratios: (n,) ``|R_ii| / |R_11|`` in pivot order (the gap that set the rank).
        scale: (n,) the column scales ``D`` used [parameter units].
        rtol: the rank tolerance used.
    """

    columns: np.ndarray
    names: tuple[str, ...]
    rank: int
    independent_columns: np.ndarray
    independent: tuple[str, ...]
    dependent_columns: np.ndarray
    dependent: tuple[str, ...]
    beta: np.ndarray
    base_parameter_names: tuple[str, ...]
    null_space: np.ndarray
    null_directions: tuple[str, ...]
    condition: float
    r_ratios: np.ndarray
    scale: np.ndarray
    rtol: float

    @property
    def full_rank(self) -> bool:
        """True when every analysed column is identifiable on its own."""
        return self.rank == len(self.columns)

    def base_parameters(self, pi) -> np.ndarray:
        """(r,) the identifiable combinations ``pi[ind] + beta @ pi[dep]`` of a full ``pi`` (P,)."""
        pi = as_finite_array("pi", pi, (-1,))
        return pi[self.independent_columns] + self.beta @ pi[self.dependent_columns]


def typical_scale(model_or_robot) -> np.ndarray:
    """(P,) a typical magnitude of each parameter: per body m [kg], m L [kg m] (first moments),
    m L^2 [kg m^2] (second moments), with ``L = sqrt(tr(Ibar) / (2 m))`` the rms distance of
    the body's mass from its frame origin [m].  A massless body (a pure frame) gets the median
    mass and length of the others."""
    pi = parameter_vector(model_or_robot).reshape(-1, 10)
    mass = pi[:, 0].copy()
    second = pi[:, 4] + pi[:, 6] + pi[:, 9]
    length = np.zeros_like(mass)
    ok = mass > 0.0
    length[ok] = np.sqrt(np.maximum(second[ok], 0.0) / (2.0 * mass[ok]))
    good = ok & (length > 0.0)
    if not np.any(good):
        raise InvalidArgumentError("model", "<no body with mass>", "a model with at least one massive body")
    mass[~good] = np.median(mass[good])
    length[~good] = np.median(length[good])
    per_body = np.stack([mass, *(mass * length,) * 3, *(mass * length**2,) * 6], axis=1)
    return per_body.ravel()


def identifiable_parameters(
    model_or_robot, y, *, columns=None, scale=None, rtol: float = RANK_RTOL
) -> Identifiability:
    """What ``y`` (6N, P) identifies among ``columns`` (default: all P).

    Args:
        model_or_robot: the ``pin.Model`` or Robot the regressor was built for (names, scale).
        y: (6N, P) stacked momentum regressor.
        columns: indices into ``pi`` of the parameters analysed (the others are taken as
            known, i.e. moved to the right-hand side); default all.
        scale: (P,) typical magnitudes of the parameters (default :func:`typical_scale`).
        rtol: rank tolerance relative to the largest ``|R_ii|`` (module docstring), in (0, 1).

    Returns:
        An :class:`Identifiability`: rank, independent and dependent columns, base parameters.

    Raises:
        ShapeError, NonFiniteError: a bad ``y``, ``columns`` or ``scale``.
        InvalidArgumentError: repeated or out-of-range ``columns``, ``scale`` <= 0, bad ``rtol``.
    """
    names = parameter_names(model_or_robot)
    y = as_finite_array("Y", y, (-1, len(names)))
    cols = check_columns(columns, len(names))
    scale_all = _check_options(model_or_robot, scale, rtol, len(names))
    return _analysis(names, y, cols, scale_all[cols], rtol, keep_q=False).identifiability


class Factored(NamedTuple):
    """An :class:`Identifiability` with the factorization behind it, ``Y_s[:, perm] = q r``
    (``Y_s = Y[:, columns] * scale``; q (6N, k) or ``None``, r (k, n), perm (n,), k = min(6N, n)),
    so that :mod:`fsjf.identify.estimate` solves its least squares on the same QR."""

    identifiability: Identifiability
    q: np.ndarray | None
    r: np.ndarray
    perm: np.ndarray


def factored_identifiability(model_or_robot, y, columns, scale=None, rtol: float = RANK_RTOL) -> Factored:
    """:func:`identifiable_parameters` of ``columns``, with its QR factors (:class:`Factored`)."""
    names = parameter_names(model_or_robot)
    y = as_finite_array("Y", y, (-1, len(names)))
    cols = check_columns(columns, len(names))
    scale_all = _check_options(model_or_robot, scale, rtol, len(names))
    return _analysis(names, y, cols, scale_all[cols], rtol, keep_q=True)


def _check_options(model_or_robot, scale, rtol, p: int) -> np.ndarray:
    """The (P,) column scales (given or typical), checked, and a checked ``rtol``."""
    scale_all = typical_scale(model_or_robot) if scale is None else as_finite_array("scale", scale, (p,))
    if not np.all(scale_all > 0.0):
        raise InvalidArgumentError("scale", scale_all, "typical parameter magnitudes > 0")
    if not (isinstance(rtol, (int, float)) and 0.0 < rtol < 1.0):
        raise InvalidArgumentError("rtol", rtol, "a relative rank tolerance in (0, 1)")
    return scale_all


def _analysis(names, y, cols, d, rtol, *, keep_q: bool) -> Factored:
    ys = y[:, cols] * d
    if keep_q:
        q, r, perm = scipy.linalg.qr(ys, mode="economic", pivoting=True)
    else:
        q, (r, perm) = None, scipy.linalg.qr(ys, mode="r", pivoting=True)
        r = r[: min(ys.shape)]
    diag = np.abs(np.diag(r))
    ratios = np.zeros(len(cols))
    if diag.size and diag[0] > 0.0:
        ratios[: diag.size] = diag / diag[0]
    rank = int(np.sum(ratios > rtol))
    ind, dep = perm[:rank], perm[rank:]
    if rank:
        beta_s = scipy.linalg.solve_triangular(r[:rank, :rank], r[:rank, rank:])
        condition = float(np.linalg.cond(r[:rank, :rank]))
    else:
        beta_s, condition = np.zeros((0, len(dep))), float("inf")
    beta = d[ind][:, None] * beta_s / d[dep][None, :]
    null = np.zeros((len(cols), len(dep)))
    null[dep, np.arange(len(dep))] = 1.0
    null[ind, :] = -beta
    col_names = tuple(names[c] for c in cols)
    ind_names = tuple(col_names[i] for i in ind)
    dep_names = tuple(col_names[i] for i in dep)
    base_names = tuple(
        _combination([1.0, *beta[k]], [1.0, *beta_s[k]], (ind_names[k], *dep_names)) for k in range(rank)
    )
    null_names = tuple(
        _combination([1.0, *(-beta[:, j])], [1.0, *(-beta_s[:, j])], (dep_names[j], *ind_names))
        for j in range(len(dep))
    )
    ident = Identifiability(
        columns=cols,
        names=col_names,
        rank=rank,
        independent_columns=cols[ind],
        independent=ind_names,
        dependent_columns=cols[dep],
        dependent=dep_names,
        beta=beta,
        base_parameter_names=base_names,
        null_space=null,
        null_directions=null_names,
        condition=condition,
        r_ratios=ratios,
        scale=d,
        rtol=float(rtol),
    )
    return Factored(ident, q, r, perm)


def body_identifiability(model_or_robot, y, body: int, **options) -> Identifiability:
    """:func:`identifiable_parameters` for body number ``body``'s 10 parameters alone, the
    other bodies known (e.g. the payload's body, :func:`fsjf.identify.regressor.payload_body`).

    Raises:
        JointNumberError: ``body`` is not a body number of the model.
    """
    return identifiable_parameters(model_or_robot, y, columns=body_columns(model_or_robot, body), **options)


def check_columns(columns, p: int) -> np.ndarray:
    """``columns`` as distinct sorted-as-given int indices in ``0..p-1`` (``None``: all)."""
    if columns is None:
        return np.arange(p)
    cols = np.asarray(columns)
    if cols.ndim != 1 or cols.size == 0 or not np.issubdtype(cols.dtype, np.integer):
        raise ShapeError("columns", cols.shape, "a non-empty 1-D sequence of column indices (integers)")
    bad = [int(c) for c in cols if not 0 <= c < p]
    if bad:
        raise InvalidArgumentError("columns", bad, f"indices in 0..{p - 1}")
    if len(set(cols.tolist())) != cols.size:
        raise InvalidArgumentError("columns", cols, "distinct indices")
    return cols.astype(int)


def _combination(coefs, scaled, names) -> str:
    """``"a + 0.25 b - 3 c"`` from coefficients (SI), leaving out terms whose scaled coefficient
    is below :data:`_SHOWN`."""
    parts = []
    for k, (c, s, name) in enumerate(zip(coefs, scaled, names, strict=True)):
        if k and abs(s) < _SHOWN:
            continue
        if k == 0:
            parts.append(name if c == 1.0 else f"{c:.4g} {name}")
        else:
            parts.append(f"{'-' if c < 0 else '+'} {abs(c):.4g} {name}")
    return " ".join(parts)


__all__ = [
    "RANK_RTOL",
    "Identifiability",
    "Factored",
    "body_identifiability",
    "factored_identifiability",
    "check_columns",
    "identifiable_parameters",
    "typical_scale",
]
