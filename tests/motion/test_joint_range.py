"""Joint-limit weights and gradient (Chan and Dubey's criterion) and the band excess: the
gradient and the weights against a finite difference of the criterion, their limits, and the
band's closed form."""

from __future__ import annotations

import numpy as np
import pytest

from fsjf.motion.joint_range import LIMIT_CLIP_RAD, band_excess, criterion_gradient, limit_weights

LOWER, UPPER = np.radians([-180.0, -90.0, -170.0]), np.radians([180.0, 150.0, 10.0])


def _criterion(theta, lower, upper):
    """H = sum (u - l)^2 / (4 (u - theta)(theta - l)), written out independently."""
    return float(np.sum((upper - lower) ** 2 / (4.0 * (upper - theta) * (theta - lower))))


def test_weights_are_one_plus_the_criterion_gradient(rng):
    for _ in range(20):
        theta = LOWER + (UPPER - LOWER) * rng.uniform(0.05, 0.95, size=3)
        weights = limit_weights(theta, LOWER, UPPER)
        h = 1e-6
        gradient = [
            (_criterion(theta + h * e, LOWER, UPPER) - _criterion(theta - h * e, LOWER, UPPER)) / (2 * h)
            for e in np.eye(3)
        ]
        np.testing.assert_allclose(weights, 1.0 + np.abs(gradient), rtol=1e-6)


def test_gradient_matches_a_central_difference_of_the_criterion(rng):
    for _ in range(20):
        theta = LOWER + (UPPER - LOWER) * rng.uniform(0.02, 0.98, size=3)
        h = 1e-6
        numeric = [
            (_criterion(theta + h * e, LOWER, UPPER) - _criterion(theta - h * e, LOWER, UPPER)) / (2 * h)
            for e in np.eye(3)
        ]
        np.testing.assert_allclose(criterion_gradient(theta, LOWER, UPPER), numeric, rtol=1e-6, atol=1e-8)


def test_gradient_points_away_from_the_nearer_limit_and_vanishes_where_unbounded():
    mid = 0.5 * (LOWER + UPPER)
    np.testing.assert_allclose(criterion_gradient(mid, LOWER, UPPER), 0.0, atol=1e-12)
    assert (criterion_gradient(LOWER + 0.1, LOWER, UPPER) < 0).all()  # -dH/dtheta pushes up
    assert (criterion_gradient(UPPER - 0.1, LOWER, UPPER) > 0).all()  # and down
    mixed = criterion_gradient([3.0, 1.0], [-np.inf, -np.pi], [np.inf, np.pi])
    assert mixed[0] == 0.0 and mixed[1] > 0.0
    past = criterion_gradient(LOWER - 0.5, LOWER, UPPER)
    np.testing.assert_array_equal(past, criterion_gradient(LOWER + LIMIT_CLIP_RAD, LOWER, UPPER))
    assert np.isfinite(past).all()


def test_weights_at_mid_range_unbounded_and_past_a_limit():
    mid = 0.5 * (LOWER + UPPER)
    np.testing.assert_allclose(limit_weights(mid, LOWER, UPPER), 1.0, atol=1e-12)
    free = limit_weights([5.0, -7.0], [-np.inf, -np.inf], [np.inf, np.inf])
    np.testing.assert_array_equal(free, [1.0, 1.0])
    # toward a limit the weight grows without bound; past it, it is the (finite) value just inside
    near = limit_weights(UPPER - np.radians(1.0), LOWER, UPPER)
    far = limit_weights(UPPER - np.radians(30.0), LOWER, UPPER)
    assert (near > far).all()
    past = limit_weights(UPPER + 0.5, LOWER, UPPER)
    at_clip = limit_weights(UPPER - LIMIT_CLIP_RAD, LOWER, UPPER)
    np.testing.assert_array_equal(past, at_clip)
    assert np.isfinite(past).all() and (past > 1e4).all()


@pytest.mark.parametrize(
    ("theta_deg", "expected_deg"),
    [(0.0, 0.0), (165.0, 0.0), (170.0, 0.0), (175.0, 5.0), (-178.0, -8.0), (200.0, 30.0)],
)
def test_band_excess_closed_form(theta_deg, expected_deg):
    """A 10 deg band inside [-180, 180] deg: zero up to 170, then the distance into the band."""
    out = band_excess(np.radians([theta_deg]), -np.pi, np.pi, np.radians(10.0))
    np.testing.assert_allclose(np.degrees(out), [expected_deg], atol=1e-12)
