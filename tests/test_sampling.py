"""Sampling and global indices (eq 79): samplers, domain, statistics, executors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsjf.batch import batch_indices
from fsjf.errors import InvalidArgumentError
from fsjf.indices import FIRST_ORDER, INDEX_NAMES
from fsjf.sampling import (
    RobotSpec,
    SamplingDomain,
    cached_robot,
    global_indices,
    quaternion_from_rpy,
    unit_samples,
)
from fsjf.state import base_rotation, make_configuration

LIGHT = RobotSpec.create(base_mass_kg=100.0, base_inertia_kg_m2=[100.0, 100.0, 100.0])


def test_quaternion_from_rpy_matches_make_configuration(ssrms):
    rng = np.random.default_rng(1)
    rpy = rng.uniform(-np.pi, np.pi, (20, 3)) * np.array([1.0, 0.49, 1.0])
    quats = quaternion_from_rpy(rpy)
    for r, quat in zip(rpy, quats, strict=True):
        q_ref = make_configuration(ssrms, np.zeros(7), np.zeros(3), r)
        q = q_ref.copy()
        q[3:7] = quat
        np.testing.assert_allclose(base_rotation(q), base_rotation(q_ref), atol=1e-14)
        assert math.isclose(np.linalg.norm(quat), 1.0, rel_tol=1e-14)


@pytest.mark.parametrize("sampler", ["random", "sobol"])
def test_points_do_not_depend_on_chunking(sampler):
    whole = unit_samples(sampler, 5, seed=3, start=0, count=64)
    parts = np.vstack([unit_samples(sampler, 5, 3, s, c) for s, c in ((0, 10), (10, 22), (32, 32))])
    np.testing.assert_array_equal(whole, parts)
    assert np.all((whole >= 0.0) & (whole < 1.0))
    other_seed = unit_samples(sampler, 5, seed=4, start=0, count=64)
    other_replicate = unit_samples(sampler, 5, seed=3, start=0, count=64, replicate=1)
    assert not np.allclose(whole, other_seed)
    assert not np.allclose(whole, other_replicate)


def test_domain_maps_into_its_box():
    domain = SamplingDomain.create(
        7,
        joint_range_rad=(-1.0, 0.5),
        base_position_bounds_m=[(-1, 1), (0, 2), (-3, -2)],
        base_attitude_bounds_rad=np.radians((-20.0, 20.0)),
    )
    unit = unit_samples("random", 13, 0, 0, 500)
    qs = domain.configurations(unit, tuple(range(1, 8)))
    assert np.all(qs[:, 7:] >= -1.0) and np.all(qs[:, 7:] <= 0.5)
    assert np.all(qs[:, 1] >= 0.0) and np.all(qs[:, 1] <= 2.0)
    assert np.all(qs[:, 2] <= -2.0) and np.all(qs[:, 2] >= -3.0)
    np.testing.assert_allclose(np.linalg.norm(qs[:, 3:7], axis=1), 1.0, rtol=1e-14)
    # Section 5.2.1's defaults
    default = SamplingDomain.create(7)
    assert default.joint_ranges_rad == ((-math.pi, math.pi),) * 7
    assert default.base_position_bounds_m == ((-1.0, 1.0),) * 3
    np.testing.assert_allclose(default.base_attitude_bounds_rad, np.radians([(-20, 20)] * 3))


def test_domain_rejects_min_above_max():
    with pytest.raises(InvalidArgumentError, match="min > max"):
        SamplingDomain.create(7, joint_range_rad=(1.0, -1.0))
    with pytest.raises(InvalidArgumentError):
        SamplingDomain.create(7, base_position_bounds_m=[(0, 1), (2, 1), (0, 1)])
    with pytest.raises(InvalidArgumentError):
        SamplingDomain.create(7, base_attitude_bounds_rad=(0.0, math.nan))


def test_global_statistics_equal_direct_computation():
    """mean, stderr, max, min and their states from the merged chunks equal numpy on all values."""
    n = 3000
    report = global_indices(LIGHT, [1], samples=n, sampler="random", seed=11, jobs=1, chunk_size=700)
    robot = cached_robot(LIGHT)
    from fsjf.partition import Partition

    domain = SamplingDomain.create(7)
    qs = domain.configurations(unit_samples("random", 13, 11, 0, n), robot.joint_numbers)
    values = batch_indices(robot, Partition.for_robot(robot, [1]), qs)
    for form in ("exact", "paper"):
        for name in INDEX_NAMES:
            v = values.values[form][name]
            s = report.indices[form][name]
            assert s.count == n
            np.testing.assert_allclose(s.mean, np.mean(v), rtol=1e-12)
            np.testing.assert_allclose(s.stderr, np.std(v, ddof=1) / math.sqrt(n), rtol=1e-9, atol=1e-300)
            assert s.max == np.max(v) and s.min == np.min(v)
            np.testing.assert_array_equal(s.max_state["q"], qs[np.argmax(v)])
            np.testing.assert_array_equal(s.min_state["q"], qs[np.argmin(v)])


def test_parallel_equals_serial_and_chunking_only_rounds():
    kwargs = dict(samples=3000, sampler="sobol", seed=5)
    serial = global_indices(LIGHT, [1], jobs=1, chunk_size=512, **kwargs)
    pooled = global_indices(LIGHT, [1], jobs=2, chunk_size=512, **kwargs)
    assert serial.to_dict() == pooled.to_dict()
    other = global_indices(LIGHT, [1], jobs=1, chunk_size=1000, **kwargs)
    for form in ("exact", "paper"):
        for name in INDEX_NAMES:
            a, b = serial.indices[form][name], other.indices[form][name]
            assert (a.max, a.min, a.count) == (b.max, b.min, b.count)
            np.testing.assert_allclose(a.mean, b.mean, rtol=1e-12)


def test_exact_first_order_excluded_where_it_does_not_exist():
    report = global_indices(LIGHT, [1, 4], samples=256, jobs=1, single_q=None)
    data = report.to_dict()
    for name in FIRST_ORDER:
        s = report.indices["exact"][name]
        assert s.count == 0 and s.mean is None and s.max is None and s.stderr is None
        assert data["indices"]["exact"][name]["global"] is None
        assert report.indices["paper"][name].count == 256  # the paper form always has them
    assert report.indices["exact"]["eta_ptau"].count == 256
    assert any("first-order" in note for note in report.notes)


def test_single_column_is_the_value_at_the_given_state():
    robot = cached_robot(LIGHT)
    q = make_configuration(robot, np.radians([-50, -170, 150, -60, 130, 170, 0]))
    report = global_indices(LIGHT, [1], samples=64, jobs=1, single_q=q)
    from fsjf.indices import local_indices
    from fsjf.partition import Partition

    for form in ("exact", "paper"):
        ref = local_indices(robot, Partition.for_robot(robot, [1]), q, form)
        for name in ("w_pA", "eta_pA", "eta_ptau", "w_eA"):
            np.testing.assert_allclose(report.indices[form][name].single, ref[name], rtol=1e-10)


def test_sobol_has_smaller_error_than_random_over_scrambles():
    """Spread of the mean over 16 independent streams (scrambles), 512 states each."""
    r = 16
    errors = {}
    for sampler in ("random", "sobol"):
        rep = global_indices(LIGHT, [1], samples=r * 512, replicates=r, sampler=sampler, seed=7, jobs=2)
        assert rep.stderr_method == "replicates"
        errors[sampler] = {
            name: rep.indices["exact"][name].stderr for name in ("w_pA", "eta_ptau", "w_eA", "eta_etau")
        }
    for name, sobol in errors["sobol"].items():
        assert sobol < errors["random"][name], (name, errors)


def test_dask_local_cluster_gives_the_serial_numbers():
    distributed = pytest.importorskip("distributed")
    kwargs = dict(samples=2048, sampler="sobol", seed=9, chunk_size=512)
    serial = global_indices(LIGHT, [1, 4], jobs=1, **kwargs)
    with (
        distributed.LocalCluster(
            n_workers=1, threads_per_worker=2, processes=False, dashboard_address=None
        ) as cluster,
        distributed.Client(cluster) as client,
    ):
        on_cluster = global_indices(LIGHT, [1, 4], executor=client.get_executor(), **kwargs)
    assert on_cluster.to_dict() == serial.to_dict()


@pytest.mark.parametrize(
    "kwargs",
    [
        {"samples": 0},
        {"samples": 10, "jobs": 0},
        {"samples": 10, "replicates": 11},
        {"samples": 10, "sampler": "halton"},
        {"samples": 10, "seed": -1},
        {"samples": 10, "chunk_size": 0},
        {"samples": 2.5},
    ],
)
def test_bad_arguments(kwargs):
    with pytest.raises(InvalidArgumentError):
        global_indices(LIGHT, [1], **kwargs)
