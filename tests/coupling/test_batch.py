"""The batched index path against the single-state reference fsjf.coupling.indices.local_indices.

Tolerance (documented in fsjf.coupling.batch, checked by fsjf.coupling.batch_check.compare_with_single_path): a
batched value b and the reference s of a (k, c)
matrix with largest singular value sigma_max agree when
``|b - s| <= 1e-10 |s| + 1e-12 sigma_max^k``.  The second term only matters for values that
are rounding noise (rank-deficient matrices, e.g. the exact w_bA with joint 1 passive or the
paper's rank-1 eta_bA): both paths compute noise there, differently.  Genuine values agree
to 1e-10 relative; the tests also count them, so that a path returning zeros cannot pass.
"""

from __future__ import annotations

import numpy as np
import pytest

from fsjf.coupling.batch import (
    batch_indices,
    stack_mass_and_jacobian,
)
from fsjf.coupling.batch_check import compare_with_single_path
from fsjf.coupling.conservation import momentum_conservation
from fsjf.coupling.indices import INDEX_NAMES
from fsjf.coupling.partition import Partition
from fsjf.coupling.terms import ee_jacobian, mass_derivative, mass_matrix
from fsjf.errors import InvalidArgumentError, ShapeError
from fsjf.robot.catalog import example_robot_data_dir
from fsjf.robot.model import load_robot
from fsjf.robot.state import make_configuration

RTOL = 1e-10
NOISE = 1e-12
#: Random states per comparison: every one must agree, and the genuine values are counted.
N_STATES = 200


def random_configurations(robot, rng, n):
    k = robot.nv - 6
    return np.array(
        [
            make_configuration(
                robot,
                rng.uniform(-np.pi, np.pi, k),
                rng.uniform(-1.0, 1.0, 3),
                rng.uniform(-0.35, 0.35, 3),
            )
            for _ in range(n)
        ]
    )


def compare_with_single(robot, partition, qs):
    """Assert agreement on every state, form and index (a NaN exactly where the index does
    not exist, else finite and within tolerance); return the batch and the number of genuine
    values."""
    result = compare_with_single_path(robot, partition, qs, rtol=RTOL, noise=NOISE)
    assert result.batch.forms == ("exact", "paper")
    assert result.agrees, result.mismatches[:5]  # (form, name, state, batched, single)
    return result.batch, result.genuine


@pytest.fixture(scope="module")
def light():
    return load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100.0, 100.0, 100.0])


def test_batched_equals_single_joint1_passive(light):
    rng = np.random.default_rng(1)
    qs = random_configurations(light, rng, N_STATES)
    partition = Partition.for_robot(light, [1])
    batch, genuine = compare_with_single(light, partition, qs)
    assert batch.first_order_exists.all()  # joint 1 conserves its momentum (isotropic base)
    assert genuine >= N_STATES * 8  # 9 of the 16 values per state are genuine, the rest noise or 0


def test_batched_equals_single_joints_1_4_passive(light):
    rng = np.random.default_rng(2)
    qs = random_configurations(light, rng, N_STATES)
    partition = Partition.for_robot(light, [1, 4])
    batch, genuine = compare_with_single(light, partition, qs)
    assert not batch.first_order_exists.any()  # joint 4 does not: no exact first order
    assert genuine >= N_STATES * 4


def test_batched_equals_single_locked_robot():
    robot = load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100.0] * 3, locked={4: -1.0, 7: 0.3})
    rng = np.random.default_rng(3)
    qs = random_configurations(robot, rng, N_STATES)
    partition = Partition.for_robot(robot, [1])
    _, genuine = compare_with_single(robot, partition, qs)
    assert genuine >= N_STATES * 4


def test_batched_equals_single_heavy_base_and_three_passive():
    heavy = load_robot()  # Table 2: 1e6 kg
    rng = np.random.default_rng(4)
    compare_with_single(heavy, Partition.for_robot(heavy, [1]), random_configurations(heavy, rng, 100))
    light_odd = load_robot(base_mass_kg=10.0, base_inertia_kg_m2=[10.0, 12.0, 15.0])
    compare_with_single(
        light_odd, Partition.for_robot(light_odd, [2, 5, 6]), random_configurations(light_odd, rng, 100)
    )


