"""The Newey-West covariance of a least-squares estimate with errors correlated in time.

Checked against the spread of the estimate over many noise draws (Monte Carlo), on a linear
model whose errors are an AR(1) process, and against the classical formula where the errors
are independent.
"""

from __future__ import annotations

import numpy as np
import pytest

from fsjf.errors import InvalidArgumentError
from fsjf.identify.covariance import correlated_covariance, correlation_lag

ROWS = 6  # rows per sample, as a momentum's


def _regressor(samples: int, rng) -> np.ndarray:
    """(6 samples, 3): smooth columns, as a motion's regressor is."""
    t = np.linspace(0.0, 10.0, samples)
    base = np.stack([np.sin(0.7 * t), np.cos(1.3 * t), 1.0 + 0.3 * np.sin(0.2 * t)], axis=1)
    mix = rng.normal(size=(ROWS, 3, 3))
    return np.einsum("nc,rcd->nrd", base, mix).reshape(-1, 3)


def _ar1(samples: int, phi: float, rng) -> np.ndarray:
    """(6 samples,) errors: one AR(1) series per row of a sample, unit innovations."""
    e = np.empty((samples, ROWS))
    e[0] = rng.normal(size=ROWS) / np.sqrt(1.0 - phi**2)
    for k in range(1, samples):
        e[k] = phi * e[k - 1] + rng.normal(size=ROWS)
    return e.reshape(-1)


def _fit(x, y):
    beta, *_ = np.linalg.lstsq(x, y, rcond=None)
    return beta, x @ beta - y


def test_correlated_errors_the_sandwich_matches_the_spread_and_the_independent_formula_does_not():
    rng = np.random.default_rng(0)
    samples, phi = 800, 0.9  # correlation time (1 + phi) / (1 - phi) = 19 samples
    x = _regressor(samples, rng)
    draws, sandwich, independent = [], [], []
    for _ in range(300):
        y = x @ np.array([1.0, -2.0, 0.5]) + _ar1(samples, phi, rng)
        beta, residual = _fit(x, y)
        draws.append(beta)
        sandwich.append(np.sqrt(np.diag(correlated_covariance(x, residual, ROWS, 60))))
        sigma2 = residual @ residual / (x.shape[0] - x.shape[1])
        independent.append(np.sqrt(np.diag(sigma2 * np.linalg.inv(x.T @ x))))
    spread = np.std(draws, axis=0, ddof=1)
    ratio_sandwich = spread / np.median(sandwich, axis=0)
    ratio_independent = spread / np.median(independent, axis=0)
    # the sandwich is known to run low on short, strongly correlated records: the residuals lose
    # the error's part that the fit absorbs (measured 1.2-1.3 here, for any L from 30 to 120);
    # the independent formula misses the correlation time (1 + phi) / (1 - phi) = 19 altogether
    assert np.all((ratio_sandwich > 0.9) & (ratio_sandwich < 1.4)), ratio_sandwich
    assert np.all(ratio_independent > 2.5), ratio_independent


def test_independent_errors_lag_zero_is_the_classical_covariance():
    rng = np.random.default_rng(1)
    x = _regressor(2000, rng)
    y = x @ np.array([0.3, 0.1, -1.0]) + rng.normal(size=x.shape[0])
    _, residual = _fit(x, y)
    sandwich = correlated_covariance(x, residual, ROWS, 0)
    classical = residual @ residual / (x.shape[0] - 3) * np.linalg.inv(x.T @ x)
    np.testing.assert_allclose(np.diag(sandwich), np.diag(classical), rtol=0.1)
    assert np.allclose(sandwich, sandwich.T) and np.linalg.eigvalsh(sandwich).min() > 0.0


def test_the_lag_of_a_low_pass_and_bad_input():
    assert correlation_lag(100.0, None) == 0 and correlation_lag(100.0, 1.0) == 100
    assert correlation_lag(100.0, 3.0) == 34
    x = _regressor(10, np.random.default_rng(2))
    with pytest.raises(InvalidArgumentError, match="lag_samples"):
        correlated_covariance(x, np.zeros(x.shape[0]), ROWS, -1)
    with pytest.raises(InvalidArgumentError, match="residual"):
        correlated_covariance(x, np.zeros(x.shape[0] - 1), ROWS, 3)


def test_a_qr_bread_gives_the_same_covariance_as_the_inverse_normal_matrix():
    """Two routes to (Y^T Y)^-1: R^-1 R^-T from a QR of Y, and the inverse of Y^T Y."""
    rng = np.random.default_rng(3)
    x = _regressor(400, rng)
    _, residual = _fit(x, x @ np.array([1.0, 0.0, 2.0]) + _ar1(400, 0.5, rng))
    r = np.linalg.qr(x, mode="r")
    r_inv = np.linalg.inv(r)
    via_qr = correlated_covariance(x, residual, ROWS, 10, r_inv @ r_inv.T)
    np.testing.assert_allclose(via_qr, correlated_covariance(x, residual, ROWS, 10), rtol=1e-10)
    with pytest.raises(InvalidArgumentError, match="bread"):
        correlated_covariance(x, residual, ROWS, 10, np.eye(2))
