"""Momentum conservation of free-swinging joints: the analytic test against the finite difference,
and the threshold against structure (DESIGN.md: joints 1 and 7 of SSRMS conserve, 2-6 do not)."""

from __future__ import annotations

import numpy as np
import pytest
from conftest import PAPER_Q_DEG, random_state

from fsjf.coupling.conservation import conservation_from_terms, momentum_conservation
from fsjf.coupling.partition import Partition
from fsjf.coupling.terms import StateTerms
from fsjf.errors import InvalidArgumentError
from fsjf.robot.state import make_configuration


@pytest.mark.parametrize("joint", range(1, 8))
def test_analytic_conservation_test_agrees_with_the_finite_difference(ssrms_light, joint):
    robot = ssrms_light
    part = Partition.for_robot(robot, [joint])
    q = make_configuration(robot, np.radians(PAPER_Q_DEG))
    analytic = momentum_conservation(robot, part, q)
    finite = momentum_conservation(robot, part, q, step=1e-5)
    assert analytic.conserving.tolist() == finite.conserving.tolist() == [joint in (1, 7)]
    if joint in (1, 7):
        assert analytic.residual[0] < 1e-12 and finite.residual[0] < 1e-8
    else:
        assert abs(analytic.residual[0] - finite.residual[0]) < 1e-8 * analytic.residual[0] + 1e-10


def test_zero_momentum_rate_where_conserving(ssrms_light, rng):
    """The physics behind the test: for a conserving joint, 1/2 v^T dM/dtheta_P v = 0 for every
    zero-momentum v (v = N y); for a non-conserving one some y makes it nonzero."""
    q = make_configuration(ssrms_light, np.radians(PAPER_Q_DEG))
    terms = StateTerms.compute(ssrms_light, q, mass_derivative_joints=[1, 4])
    _, _, vt = np.linalg.svd(terms.H)
    null = vt[6:].T
    ys = rng.normal(size=(20, null.shape[1]))
    rate = {j: [0.5 * (null @ y) @ terms.mass_derivative(j) @ (null @ y) for y in ys] for j in (1, 4)}
    scale = np.linalg.norm(null.T @ terms.M @ null)
    assert max(abs(r) for r in rate[1]) < 1e-12 * scale
    assert max(abs(r) for r in rate[4]) > 1e-3 * scale


def test_terms_without_the_derivatives_are_refused(ssrms_light, rng):
    q, _ = random_state(ssrms_light, rng)
    part = Partition.for_robot(ssrms_light, [2])
    with pytest.raises(InvalidArgumentError, match="joint_number"):
        conservation_from_terms(StateTerms.compute(ssrms_light, q), part)
    other = q.copy()
    other[7:] += 0.1  # another arm configuration
    with pytest.raises(InvalidArgumentError, match="another configuration"):
        momentum_conservation(ssrms_light, part, q, terms=StateTerms.compute(ssrms_light, other))
