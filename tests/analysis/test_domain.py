"""The sampled box (Section 5.2.1) and the seeded samplers."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import ssrms_urdf_with_limits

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


@pytest.fixture(scope="module")
def narrow_joint2_urdf(tmp_path_factory):
    """The SSRMS table with joint 2 limited to [-10, 10] deg, written as a URDF by ``fsjf urdf``."""
    return ssrms_urdf_with_limits(tmp_path_factory.mktemp("narrow"), 2, "position_limit_deg = [-10.0, 10.0]")


def test_sampled_states_respect_a_narrow_joint_limit(narrow_joint2_urdf):
    from fsjf.robot.model import load_robot

    robot = load_robot(narrow_joint2_urdf)
    assert robot.limits.position_range_rad(2) == pytest.approx(np.radians([-10.0, 10.0]), rel=1e-15)
    domain = SamplingDomain.for_robot(robot)
    assert domain.joint_range_sources == ("limits",) * 7
    for sampler in ("random", "sobol"):
        unit = unit_samples(sampler, domain.dimension(robot.joint_numbers), seed=5, start=0, count=2048)
        joint2 = np.degrees(domain.configurations(unit, robot.joint_numbers)[:, robot.q_index(2)])
        assert joint2.min() >= -10.0 and joint2.max() <= 10.0
        assert joint2.min() < -9.9 and joint2.max() > 9.9  # the whole range is used
    # a requested range is clipped to the limits, unless they are ignored
    wide = SamplingDomain.for_robot(robot, np.radians([-90.0, 90.0]))
    assert np.degrees(wide.joint_ranges_rad[1]) == pytest.approx([-10.0, 10.0])
    assert wide.joint_range_sources[1] == "requested, clipped to limits"
    assert np.degrees(wide.joint_ranges_rad[0]) == pytest.approx([-90.0, 90.0])
    ignored = SamplingDomain.for_robot(robot, np.radians([-90.0, 90.0]), ignore_limits=True)
    assert np.degrees(ignored.joint_ranges_rad[1]) == pytest.approx([-90.0, 90.0])
    with pytest.raises(InvalidArgumentError, match="joint 2 range"):
        SamplingDomain.for_robot(robot, np.radians([20.0, 30.0]))


def test_domain_defaults_for_unbounded_and_locked_joints():
    from fsjf.robot.model import load_robot

    kinova = load_robot("kinova")  # joints 1, 4, 6 are continuous
    domain = SamplingDomain.for_robot(kinova)
    for k, (lo, hi) in enumerate(domain.joint_ranges_rad, start=1):
        if kinova.limits.joint_types[k - 1] == "continuous":
            assert (lo, hi) == (-math.pi, math.pi) and domain.joint_range_sources[k - 1] == "default"
        else:
            assert (lo, hi) == kinova.limits.position_range_rad(k)
    locked = load_robot(locked={3: 0.5})
    assert SamplingDomain.for_robot(locked).joint_range_sources[2] == "locked"
    entry = SamplingDomain.for_robot(locked).to_dict()["joints"][2]
    assert entry == {"joint": 3, "min_deg": -180.0, "max_deg": 180.0, "source": "locked"}
