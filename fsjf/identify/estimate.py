"""Estimate unknown inertial parameters from zero-momentum samples, physically consistent, with covariance.

Samples of a free-floating system released from rest with no external force satisfy
``Y pi = 0`` (:mod:`fsjf.identify.regressor`: Y (6N, P) stacked momentum regressor, rows
[N s] and [N m s]; pi (P,) in kg, kg m, kg m^2).  Split into unknown columns u and known k::

    Y_u pi_u = -Y_k pi_k                                    (least squares, 6N >= |u| rows)

The equation is homogeneous: with every parameter unknown, pi is fixed only up to scale, so at
least one parameter (e.g. the base's mass) must be known.  The unknown columns must be
identifiable (:func:`fsjf.identify.base_parameters.identifiable_parameters`, full column rank
after scaling), else the error names those that are not.

Physical consistency (:mod:`fsjf.identify.physical`): every body with unknown parameters must
have ``m > 0`` and a PSD pseudo-inertia J.  The unconstrained least squares (on the scaled
columns, via QR) is used when it already is (method ``"least-squares"``): it is then also the
constrained optimum.  Otherwise (method ``"constrained"``, only when whole bodies are unknown)
each body is parametrized by the upper-triangular Cholesky factor of its (length-scaled)
pseudo-inertia, which spans exactly the consistent bodies, the boundary included
(:func:`fsjf.identify.physical.from_cholesky_factor`; that module says why not log-Cholesky),
and ``scipy.optimize.least_squares`` (Levenberg-Marquardt) minimizes the same residual on the
QR-reduced problem (|u| rows instead of 6N), warm-started from the least-squares solution
projected onto the consistent set (:func:`fsjf.identify.physical.projected`); it never ends
above that start's residual.  With only part of a body unknown (``columns=``), an inconsistent
least-squares estimate is returned as it is, ``consistent=False``, and ``message`` says so.

Covariance from the residual r: ``sigma^2 = |r|^2 / (6N - |u|)``, ``cov = sigma^2 (Y_u^T Y_u)^-1``
(the unconstrained, linearized one, also for a constrained fit: it ignores the constraint), for
independent samples; with ``correlation_lag`` (low-passed telemetry, whose errors are correlated
in time) the Newey-West sandwich of :mod:`fsjf.identify.covariance` instead.
It takes Y as exact; noise on the measured q and v is in Y itself (errors in variables), which
biases least squares, so with such noise the true error can be several of these standard
deviations (``scripts/bench_identify.py``: 6 for a payload's mass at 1e-4 noise on 0.1 rad/s rates).
Rows are unweighted, so angular rows (about the world origin) weigh more the farther the
system is from the origin; scale Y's rows beforehand for another weighting.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import pinocchio as pin
import scipy.linalg
import scipy.optimize

from fsjf.errors import InvalidArgumentError, NonFiniteError, ShapeError
from fsjf.identify.base_parameters import RANK_RTOL, check_columns, factored_identifiability, typical_scale
from fsjf.identify.covariance import correlated_covariance
from fsjf.identify.physical import (
    centroidal,
    change_frame_matrix,
    cholesky_factor,
    from_cholesky_factor,
    is_consistent,
    projected,
)
from fsjf.identify.regressor import (
    body_columns,
    body_labels,
    body_numbers,
    parameter_names,
    parameter_vector,
    payload_body,
)
from fsjf.validation import as_finite_array


@dataclass(frozen=True)
class BodyError:
    """One body's estimate against the truth: mass error [%], centroid error [m], and the
    Frobenius norm of the error of the inertia about the centroid relative to the true one's [%]
    (NaN where the estimate's mass is <= 0: no centroid)."""

    body: int
    label: str
    mass_rel_pct: float
    centroid_error_m: float
    inertia_rel_pct: float


@dataclass(frozen=True)
class EstimateErrors:
    """``absolute`` (P,) ``estimate - truth`` (SI); ``relative`` (P,) ``|estimate - truth| / |truth|``
    (NaN where the truth is 0); ``bodies``: a :class:`BodyError` per estimated body."""

    absolute: np.ndarray
    relative: np.ndarray
    bodies: tuple[BodyError, ...]


@dataclass(frozen=True)
class ParameterEstimate:
    """An estimate of the unknown parameters (module docstring).

    Attributes:
        estimate: (P,) the full parameter vector: known entries as given, unknown ones estimated.
        names: (P,) the parameters' names.
        unknown: (u,) indices of the estimated entries.
        bodies: body numbers with estimated entries (0 = base, k = link k).
        std: (P,) standard deviations (0 for known entries, taken as exact) [SI].
        covariance: (u, u) covariance of ``estimate[unknown]`` [SI].
        least_squares: (u,) the unconstrained least-squares solution.
        residual_norm: ``|Y estimate|`` (momentum rows [N s] and [N m s], unweighted).
        rows: 6N.
        rank: rank of the unknown columns (= u).
        condition: condition number of the scaled unknown columns.
        consistent: every estimated body has m > 0 and a PSD pseudo-inertia.
        method: ``"least-squares"`` or ``"constrained"``.
        message: why that method.
        body_labels: the labels of ``bodies``; body_columns: their (10,) column indices.
    """

    estimate: np.ndarray
    names: tuple[str, ...]
    unknown: np.ndarray
    bodies: tuple[int, ...]
    std: np.ndarray
    covariance: np.ndarray
    least_squares: np.ndarray
    residual_norm: float
    rows: int
    rank: int
    condition: float
    consistent: bool
    method: str
    message: str
    body_labels: tuple[str, ...]
    body_columns: tuple[np.ndarray, ...]

    def error_against(self, truth) -> EstimateErrors:
        """Errors against ``truth``: a (P,) parameter vector, or a Robot / ``pin.Model``."""
        if not isinstance(truth, (np.ndarray, list, tuple)):
            truth = parameter_vector(truth)
        truth = as_finite_array("truth", truth, (len(self.names),))
        absolute = self.estimate - truth
        relative = np.full(len(truth), np.nan)
        np.divide(np.abs(absolute), np.abs(truth), out=relative, where=truth != 0.0)
        errors = []
        for body, label, cols in zip(self.bodies, self.body_labels, self.body_columns, strict=True):
            errors.append(_body_error(body, label, self.estimate[cols], truth[cols]))
        return EstimateErrors(absolute=absolute, relative=relative, bodies=tuple(errors))


def _body_error(body: int, label: str, est: np.ndarray, truth: np.ndarray) -> BodyError:
    m, c, inertia = centroidal(truth)
    m_hat, c_hat, inertia_hat = centroidal(est)
    if c_hat is None or c is None:
        return BodyError(body, label, 100.0 * abs(m_hat - m) / abs(m) if m else np.nan, np.nan, np.nan)
    return BodyError(
        body,
        label,
        100.0 * abs(m_hat - m) / m,
        float(np.linalg.norm(c_hat - c)),
        100.0 * float(np.linalg.norm(inertia_hat - inertia) / np.linalg.norm(inertia)),
    )


def estimate_parameters(
    model_or_robot,
    y,
    known,
    *,
    bodies=None,
    columns=None,
    scale=None,
    rtol: float = RANK_RTOL,
    correlation_lag: int | None = None,
) -> ParameterEstimate:
    """Estimate unknown parameters from zero-momentum samples, the others known.

    Module docstring for the method.

    Args:
        model_or_robot: the nominal ``pin.Model`` or Robot (names, scales).
        y: (6N, P) stacked momentum regressor.
        known: (P,) the known parameters [kg, kg m, kg m^2]; its unknown entries are ignored
            (NaN is fine there).
        bodies: body numbers (0 = base, k = link k) whose 10 parameters are unknown; or
        columns: indices into pi of the unknown parameters (one of the two).
        scale: (P,) typical magnitudes of the parameters (default ``typical_scale``).
        rtol: rank tolerance relative to the largest ``|R_ii|``.
        correlation_lag: ``None``: the samples' errors are independent (module docstring's
            covariance); an integer L >= 0 [samples]: they are correlated up to lag L (low-passed
            telemetry), and the covariance is Newey-West's
            (:func:`fsjf.identify.covariance.correlated_covariance`).

    Returns:
        A :class:`ParameterEstimate`.

    Raises:
        InvalidArgumentError: neither or both of ``bodies`` / ``columns``; every parameter unknown
            (the scale is not fixed); known parameters that do not appear in the samples; unknown
            parameters the samples do not identify (named, in one line).
        JointNumberError: an unknown body number.
        ShapeError, NonFiniteError: bad ``y`` or ``known`` (NaN in a known entry).
    """
    names = parameter_names(model_or_robot)
    p = len(names)
    y = as_finite_array("Y", y, (-1, p))
    unknown, touched = _unknown_columns(model_or_robot, bodies, columns, p)
    if len(unknown) == p:
        raise InvalidArgumentError(
            "unknown",
            f"all {p} parameters",
            "at least one known parameter (e.g. the base's mass): Y pi = 0 is homogeneous, so "
            "the samples fix pi only up to scale",
        )
    known_mask = np.ones(p, bool)
    known_mask[unknown] = False
    known = _known_vector(known, known_mask)
    known_values = known[known_mask]
    factors = factored_identifiability(model_or_robot, y, unknown, scale=scale, rtol=rtol)
    ident = factors.identifiability
    if not ident.full_rank:
        raise InvalidArgumentError(
            "unknown parameters",
            ident.dependent,
            f"parameters that the {y.shape[0]} rows identify: the unknown columns have rank "
            f"{ident.rank} of {len(unknown)} and these are combinations of the others (add samples "
            "that excite them, or make them known)",
        )
    b = -y[:, known_mask] @ known_values
    if not np.linalg.norm(b) > 1e-14 * np.abs(y[:, known_mask]).max(initial=0.0) * np.abs(known_values).max():
        raise InvalidArgumentError(
            "known",
            "<parameters that leave no trace in Y>",
            "known parameters that the samples excite (Y_k pi_k != 0)",
        )
    # least squares on the rank check's QR: Y_s[:, perm] = Q R, Y_s = Y_u D, x = D^-1 pi_u
    d, perm = ident.scale, factors.perm
    c = factors.q.T @ b
    r = np.empty_like(factors.r)
    r[:, perm] = factors.r  # R with the columns back in the order of `unknown`: R x[perm] = r x
    x_ls = np.empty(len(unknown))
    x_ls[perm] = scipy.linalg.solve_triangular(factors.r, c)
    pi_ls = d * x_ls
    full = known.copy()
    full[unknown] = pi_ls
    labels = dict(zip(body_numbers(model_or_robot), body_labels(model_or_robot), strict=True))
    body_cols = {k: body_columns(model_or_robot, k) for k in touched}
    if all(is_consistent(full[body_cols[k]]) for k in touched):
        method, message = "least-squares", "the unconstrained least-squares estimate is physically consistent"
    elif bodies is None and not all(np.isin(body_cols[k], unknown).all() for k in touched):
        method = "least-squares"
        message = (
            "the least-squares estimate is not physically consistent; the constrained fit needs "
            "whole bodies unknown (pass bodies=)"
        )
    else:
        method, message = "constrained", "the least-squares estimate is not physically consistent"
        full[unknown] = _constrained(r, c, d, [body_cols[k] for k in touched], unknown, full, model_or_robot)
    residual_sq = float(np.sum((y[:, unknown] @ full[unknown] - b) ** 2))  # |Y full|^2, directly
    rows, k = y.shape[0], len(unknown)
    dof = rows - k
    r_inv = scipy.linalg.solve_triangular(factors.r, np.eye(k))
    unscaled = np.empty((k, k))
    unscaled[np.ix_(perm, perm)] = r_inv @ r_inv.T  # (Y_s^T Y_s)^-1, back in `unknown` order
    if correlation_lag is None or dof <= 0:
        cov = (d[:, None] * unscaled * d[None, :]) * (residual_sq / dof if dof > 0 else np.nan)
    else:  # correlated samples (low-passed telemetry): the sandwich on the scaled columns
        residual = y[:, unknown] @ full[unknown] - b
        cov_x = correlated_covariance(y[:, unknown] * d[None, :], residual, 6, correlation_lag, unscaled)
        cov = d[:, None] * cov_x * d[None, :]
    std = np.zeros(p)
    std[unknown] = np.sqrt(np.maximum(np.diag(cov), 0.0)) if dof > 0 else np.nan
    return ParameterEstimate(
        estimate=full,
        names=names,
        unknown=unknown,
        bodies=tuple(touched),
        std=std,
        covariance=cov,
        least_squares=pi_ls,
        residual_norm=float(np.sqrt(residual_sq)),
        rows=rows,
        rank=ident.rank,
        condition=ident.condition,
        consistent=all(is_consistent(full[body_cols[k]]) for k in touched),
        method=method,
        message=message,
        body_labels=tuple(labels[k] for k in touched),
        body_columns=tuple(body_cols[k] for k in touched),
    )


def _known_vector(known, known_mask: np.ndarray) -> np.ndarray:
    """``known`` as a (P,) float copy, finite at the known entries (NaN allowed elsewhere)."""
    try:
        out = np.array(known, dtype=float)
    except (TypeError, ValueError) as exc:
        raise InvalidArgumentError("known", known, "an array of real numbers") from exc
    if out.shape != known_mask.shape:
        raise ShapeError("known", out.shape, f"shape ({known_mask.size},), one value per parameter")
    bad = np.flatnonzero(~np.isfinite(out) & known_mask)
    if bad.size:
        raise NonFiniteError("known", bad.tolist())
    return out


def _unknown_columns(model_or_robot, bodies, columns, p: int) -> tuple[np.ndarray, list[int]]:
    """(unknown column indices, body numbers they touch, in model order)."""
    if (bodies is None) == (columns is None):
        raise InvalidArgumentError(
            "bodies/columns", (bodies, columns), "exactly one of bodies= (body numbers) or columns= (indices)"
        )
    numbers = body_numbers(model_or_robot)
    if bodies is not None:
        chosen = [bodies] if isinstance(bodies, (int, np.integer)) else list(bodies)
        if not chosen:
            raise InvalidArgumentError("bodies", bodies, "one or more body numbers")
        if len(set(chosen)) != len(chosen):
            raise InvalidArgumentError("bodies", bodies, "distinct body numbers")
        unknown = np.concatenate([body_columns(model_or_robot, k) for k in chosen])
    else:
        unknown = check_columns(columns, p)
    touched = [numbers[i] for i in sorted({int(c) // 10 for c in unknown})]
    return unknown, touched


def _constrained(r, c, d, body_cols, unknown, full, model_or_robot) -> np.ndarray:
    """(u,) the consistent estimate of the whole unknown bodies (Cholesky factor of J, module docstring)."""
    where = {int(col): i for i, col in enumerate(unknown)}
    slots = [np.array([where[int(col)] for col in cols]) for cols in body_cols]
    scale = typical_scale(model_or_robot)
    lengths = [float(np.sqrt(scale[cols[4]] / scale[cols[0]])) for cols in body_cols]
    x0 = np.concatenate(
        [
            cholesky_factor(projected(full[cols], length), length)
            for cols, length in zip(body_cols, lengths, strict=True)
        ]
    )
    r_scaled = r / d[None, :]
    last: dict[bytes, tuple[np.ndarray, np.ndarray]] = {}  # fun and jac are asked at the same x

    def pi_of(x):
        key = x.tobytes()
        if key not in last:
            out = np.empty(len(unknown))
            jac = np.zeros((len(unknown), len(x)))
            for k, (slot, length) in enumerate(zip(slots, lengths, strict=True)):
                out[slot], jac[slot, 10 * k : 10 * k + 10] = from_cholesky_factor(
                    x[10 * k : 10 * k + 10], length
                )
            last.clear()
            last[key] = out, jac
        return last[key]

    def fun(x):
        return r_scaled @ pi_of(x)[0] - c

    def jac(x):
        return r_scaled @ pi_of(x)[1]

    start = fun(x0)
    # Levenberg-Marquardt: at a boundary optimum (singular J, a rank-deficient factor) it took
    # 60 to 300 evaluations where "trf" took 40 to 1000 (its limit), 10 to 50 times as long
    sol = scipy.optimize.least_squares(fun, x0, jac=jac, method="lm", xtol=1e-12, ftol=1e-12, gtol=1e-12)
    best = sol.x if sol.fun @ sol.fun <= start @ start else x0
    return pi_of(best)[0]


@dataclass(frozen=True)
class PayloadEstimate:
    """The payload at the ee: the identified body minus the nominal body, in the ee frame.

    Attributes:
        mass_kg: its mass [kg]; ``mass_std_kg`` its standard deviation.
        centroid_ee_m: (3,) its centroid in the ee frame [m] (``None`` when ``mass_kg <= 0``).
        inertia_kg_m2: (3, 3) its inertia about its centroid, ee axes [kg m^2] (``None`` likewise).
        parameters_ee: (10,) its parameters in the ee frame (regressor module's order, about the ee origin).
        std_ee: (10,) their standard deviations.
        covariance_ee: (10, 10) their covariance.
        consistent: m > 0 and a PSD pseudo-inertia.
        body: the body number it was identified on.
    """

    mass_kg: float
    mass_std_kg: float
    centroid_ee_m: np.ndarray | None
    inertia_kg_m2: np.ndarray | None
    parameters_ee: np.ndarray
    std_ee: np.ndarray
    covariance_ee: np.ndarray
    consistent: bool
    body: int

    @property
    def inertia(self) -> pin.Inertia | None:
        """The payload as a ``pin.Inertia`` in the ee frame (``None`` when ``mass_kg <= 0``)."""
        if self.centroid_ee_m is None:
            return None
        return pin.Inertia(self.mass_kg, self.centroid_ee_m, self.inertia_kg_m2)


def payload_from_estimate(nominal, estimate: ParameterEstimate) -> PayloadEstimate:
    """The payload of an estimate, in the ee frame.

    The difference of the body parameters of ``estimate`` (its body
    :func:`fsjf.identify.regressor.payload_body` estimated whole) and the ``nominal`` Robot's
    (without payload), moved from the joint frame to the ee frame (``frame.placement.actInv``,
    linear: :func:`fsjf.identify.physical.change_frame_matrix`), covariance moved alike.

    Args:
        nominal: the nominal Robot, without payload.
        estimate: a :class:`ParameterEstimate` of the payload's body.

    Returns:
        A :class:`PayloadEstimate`: mass [kg], centroid (3,) [m], inertia (3, 3) [kg m^2].

    Raises:
        InvalidArgumentError: ``nominal`` is not a Robot, or the payload's body was not estimated whole.
    """
    body = payload_body(nominal)
    cols = body_columns(nominal, body)
    if not np.isin(cols, estimate.unknown).all():
        raise InvalidArgumentError(
            "estimate", f"<estimate of bodies {list(estimate.bodies)}>", f"an estimate of body {body} whole"
        )
    where = [int(np.flatnonzero(estimate.unknown == col)[0]) for col in cols]
    cov_b = estimate.covariance[np.ix_(where, where)]
    frame = nominal.model.frames[nominal.ee_frame_id]
    t = change_frame_matrix(frame.placement)
    params = t @ (estimate.estimate[cols] - parameter_vector(nominal)[cols])
    cov = t @ cov_b @ t.T
    std = np.sqrt(np.maximum(np.diag(cov), 0.0))
    mass, centroid, inertia = centroidal(params)
    return PayloadEstimate(
        mass_kg=mass,
        mass_std_kg=float(std[0]),
        centroid_ee_m=centroid,
        inertia_kg_m2=inertia,
        parameters_ee=params,
        std_ee=std,
        covariance_ee=cov,
        consistent=is_consistent(params),
        body=body,
    )


__all__ = [
    "BodyError",
    "EstimateErrors",
    "ParameterEstimate",
    "PayloadEstimate",
    "estimate_parameters",
    "payload_from_estimate",
]
