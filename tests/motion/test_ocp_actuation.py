"""The selection actuation: derivatives against Crocoddyl's NumDiff, tau_b = tau_P = 0 exactly."""

from __future__ import annotations

import crocoddyl
import numpy as np
import pinocchio as pin
import pytest
from conftest import PAPER_Q_DEG

from fsjf.coupling.partition import Partition
from fsjf.coupling.terms import mass_matrix
from fsjf.errors import InvalidArgumentError
from fsjf.motion.ocp_actuation import SelectionActuation, selection_matrix
from fsjf.robot.state import make_configuration


@pytest.fixture(scope="module", params=[(1,), (4,), (1, 4), (2, 5, 6)])
def setup(request, ssrms_light):
    robot = ssrms_light
    partition = Partition.for_robot(robot, list(request.param))
    state = crocoddyl.StateMultibody(robot.model)
    return robot, partition, state, SelectionActuation(state, partition.active_indices)


def _random_x(robot, state, rng):
    # state.rand() is unusable: the free flyer's +-1.8e308 position limits give inf/NaN
    q0 = make_configuration(robot, np.radians(PAPER_Q_DEG))
    q = pin.integrate(robot.model, q0, rng.standard_normal(state.nv) * 0.5)
    return np.concatenate([q, rng.standard_normal(state.nv) * 0.3])


def test_tau_is_zero_on_base_and_passive_rows_exactly(setup, rng):
    robot, partition, state, act = setup
    data = act.createData()
    x, u = _random_x(robot, state, rng), rng.standard_normal(act.nu) * 10
    act.calc(data, x, u)
    tau = np.array(data.tau)
    assert np.all(tau[:6] == 0.0) and np.all(tau[partition.passive_indices] == 0.0)
    np.testing.assert_array_equal(tau[partition.active_indices], u)
    # the inverse map and the torque transform
    act.commands(data, x, tau)
    np.testing.assert_array_equal(np.array(data.u), u)
    act.torqueTransform(data, x, u)
    np.testing.assert_array_equal(np.array(data.Mtau) @ tau, u)


def test_calls_on_one_data_keep_the_zero_rows_and_the_derivative(setup, rng):
    """calc writes only the active rows and calcDiff writes nothing (the rest is set by
    createData): over many calls on the data Crocoddyl's forward-dynamics model makes and
    uses, as in a solve, tau's other rows stay exactly zero, dtau/du stays S and the model's
    Fu stays M^-1 S."""
    robot, partition, state, act = setup
    costs = crocoddyl.CostModelSum(state, act.nu)
    diff = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, act, costs)
    data = diff.createData()
    for _ in range(5):
        x, u = _random_x(robot, state, rng), rng.standard_normal(act.nu) * 100
        diff.calc(data, x, u)
        diff.calcDiff(data, x, u)
        actuation = data.multibody.actuation
        np.testing.assert_array_equal(np.array(actuation.tau), act.selection @ u)
        np.testing.assert_array_equal(np.array(actuation.dtau_du), act.selection)
        m_inv = np.linalg.inv(mass_matrix(robot, x[: robot.nq]))
        np.testing.assert_allclose(data.Fu, m_inv @ act.selection, rtol=1e-8, atol=1e-10)


def test_free_dynamics_derivatives_match_numdiff(setup, rng):
    """Crocoddyl's Python has no ActuationModelNumDiff: check the whole differential model."""
    robot, partition, state, act = setup
    costs = crocoddyl.CostModelSum(state, act.nu)
    costs.addCost("u", crocoddyl.CostModelResidual(state, crocoddyl.ResidualModelControl(state, act.nu)), 1.0)
    diff = crocoddyl.DifferentialActionModelFreeFwdDynamics(state, act, costs)
    numdiff = crocoddyl.DifferentialActionModelNumDiff(diff, False)
    x, u = _random_x(robot, state, rng), rng.standard_normal(act.nu)
    d, dn = diff.createData(), numdiff.createData()
    diff.calc(d, x, u)
    diff.calcDiff(d, x, u)
    numdiff.calc(dn, x, u)
    numdiff.calcDiff(dn, x, u)
    assert np.abs(d.Fx - dn.Fx).max() / max(1.0, np.abs(d.Fx).max()) < 1e-4
    assert np.abs(d.Fu - dn.Fu).max() / max(1.0, np.abs(d.Fu).max()) < 1e-5
    # Fu = M^-1 S: the analytic derivative, a second route
    m_inv = np.linalg.inv(mass_matrix(robot, x[: robot.nq]))
    np.testing.assert_allclose(d.Fu, m_inv @ act.selection, rtol=1e-8, atol=1e-10)
    tau = np.array(d.multibody.actuation.tau)
    assert np.all(tau[:6] == 0.0) and np.all(tau[partition.passive_indices] == 0.0)


def test_selection_matrix_rejects_bad_indices():
    with pytest.raises(InvalidArgumentError, match="at least one active joint"):
        selection_matrix(13, [])
    with pytest.raises(InvalidArgumentError, match="distinct joint v indices"):
        selection_matrix(13, [3, 7])
    with pytest.raises(InvalidArgumentError, match="distinct"):
        selection_matrix(13, [7, 7])
