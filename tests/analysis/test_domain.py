"""The sampled box (Section 5.2.1) and the seeded samplers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fsjf.analysis.domain import SamplingDomain, check_int, quaternion_from_rpy, unit_samples
from fsjf.errors import InvalidArgumentError
from fsjf.robot.state import base_rotation, make_configuration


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


def test_domain_to_dict_in_degrees():
    data = SamplingDomain.create(7, joint_range_rad=(-math.pi / 2, math.pi / 2)).to_dict()
    np.testing.assert_allclose(data["joint_ranges_deg"], [[-90.0, 90.0]] * 7)
    assert data["base_position_bounds_m"] == [[-1.0, 1.0]] * 3
    np.testing.assert_allclose(data["base_attitude_bounds_deg"], [[-20.0, 20.0]] * 3)


def test_sampler_and_integer_checks():
    with pytest.raises(InvalidArgumentError, match="random or sobol"):
        unit_samples("halton", 3, 0, 0, 4)
    assert check_int("n", np.int64(3), 1) == 3
    for bad in (0, 2.0, True, "3"):
        with pytest.raises(InvalidArgumentError):
            check_int("n", bad, 1)
