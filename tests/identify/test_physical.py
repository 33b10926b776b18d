"""One body's parameters: pseudo-inertia and frame change against Pinocchio, consistency, the
Cholesky-factor parametrization (round trip, Jacobian by finite differences), projection."""

from __future__ import annotations

import numpy as np
import pinocchio as pin
import pytest

from fsjf.identify.physical import (
    centroidal,
    change_frame_matrix,
    cholesky_factor,
    from_cholesky_factor,
    from_pseudo_inertia,
    is_consistent,
    projected,
    pseudo_inertia,
)
from fsjf.robot.perturbation import random_rotation


def physical_body(rng) -> pin.Inertia:
    """A random real body: second moments >= 0 along random principal axes, any centroid."""
    sigma = rng.uniform(0.01, 1.0, 3)
    axes = random_rotation(rng, np.pi)
    return pin.Inertia(
        rng.uniform(0.5, 5.0), rng.normal(size=3), axes @ np.diag(sigma.sum() - sigma) @ axes.T
    )


def test_pseudo_inertia_is_pinocchios_and_inverts(rng):
    for _ in range(20):
        p = physical_body(rng).toDynamicParameters()
        j = pseudo_inertia(p)
        assert np.allclose(j, pin.PseudoInertia.FromDynamicParameters(p).toMatrix(), rtol=0, atol=1e-13)
        assert np.allclose(from_pseudo_inertia(j), p, rtol=0, atol=1e-13)
        assert is_consistent(p)


def test_consistency_catches_negative_mass_and_the_triangle_inequality(rng):
    p = physical_body(rng).toDynamicParameters()
    negative = p.copy()
    negative[0] = -negative[0]
    assert not is_consistent(negative)
    # about the centroid diag(1, 1, 3): PD but 1 + 1 < 3 (no real body)
    broken = pin.Inertia(2.0, np.zeros(3), np.diag([1.0, 1.0, 3.0])).toDynamicParameters()
    assert np.all(np.linalg.eigvalsh(pin.Inertia.FromDynamicParameters(broken).inertia) > 0)
    assert not is_consistent(broken)
    # a point mass sits on the boundary: J of rank 1, still consistent
    assert is_consistent(pin.Inertia(3.0, np.array([0.2, -1.0, 0.5]), np.zeros((3, 3))).toDynamicParameters())


def test_change_of_frame_is_pinocchios_act_inv(rng):
    for _ in range(20):
        body, placement = physical_body(rng), pin.SE3.Random()
        expected = placement.actInv(body).toDynamicParameters()
        got = change_frame_matrix(placement) @ body.toDynamicParameters()
        assert np.allclose(got, expected, rtol=0, atol=1e-12 * np.abs(expected).max())


def test_centroidal_parts(rng):
    body = physical_body(rng)
    mass, centroid, inertia = centroidal(body.toDynamicParameters())
    assert mass == pytest.approx(body.mass, rel=1e-15)
    assert np.allclose(centroid, body.lever, atol=1e-14)
    assert np.allclose(inertia, body.inertia, atol=1e-13)
    assert centroidal(np.zeros(10))[1:] == (None, None)


def test_cholesky_factor_round_trip_and_jacobian(rng):
    for length in (0.05, 1.0, 7.0):
        p = physical_body(rng).toDynamicParameters()
        x = cholesky_factor(p, length)
        back, jac = from_cholesky_factor(x, length)
        assert np.allclose(back, p, rtol=0, atol=1e-12 * np.abs(p).max())
        step = 1e-6
        numeric = np.column_stack(
            [
                (
                    from_cholesky_factor(x + step * e, length)[0]
                    - from_cholesky_factor(x - step * e, length)[0]
                )
                / (2 * step)
                for e in np.eye(10)
            ]
        )
        assert np.allclose(jac, numeric, rtol=1e-7, atol=1e-7 * np.abs(jac).max())
        assert is_consistent(from_cholesky_factor(rng.normal(size=10), length)[0])


def test_projection_lands_in_the_consistent_set(rng):
    p = physical_body(rng).toDynamicParameters()
    assert np.allclose(projected(p, 1.0, floor=0.0), p, atol=1e-12)  # already consistent: unchanged
    for _ in range(10):
        bad = p + rng.normal(scale=3.0, size=10)
        assert is_consistent(projected(bad, 0.5))
    assert is_consistent(projected(-p, 1.0))  # no positive eigenvalue at all
