"""Shared fixtures.  Every random draw is seeded, so a failure reproduces."""

from __future__ import annotations

import numpy as np
import pytest

from fsjf.dynamics import mass_matrix  # noqa: F401  (re-exported for tests)
from fsjf.model import load_robot
from fsjf.state import make_configuration

PAPER_Q_DEG = np.array([-50.0, -170.0, 150.0, -60.0, 130.0, 170.0, 0.0])


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(20261212)


@pytest.fixture(scope="session")
def ssrms():
    """SSRMS with the Table 2 base (1e6 kg)."""
    return load_robot()


@pytest.fixture(scope="session")
def ssrms_light():
    """SSRMS with the 100 kg, diag(100) kg m^2 base of Sections 5.1.2 and 5.2.1."""
    return load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100.0, 100.0, 100.0])


def random_state(robot, rng, position_scale=1.0, velocity_scale=1.0):
    """A random (q, v): base anywhere within +-position_scale m and any attitude."""
    n = robot.nv - 6
    q = make_configuration(
        robot,
        rng.uniform(-np.pi, np.pi, n),
        rng.uniform(-position_scale, position_scale, 3),
        rng.uniform(-np.pi, np.pi, 3) * np.array([1.0, 0.5, 1.0]),
    )
    v = rng.normal(scale=velocity_scale, size=robot.nv)
    return q, v