def test_conservation_decision_matches_single_path():
    rng = np.random.default_rng(5)
    anisotropic = load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100.0, 150.0, 120.0])
    iso = load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100.0, 100.0, 100.0])
    for robot, passive in ((iso, [1, 7]), (iso, [3]), (anisotropic, [1]), (anisotropic, [7])):
        partition = Partition.for_robot(robot, passive)
        qs = random_configurations(robot, rng, 40)
        fast = batch_indices(robot, partition, qs, ("exact",))
        full = batch_indices(robot, partition, qs, ("exact",), structural=False)
        for i, q in enumerate(qs):
            check = momentum_conservation(robot, partition, q)
            assert fast.first_order_exists[i] == check.all_conserving
            assert full.first_order_exists[i] == check.all_conserving
            # analytic dM/dq (batch) vs central differences (single path)
            np.testing.assert_allclose(full.conservation_residual[i], check.residual, rtol=1e-4, atol=1e-7)


def test_mass_derivative_is_the_derivative(light):
    rng = np.random.default_rng(6)
    q = random_configurations(light, rng, 1)[0]
    for number in (1, 4):
        iq, iv = light.q_index(number), light.v_index(number)
        qp, qm = q.copy(), q.copy()
        qp[iq] += 1e-5
        qm[iq] -= 1e-5
        fd = (mass_matrix(light, qp) - mass_matrix(light, qm)) / 2e-5
        analytic = mass_derivative(light, q, iv)
        np.testing.assert_allclose(analytic, fd, atol=1e-7 * np.abs(fd).max())


def test_stack_mass_and_jacobian(light):
    rng = np.random.default_rng(7)
    qs = random_configurations(light, rng, 5)
    m, jac = stack_mass_and_jacobian(light, qs)
    for i, q in enumerate(qs):
        np.testing.assert_array_equal(m[i], mass_matrix(light, q))
        np.testing.assert_array_equal(jac[i], ee_jacobian(light, q))


def test_results_do_not_depend_on_block_size(light):
    rng = np.random.default_rng(10)
    qs = random_configurations(light, rng, 50)
    partition = Partition.for_robot(light, [1, 4])
    a = batch_indices(light, partition, qs, block_size=7)
    b = batch_indices(light, partition, qs)
    for form in ("exact", "paper"):
        for name in INDEX_NAMES:
            np.testing.assert_array_equal(a.values[form][name], b.values[form][name])
    assert a.at(0, "exact")["w_pA"] is None  # exact first order undefined: None, not NaN


def test_bad_input(light):
    partition = Partition.for_robot(light, [1])
    with pytest.raises(ShapeError):
        batch_indices(light, partition, np.zeros((3, light.nq - 1)))
    with pytest.raises(InvalidArgumentError):
        batch_indices(light, Partition.for_robot(light, []), np.zeros((1, light.nq)))
    with pytest.raises(InvalidArgumentError):
        batch_indices(light, partition, np.zeros((1, light.nq)), ("both",))
    with pytest.raises(InvalidArgumentError):
        batch_indices(light, partition, np.full((1, light.nq), np.nan))


def test_batched_equals_single_other_arm():
    """Another arm (UR5 from example-robot-data, 6 joints, RY joints): same indices and the
    same exact-first-order decision (joint 1 structurally conserving, joint 2 not)."""
    # example-robot-data ships no importable module (only its cmeel data tree), so
    # pytest.importorskip cannot tell; any other error loading the arm fails the test
    if example_robot_data_dir() is None:
        pytest.skip("example-robot-data is not installed (pip install 'fsjf[robots]')")
    ur5 = load_robot("ur5")
    rng = np.random.default_rng(11)
    for passive in ([1], [2, 5]):
        compare_with_single(ur5, Partition.for_robot(ur5, passive), random_configurations(ur5, rng, 60))
