"""The batched index path against the single-state reference fsjf.indices.local_indices.

Tolerance (documented in fsjf.batch): a batched value b and the reference s of a (k, c)
matrix with largest singular value sigma_max agree when
``|b - s| <= 1e-10 |s| + 1e-12 sigma_max^k``.  The second term only matters for values that
are rounding noise (rank-deficient matrices, e.g. the exact w_bA with joint 1 passive or the
paper's rank-1 eta_bA): both paths compute noise there, differently.  Genuine values agree
to 1e-10 relative; the tests also count them, so that a path returning zeros cannot pass.
"""

from __future__ import annotations

import numpy as np
import pytest

from fsjf.batch import (
    _pinv,
    batch_indices,
    manipulability_batch,
    mass_derivative,
    stack_mass_and_jacobian,
    structurally_conserving,
)
from fsjf.dynamics import ee_jacobian, mass_matrix
from fsjf.errors import InvalidArgumentError, ShapeError
from fsjf.indices import INDEX_NAMES, local_indices, manipulability
from fsjf.kinematics import momentum_conservation
from fsjf.model import load_robot
from fsjf.partition import Partition
from fsjf.state import make_configuration

RTOL = 1e-10
NOISE = 1e-12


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
    """Assert agreement on every state, form and index; return the number of genuine values."""
    batch = batch_indices(robot, partition, qs)
    genuine = 0
    for i, q in enumerate(qs):
        for form in ("exact", "paper"):
            ref = local_indices(robot, partition, q, form)
            for name in INDEX_NAMES:
                m = ref.indices[name]
                got = batch.values[form][name][i]
                if m is None:
                    assert np.isnan(got), (form, name, i)
                    continue
                assert np.isfinite(got), (form, name, i)
                sigma = m.singular_values[0] if m.singular_values else 0.0
                atol = NOISE * sigma ** m.shape[0]
                assert abs(got - m.value) <= RTOL * abs(m.value) + atol, (form, name, i, got, m.value)
                genuine += abs(m.value) > atol
    return batch, genuine


@pytest.fixture(scope="module")
def light():
    return load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100.0, 100.0, 100.0])


def test_batched_equals_single_joint1_passive(light):
    rng = np.random.default_rng(1)
    qs = random_configurations(light, rng, 1000)
    partition = Partition.for_robot(light, [1])
    batch, genuine = compare_with_single(light, partition, qs)
    assert batch.first_order_exists.all()  # joint 1 conserves its momentum (isotropic base)
    assert genuine >= 1000 * 8  # 9 of the 16 values per state are genuine, the rest noise or 0


def test_batched_equals_single_joints_1_4_passive(light):
    rng = np.random.default_rng(2)
    qs = random_configurations(light, rng, 1000)
    partition = Partition.for_robot(light, [1, 4])
    batch, genuine = compare_with_single(light, partition, qs)
    assert not batch.first_order_exists.any()  # joint 4 does not: no exact first order
    assert genuine >= 1000 * 4


def test_batched_equals_single_locked_robot():
    robot = load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100.0] * 3, locked={4: -1.0, 7: 0.3})
    rng = np.random.default_rng(3)
    qs = random_configurations(robot, rng, 1000)
    partition = Partition.for_robot(robot, [1])
    _, genuine = compare_with_single(robot, partition, qs)
    assert genuine >= 1000 * 4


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


def test_structurally_conserving():
    iso = load_robot(base_mass_kg=100.0, base_inertia_kg_m2=[100.0, 100.0, 100.0])
    assert [k for k in iso.joint_numbers if structurally_conserving(iso, k)] == [1, 7]
    axisymmetric = load_robot(base_inertia_kg_m2=[1e6, 1e6, 1.5e6])  # symmetric about joint 1's z
    assert structurally_conserving(axisymmetric, 1)
    skew = load_robot(base_inertia_kg_m2=[1e6, 2e6, 1e6])
    assert not structurally_conserving(skew, 1)
    locked = load_robot(locked={1: 0.2, 7: 0.1})  # joints 2 and 6 become first and last
    assert not any(structurally_conserving(locked, k) for k in locked.joint_numbers)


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


@pytest.mark.parametrize("shape", [(1, 6), (2, 5), (3, 7), (6, 6), (6, 4), (4, 4)])
def test_manipulability_batch_matches_svd(shape):
    rng = np.random.default_rng(8)
    a = rng.normal(size=(20, *shape)) * rng.uniform(0.1, 10.0, size=(20, 1, 1))
    got = manipulability_batch(a)
    want = np.array([manipulability(x).value for x in a])
    np.testing.assert_allclose(got, want, rtol=1e-12)
    if shape[0] > shape[1]:
        assert np.all(got == 0.0)


def test_pinv_rank_guard_falls_back_to_svd():
    rng = np.random.default_rng(9)
    good = rng.normal(size=(3, 2, 6))
    parallel = np.repeat(rng.normal(size=(1, 1, 6)), 2, axis=1)  # rank 1
    zero_row = np.vstack([rng.normal(size=(1, 6)), np.zeros((1, 6))])[None]
    x = np.concatenate([good, parallel, zero_row])
    np.testing.assert_allclose(_pinv(x), np.linalg.pinv(x), rtol=1e-10, atol=1e-12)
    tall = np.swapaxes(x, 1, 2)
    np.testing.assert_allclose(_pinv(tall), np.linalg.pinv(tall), rtol=1e-10, atol=1e-12)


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
    from fsjf.errors import FsjfError

    try:
        ur5 = load_robot("ur5")
    except FsjfError as exc:  # example-robot-data not installed
        pytest.skip(str(exc))
    rng = np.random.default_rng(11)
    for passive in ([1], [2, 5]):
        compare_with_single(ur5, Partition.for_robot(ur5, passive), random_configurations(ur5, rng, 60))
