"""The covariance of a least-squares estimate whose sample errors are correlated in time.

:func:`fsjf.identify.estimate.estimate_parameters` takes its rows as independent:
``cov = sigma^2 (Y^T Y)^-1``.  Telemetry low-passed before the fit
(:func:`fsjf.scenarios.studies.identification.smoothed`) is not: a filter of cutoff ``f_c``
on samples at ``f_s`` makes neighbouring samples' errors alike over about ``f_s / (2 f_c)``
samples, so the independent formula counts that many times too much information.  Measured
(``scripts/identify_payload.py``'s first plant, 20 kg payload, 1e-4 noise, 1 Hz cutoff at
100 Hz, 40 noise seeds): the payload mass's spread over the seeds (0.062 kg) was 8.2 times the
std the independent formula reported (0.0075 kg).

The sandwich (heteroskedasticity- and autocorrelation-consistent) estimator of Newey and West
(Econometrica 1987) takes the correlation from the residuals themselves::

    A = Y^T Y,   g_k = sum of y_i e_i over the rows i of sample k            (u,)
    S = sum_k g_k g_k^T + sum_{l=1..L} w_l sum_k (g_k g_{k+l}^T + g_{k+l} g_k^T),   w_l = 1 - l/(L+1)
    cov = A^-1 S A^-1

with Bartlett weights ``w_l``, which keep S positive semidefinite.  ``L`` (``lag_samples``) must
cover the correlation, but a long window's small weights and the filter's negative lobes pull S
down again.  Measured (the case above): the spread over the reported std was 1.40, 1.35, 1.54,
1.93 and 2.47 for L = 0.5, 1, 2, 4 and 8 periods of the cutoff, so :func:`correlation_lag` takes
one period, ``f_s / f_c``.  The std is then still about 1.35 times too small: the noise is also
in the regressor itself (errors in variables), which the sandwich does not see.
"""

from __future__ import annotations

import math

import numpy as np

from fsjf.errors import InvalidArgumentError


def correlation_lag(rate_hz: float, cutoff_hz: float | None) -> int:
    """The lag [samples] of :func:`correlated_covariance` for telemetry at ``rate_hz`` [Hz]
    low-passed at ``cutoff_hz`` [Hz]: ``ceil(rate / cutoff)``, one period of the cutoff (module
    docstring); 0 without a filter."""
    if cutoff_hz is None:
        return 0
    return int(math.ceil(float(rate_hz) / float(cutoff_hz)))


def correlated_covariance(
    y_u: np.ndarray,
    residual: np.ndarray,
    rows_per_sample: int,
    lag_samples: int,
    bread: np.ndarray | None = None,
):
    """(u, u) Newey-West covariance of the least-squares estimate (module docstring).

    Args:
        y_u: (R, u) the regressor's columns of the estimated parameters (R = rows_per_sample N).
        residual: (R,) ``y_u x - b`` at the estimate, in the same rows.
        rows_per_sample: rows of one sample (6: a momentum).
        lag_samples: L >= 0, the largest lag [samples] whose correlation is counted (0: the
            samples are taken as independent but not as equally noisy, White's estimator).
        bread: (u, u) ``(Y_u^T Y_u)^-1`` where the caller has it (a QR's ``R^-1 R^-T``, more
            stable than inverting the normal matrix, which is done otherwise).
    """
    if int(lag_samples) != lag_samples or lag_samples < 0:
        raise InvalidArgumentError("lag_samples", lag_samples, "an integer number of samples >= 0")
    rows, u = y_u.shape
    if rows % rows_per_sample or residual.shape != (rows,):
        raise InvalidArgumentError(
            "residual", residual.shape, f"({rows},) rows, {rows_per_sample} per sample, as Y's"
        )
    scores = (y_u * residual[:, None]).reshape(-1, rows_per_sample, u).sum(axis=1)  # (N, u)
    meat = scores.T @ scores
    for lag in range(1, min(int(lag_samples), scores.shape[0] - 1) + 1):
        cross = scores[:-lag].T @ scores[lag:]
        meat += (1.0 - lag / (lag_samples + 1.0)) * (cross + cross.T)
    if bread is None:
        bread = np.linalg.inv(y_u.T @ y_u)
    elif bread.shape != (u, u):
        raise InvalidArgumentError(
            "bread", bread.shape, f"({u}, {u}), the inverse normal matrix of Y's columns"
        )
    cov = bread @ meat @ bread
    return 0.5 * (cov + cov.T)


__all__ = ["correlated_covariance", "correlation_lag"]
